#include "doe/designs.h"

#include <algorithm>
#include <bitset>
#include <cctype>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "doe/seed.h"

namespace sprawl::doe {

namespace {

constexpr int kMaxLetters = 25;  // A..Z without I

int popcount(std::uint32_t mask) { return static_cast<int>(std::bitset<32>(mask).count()); }

// A signed product of factor columns, e.g. -ABD; mask bit j is factor j, mask 0 is I.
struct Word {
  std::uint32_t mask = 0;
  int sign = +1;
};

// Generated factor = sign * product of the base factors in `word`.
struct Generator {
  int letter = 0;
  std::uint32_t word = 0;
  int sign = +1;
};

std::string word_string(std::uint32_t mask) {
  if (mask == 0) return "I";
  std::string s;
  for (int j = 0; j < kMaxLetters; ++j)
    if (mask & (1u << j)) s += factor_letter(j);
  return s;
}

std::string signed_word_string(const Word& w) { return (w.sign < 0 ? "-" : "") + word_string(w.mask); }

int letter_index(char c, const std::string& generator, int factors) {
  const char u = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (u < 'A' || u > 'Z' || u == 'I')
    throw std::invalid_argument("generator '" + generator + "': '" + std::string(1, c) +
                                "' is not a factor letter (A..H, J..Z; I is the identity)");
  const int index = u < 'I' ? u - 'A' : u - 'A' - 1;
  if (index >= factors)
    throw std::invalid_argument("generator '" + generator + "': letter " + std::string(1, u) + " is beyond the " +
                                std::to_string(factors) + " factors (A.." + factor_letter(factors - 1) + ")");
  return index;
}

// Parses "D=AB", "D = -ACE", "d=+ab".
Generator parse_generator(const std::string& text, int factors) {
  std::string s;
  for (char c : text)
    if (!std::isspace(static_cast<unsigned char>(c))) s += c;
  const auto eq = s.find('=');
  if (eq != 1 || eq + 1 >= s.size())
    throw std::invalid_argument("generator '" + text + "': expected the form D=AB or D=-AB");
  Generator g;
  g.letter = letter_index(s[0], text, factors);
  std::size_t pos = eq + 1;
  if (s[pos] == '-' || s[pos] == '+') g.sign = s[pos++] == '-' ? -1 : +1;
  if (pos >= s.size()) throw std::invalid_argument("generator '" + text + "': empty word");
  for (; pos < s.size(); ++pos) {
    const std::uint32_t bit = 1u << letter_index(s[pos], text, factors);
    if (g.word & bit) throw std::invalid_argument("generator '" + text + "': repeated letter");
    g.word |= bit;
  }
  if (g.word & (1u << g.letter))
    throw std::invalid_argument("generator '" + text + "': the generated factor appears in its own word");
  return g;
}

void check_generators(const std::vector<Generator>& gens, const std::vector<std::string>& texts) {
  std::uint32_t generated = 0;
  for (const auto& g : gens) {
    if (generated & (1u << g.letter))
      throw std::invalid_argument("factor " + factor_letter(g.letter) + " is generated twice");
    generated |= 1u << g.letter;
  }
  for (std::size_t i = 0; i < gens.size(); ++i)
    if (gens[i].word & generated)
      throw std::invalid_argument("generator '" + texts[i] + "': words may use only base (not generated) factors");
}

// The defining contrast subgroup: all products of the defining words I = sign * word * letter.
std::vector<Word> defining_group(const std::vector<Generator>& gens) {
  std::vector<Word> group{{0, +1}};
  for (const auto& g : gens) {
    const Word w{g.word | (1u << g.letter), g.sign};
    const std::size_t n = group.size();
    for (std::size_t i = 0; i < n; ++i) group.push_back({group[i].mask ^ w.mask, group[i].sign * w.sign});
  }
  return group;
}

std::vector<std::vector<int>> two_level_matrix(int factors, const std::vector<Generator>& gens) {
  std::vector<int> base;
  for (int j = 0; j < factors; ++j)
    if (std::none_of(gens.begin(), gens.end(), [j](const Generator& g) { return g.letter == j; })) base.push_back(j);
  std::vector<std::vector<int>> rows(std::size_t{1} << base.size(), std::vector<int>(factors, 0));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t b = 0; b < base.size(); ++b) rows[r][base[b]] = ((r >> b) & 1) ? +1 : -1;
    for (const auto& g : gens) {
      int v = g.sign;
      for (int j : base)
        if (g.word & (1u << j)) v *= rows[r][j];
      rows[r][g.letter] = v;
    }
  }
  return rows;
}

