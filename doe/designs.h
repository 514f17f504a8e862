// Design generators: pure functions from a few integers to a design matrix.
//
// Matrices are in *coded* units, one row per design point and one column per factor; the study
// (doe/study.h) maps coded values to factor values. Conventions:
//   - two-level designs use -1 (low) and +1 (high); three-level designs add 0 (center);
//   - "standard order": the first factor varies fastest (-1, +1, -1, +1, ...), as in the
//     textbook tables (Montgomery, Design and Analysis of Experiments, ch. 6-8);
//   - fractional-factorial letters are A, B, ..., H, J, ... (I is skipped: it names the
//     identity in a defining relation), so at most 25 factors.
// Bad arguments throw std::invalid_argument with a message for the user; the study loader
// turns it into an InputError that names the key.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace sprawl::doe {

using CodedMatrix = std::vector<std::vector<double>>;

// All combinations of level indices 0..level_counts[j]-1, first factor fastest.
std::vector<std::vector<int>> full_factorial(const std::vector<int>& level_counts);

// A regular two-level fraction 2^(k-p), with k - p <= kMaxBaseFactors (at most 2^19 = 524288
// runs). Its defining contrast subgroup has 2^p words; all are listed when p <= kListAllWords,
// else only those of up to 4 letters (the ones that matter for resolution III-IV aliasing),
// which keeps a 25-factor screening fraction's report short.
constexpr int kMaxBaseFactors = 19;
constexpr int kListAllWords = 10;

struct FractionalFactorial {
  int factors = 0;                             // k
  std::vector<std::string> generators;         // "D=AB", "E=-AC", ...: one per generated factor
  std::vector<std::string> defining_relation;  // "I", "ABD", "-ACE", ...: by length, then letters
  std::vector<long> word_length_pattern;       // [n]: number of defining words of n letters, n = 0..k
  int resolution = 0;                          // shortest defining word; 0 when p = 0 (a full factorial)
  std::vector<std::vector<int>> matrix;        // 2^(k-p) rows of +-1, base factors in standard order
  // Each main effect and two-factor interaction with the effects of order <= 3 aliased with it.
  std::vector<std::pair<std::string, std::vector<std::string>>> aliases;
};

// The fraction defined by generators such as "D=AB" or "E=-ACD". The generated letters are the
// p factors on the left; the others are the base factors, and words use base factors only.
// Rejects designs of resolution below III (a main effect aliased with another).
FractionalFactorial fractional_factorial(int factors, const std::vector<std::string>& generators);

// The smallest fraction of at least the given resolution (>= 3). The generated factors are the
// last p; among the fractions of that size it returns the one of minimum aberration found by a
// bounded search (kFractionSearchBudget word products per fraction size; beyond the budget a
// smaller or less aberrant fraction may exist). Returns the full factorial when no fraction
// reaches the resolution.
FractionalFactorial fractional_factorial_with_resolution(int factors, int resolution);
constexpr long kFractionSearchBudget = 4'000'000;

std::string factor_letter(int index);  // 0 -> "A", 8 -> "J"

// n samples of k factors in [0, 1): each factor's n strata [i/n, (i+1)/n) hold exactly one
// sample. `centered` puts each sample at the middle of its stratum instead of a uniform point.
CodedMatrix latin_hypercube(int samples, int factors, std::uint64_t seed, bool centered);

// Axial distance that makes a central composite design rotatable: (2^k)^(1/4).
double rotatable_alpha(int factors);

// 2^k factorial points (standard order), then the 2k axial points (factor 1 at -alpha, +alpha,
// then factor 2, ...), then `center_points` center points.
CodedMatrix central_composite(int factors, double alpha, int center_points);

// Box-Behnken: for every pair of factors (1,2), (1,3), ..., (k-1,k) the four points +-1, +-1
// with the other factors at 0, then `center_points` center points; k >= 3. For k = 3, 4, 5 this
// is the published design; for k >= 6 the published designs use balanced incomplete blocks
// with fewer runs, this pairs construction is a larger but still valid three-level design.
CodedMatrix box_behnken(int factors, int center_points);

}  // namespace sprawl::doe