bool by_length_then_letters(std::uint32_t a, std::uint32_t b) {
  const int pa = popcount(a), pb = popcount(b);
  return pa != pb ? pa < pb : a < b;
}

// Main effects and two-factor interactions, each with the effects of order <= 3 aliased with it.
std::vector<std::pair<std::string, std::vector<std::string>>> alias_chains(int factors,
                                                                           const std::vector<Word>& group) {
  std::vector<std::uint32_t> effects;
  for (int a = 0; a < factors; ++a) effects.push_back(1u << a);
  for (int a = 0; a < factors; ++a)
    for (int b = a + 1; b < factors; ++b) effects.push_back((1u << a) | (1u << b));
  // |e * w| >= |w| - |e|, so only defining words of up to 5 letters alias an effect of order
  // <= 2 with one of order <= 3.
  std::vector<Word> short_words;
  for (std::size_t i = 1; i < group.size(); ++i)
    if (popcount(group[i].mask) <= 5) short_words.push_back(group[i]);
  std::vector<std::pair<std::string, std::vector<std::string>>> chains;
  for (std::uint32_t e : effects) {
    std::vector<Word> aliased;
    for (const Word& d : short_words) {
      const Word w{e ^ d.mask, d.sign};
      if (popcount(w.mask) <= 3) aliased.push_back(w);
    }
    std::sort(aliased.begin(), aliased.end(),
              [](const Word& x, const Word& y) { return by_length_then_letters(x.mask, y.mask); });
    std::vector<std::string> names;
    for (const auto& w : aliased) names.push_back(signed_word_string(w));
    chains.emplace_back(word_string(e), names);
  }
  return chains;
}

FractionalFactorial build_fraction(int factors, const std::vector<Generator>& gens) {
  FractionalFactorial f;
  f.factors = factors;
  for (const auto& g : gens)
    f.generators.push_back(factor_letter(g.letter) + "=" + signed_word_string({g.word, g.sign}));
  std::vector<Word> group = defining_group(gens);
  std::sort(group.begin() + 1, group.end(),
            [](const Word& x, const Word& y) { return by_length_then_letters(x.mask, y.mask); });
  const bool list_all = gens.size() <= static_cast<std::size_t>(kListAllWords);
  f.word_length_pattern.assign(factors + 1, 0);
  for (const auto& w : group) {
    const int len = popcount(w.mask);
    ++f.word_length_pattern[len];
    if (list_all || len <= 4) f.defining_relation.push_back(signed_word_string(w));
  }
  f.resolution = group.size() > 1 ? popcount(group[1].mask) : 0;  // sorted: the shortest word
  f.matrix = two_level_matrix(factors, gens);
  f.aliases = alias_chains(factors, group);
  return f;
}

void check_factor_count(int factors) {
  if (factors < 1 || factors > kMaxLetters)
    throw std::invalid_argument("a two-level fractional factorial takes 1 to 25 factors, got " +
                                std::to_string(factors));
}

// Bounds the run count, and the defining group (2^p words) before it is built: m base factors
// have only 2^m - m - 1 interactions to generate distinct factors from.
void check_size(int factors, int generators) {
  const int base = factors - generators;
  if (base > kMaxBaseFactors)
    throw std::invalid_argument("2^" + std::to_string(base) + " runs: at most 2^" + std::to_string(kMaxBaseFactors));
  if (generators > (1 << base) - base - 1)
    throw std::invalid_argument(std::to_string(generators) + " generators on " + std::to_string(base) +
                                " base factors: at most 2^m - m - 1 = " + std::to_string((1 << base) - base - 1) +
                                " without aliasing main effects");
}

// Backtracking over sets of p generator words on m base factors whose defining words all have
// length >= resolution; keeps the set with the smallest word-length pattern (minimum aberration).
class FractionSearch {
 public:
  FractionSearch(int factors, int base, int resolution)
      : k_(factors), m_(base), p_(factors - base), resolution_(resolution) {
    for (std::uint32_t w = 1; w < (1u << m_); ++w)
      if (popcount(w) + 1 >= resolution_) candidates_.push_back(w);
    std::sort(candidates_.begin(), candidates_.end(), by_length_then_letters);
  }

  // The generators of the best fraction, empty when none was found within the budget.
  std::vector<Generator> run() {
    std::vector<std::uint32_t> group{0};
    std::vector<int> pattern(k_ + 1, 0);
    extend(0, group, pattern);
    std::vector<Generator> gens;
    for (std::size_t i = 0; i < best_.size(); ++i) gens.push_back({m_ + static_cast<int>(i), best_[i], +1});
    return gens;
  }

 private:
  void extend(std::size_t start, std::vector<std::uint32_t>& group, const std::vector<int>& pattern) {
    if (static_cast<int>(chosen_.size()) == p_) {
      best_ = chosen_;
      best_pattern_ = pattern;
      return;
    }
    const std::size_t needed = p_ - chosen_.size();
    for (std::size_t i = start; i + needed <= candidates_.size() && budget_ > 0; ++i) {
      const std::uint32_t word = candidates_[i] | (1u << (m_ + chosen_.size()));
      budget_ -= static_cast<long>(group.size());
      std::vector<int> next = pattern;
      if (!add_words(group, word, next)) continue;
      // Adding words only raises the pattern, so a partial set no better than the best is dropped.
      if (!best_pattern_.empty() && !(next < best_pattern_)) continue;
      const std::size_t n = group.size();
      for (std::size_t g = 0; g < n; ++g) group.push_back(group[g] ^ word);
      chosen_.push_back(candidates_[i]);
      extend(i + 1, group, next);
      chosen_.pop_back();
      group.resize(n);
    }
  }

  // Counts the new defining words into `pattern`; false if one is shorter than the resolution.
  bool add_words(const std::vector<std::uint32_t>& group, std::uint32_t word, std::vector<int>& pattern) const {
    for (std::uint32_t g : group) {
      const int len = popcount(g ^ word);
      if (len < resolution_) return false;
      ++pattern[len];
    }
    return true;
  }

  int k_, m_, p_, resolution_;
  std::vector<std::uint32_t> candidates_;
  std::vector<std::uint32_t> chosen_, best_;
  std::vector<int> best_pattern_;
  long budget_ = kFractionSearchBudget;
};

}  // namespace

std::string factor_letter(int index) {
  if (index < 0 || index >= kMaxLetters) throw std::invalid_argument("factor letter index out of range");
  return std::string(1, static_cast<char>(index < 8 ? 'A' + index : 'A' + index + 1));
}

std::vector<std::vector<int>> full_factorial(const std::vector<int>& level_counts) {
  std::vector<std::vector<int>> rows{std::vector<int>(level_counts.size(), 0)};
  for (std::size_t j = 0; j < level_counts.size(); ++j) {
    if (level_counts[j] < 1) throw std::invalid_argument("a factor needs at least one level");
    // Factor j repeats the block built so far once per level, so earlier factors vary faster.
    const std::size_t block = rows.size();
    for (int level = 1; level < level_counts[j]; ++level)
      for (std::size_t r = 0; r < block; ++r) {
        rows.push_back(rows[r]);
        rows.back()[j] = level;
      }
  }
  return rows;
}

FractionalFactorial fractional_factorial(int factors, const std::vector<std::string>& generators) {
  check_factor_count(factors);
  std::vector<Generator> gens;
  check_size(factors, static_cast<int>(generators.size()));
  for (const auto& text : generators) gens.push_back(parse_generator(text, factors));
  check_generators(gens, generators);
  FractionalFactorial f = build_fraction(factors, gens);
  if (!gens.empty() && f.resolution < 3)
    throw std::invalid_argument("the generators give resolution " + std::to_string(f.resolution) + " (defining word " +
                                f.defining_relation[1] +
                                "): main effects would be aliased with each other; resolution III is the minimum");
  return f;
}

FractionalFactorial fractional_factorial_with_resolution(int factors, int resolution) {
  check_factor_count(factors);
  if (resolution < 3)
    throw std::invalid_argument("resolution must be at least 3 (III), got " + std::to_string(resolution));
  // Resolution III and up needs distinct non-identity columns for the k factors: k <= 2^m - 1.
  int base = 1;
  while ((1 << base) - 1 < factors) ++base;
  for (; base < factors; ++base) {
    check_size(factors, factors - base);
    const std::vector<Generator> gens = FractionSearch(factors, base, resolution).run();
    if (!gens.empty()) return build_fraction(factors, gens);
  }
  check_size(factors, 0);
  return build_fraction(factors, {});
}

CodedMatrix latin_hypercube(int samples, int factors, std::uint64_t seed, bool centered) {
  if (samples < 1) throw std::invalid_argument("a Latin hypercube needs at least 1 sample");
  if (factors < 1) throw std::invalid_argument("a Latin hypercube needs at least 1 factor");
  SplitMix64 rng(seed);
  CodedMatrix x(samples, std::vector<double>(factors));
  std::vector<std::uint64_t> strata(samples);
  for (int j = 0; j < factors; ++j) {
    std::iota(strata.begin(), strata.end(), std::uint64_t{0});
    for (std::uint64_t i = strata.size() - 1; i > 0; --i) std::swap(strata[i], strata[rng.below(i + 1)]);
    for (int i = 0; i < samples; ++i) {
      const double offset = centered ? 0.5 : rng.uniform();
      x[i][j] = (static_cast<double>(strata[i]) + offset) / samples;
    }
  }
  return x;
}

double rotatable_alpha(int factors) { return std::pow(2.0, factors / 4.0); }

CodedMatrix central_composite(int factors, double alpha, int center_points) {
  if (factors < 2) throw std::invalid_argument("a central composite design needs at least 2 factors");
  if (!(alpha > 0)) throw std::invalid_argument("the axial distance alpha must be positive");
  if (center_points < 0) throw std::invalid_argument("center points must be >= 0");
  CodedMatrix x;
  for (const auto& levels : full_factorial(std::vector<int>(factors, 2))) {
    std::vector<double> row;
    for (int level : levels) row.push_back(level == 0 ? -1.0 : 1.0);
    x.push_back(row);
  }
  for (int j = 0; j < factors; ++j)
    for (double a : {-alpha, alpha}) {
      x.emplace_back(factors, 0.0);
      x.back()[j] = a;
    }
  for (int c = 0; c < center_points; ++c) x.emplace_back(factors, 0.0);
  return x;
}

CodedMatrix box_behnken(int factors, int center_points) {
  if (factors < 3) throw std::invalid_argument("a Box-Behnken design needs at least 3 factors");
  if (center_points < 0) throw std::invalid_argument("center points must be >= 0");
  CodedMatrix x;
  for (int a = 0; a < factors; ++a)
    for (int b = a + 1; b < factors; ++b)
      for (int corner = 0; corner < 4; ++corner) {
        x.emplace_back(factors, 0.0);
        x.back()[a] = (corner & 1) ? 1.0 : -1.0;
        x.back()[b] = (corner & 2) ? 1.0 : -1.0;
      }
  for (int c = 0; c < center_points; ++c) x.emplace_back(factors, 0.0);
  return x;
}

}  // namespace sprawl::doe
