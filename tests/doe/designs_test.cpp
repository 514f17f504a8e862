// Design generators against textbook matrices (Montgomery, Design and Analysis of
// Experiments, 8th ed., ch. 6-8 and 11) and their defining properties.
#include "doe/designs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "doe/seed.h"

namespace sprawl::doe {
namespace {

using ::testing::Contains;
using ::testing::ElementsAre;
using ::testing::IsEmpty;
using ::testing::UnorderedElementsAreArray;

const std::vector<std::string>& aliases_of(const FractionalFactorial& f, const std::string& effect) {
  for (const auto& [e, a] : f.aliases)
    if (e == effect) return a;
  throw std::out_of_range("no alias chain for " + effect);
}

// Columns of a two-level design are balanced and pairwise orthogonal.
void expect_orthogonal(const std::vector<std::vector<int>>& m) {
  const std::size_t k = m.front().size();
  for (std::size_t a = 0; a < k; ++a)
    for (std::size_t b = a; b < k; ++b) {
      int sum = 0;
      for (const auto& row : m) sum += a == b ? row[a] : row[a] * row[b];
      EXPECT_EQ(sum, 0) << "columns " << a << ", " << b;
    }
}

TEST(SplitMix64, MatchesTheReferenceOutputForSeedZero) {
  // First output of Vigna's splitmix64.c started at 0.
  EXPECT_EQ(SplitMix64(0).next(), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(run_seed(0, 0), 0xE220A8397B1DCDAFULL);
  SplitMix64 s(42);
  s.next();
  EXPECT_EQ(run_seed(42, 1), s.next());
}

TEST(FullFactorial, MixedLevelsInStandardOrder) {
  EXPECT_EQ(full_factorial({2, 3}), (std::vector<std::vector<int>>{{0, 0}, {1, 0}, {0, 1}, {1, 1}, {0, 2}, {1, 2}}));
}

TEST(FullFactorial, EveryCombinationOnce) {
  const auto rows = full_factorial({3, 2, 4});
  EXPECT_EQ(rows.size(), 24u);
  EXPECT_EQ(std::set<std::vector<int>>(rows.begin(), rows.end()).size(), 24u);
}

TEST(FractionalFactorial, SevenFactorsInEightRunsIsResolutionThree) {
  // Montgomery Table 8.19: the saturated 2^(7-4)_III with D=AB, E=AC, F=BC, G=ABC.
  const auto f = fractional_factorial(7, {"D=AB", "E=AC", "F=BC", "G=ABC"});
  ASSERT_EQ(f.matrix.size(), 8u);
  EXPECT_EQ(f.resolution, 3);
  EXPECT_EQ(f.matrix[0], (std::vector<int>{-1, -1, -1, +1, +1, +1, -1}));
  EXPECT_EQ(f.matrix[7], (std::vector<int>{+1, +1, +1, +1, +1, +1, +1}));
  expect_orthogonal(f.matrix);
  EXPECT_EQ(f.defining_relation.size(), 16u);
  EXPECT_EQ(f.defining_relation.front(), "I");
  for (const char* w : {"ABD", "ACE", "BCF", "ABCG", "DEF", "CDG", "BEG", "AFG"})
    EXPECT_THAT(f.defining_relation, Contains(w));
  // Every main effect is aliased with three two-factor interactions.
  EXPECT_THAT(aliases_of(f, "A"), ::testing::IsSupersetOf({"BD", "CE", "FG"}));
  EXPECT_THAT(aliases_of(f, "AB"), Contains("D"));
}

TEST(FractionalFactorial, FiveFactorHalfFractionIsResolutionFive) {
  const auto f = fractional_factorial(5, {"E=ABCD"});
  EXPECT_EQ(f.matrix.size(), 16u);
  EXPECT_EQ(f.resolution, 5);
  EXPECT_THAT(f.defining_relation, ElementsAre("I", "ABCDE"));
  expect_orthogonal(f.matrix);
  // Main effects are clear of everything up to order 3; two-factor interactions alias three-factor ones.
  EXPECT_THAT(aliases_of(f, "A"), IsEmpty());
  EXPECT_THAT(aliases_of(f, "AB"), ElementsAre("CDE"));
  for (const auto& row : f.matrix) EXPECT_EQ(row[0] * row[1] * row[2] * row[3] * row[4], 1);
}

TEST(FractionalFactorial, NegativeGeneratorGivesTheOtherHalf) {
  const auto f = fractional_factorial(5, {"E = -ABCD"});
  EXPECT_THAT(f.defining_relation, ElementsAre("I", "-ABCDE"));
  EXPECT_THAT(f.generators, ElementsAre("E=-ABCD"));
  for (const auto& row : f.matrix) EXPECT_EQ(row[0] * row[1] * row[2] * row[3] * row[4], -1);
  EXPECT_THAT(aliases_of(f, "AB"), ElementsAre("-CDE"));
}

TEST(FractionalFactorial, SmallestFractionForAResolution) {
  const auto f73 = fractional_factorial_with_resolution(7, 3);
  EXPECT_EQ(f73.matrix.size(), 8u);
  EXPECT_EQ(f73.resolution, 3);
  EXPECT_THAT(f73.generators, ElementsAre("D=AB", "E=AC", "F=BC", "G=ABC"));

  const auto f55 = fractional_factorial_with_resolution(5, 5);
  EXPECT_EQ(f55.matrix.size(), 16u);
  EXPECT_THAT(f55.defining_relation, ElementsAre("I", "ABCDE"));

  // No 8-run fraction of 5 factors reaches IV, so the 16-run V is the smallest.
  EXPECT_EQ(fractional_factorial_with_resolution(5, 4).matrix.size(), 16u);
  const auto f64 = fractional_factorial_with_resolution(6, 4);
  EXPECT_EQ(f64.matrix.size(), 16u);
  EXPECT_EQ(f64.resolution, 4);
  expect_orthogonal(f64.matrix);
  // 2^(8-4)_IV: 8 factors in 16 runs.
  EXPECT_EQ(fractional_factorial_with_resolution(8, 4).matrix.size(), 16u);
  EXPECT_EQ(fractional_factorial_with_resolution(8, 4).resolution, 4);
}

TEST(FractionalFactorial, MinimumAberrationAmongEqualResolutions) {
  // 2^(9-4) resolution IV: the minimum-aberration fraction (Montgomery Table 8.14: F=BCDE,
  // G=ACDE, H=ABDE, J=ABCE; confirmed by enumerating all 1820 candidate sets) has 6 words of
  // length 4; the first resolution-IV set in search order (F=ABC, G=ABD, H=ACD, J=BCD) has more.
  const auto f = fractional_factorial_with_resolution(9, 4);
  EXPECT_EQ(f.matrix.size(), 32u);
  EXPECT_EQ(f.resolution, 4);
  int length4 = 0;
  for (const auto& w : f.defining_relation) length4 += w.size() == 4;
  EXPECT_EQ(length4, 6);
  int careless = 0;
  for (const auto& w : fractional_factorial(9, {"F=ABC", "G=ABD", "H=ACD", "J=BCD"}).defining_relation)
    careless += w.size() == 4;
  EXPECT_GT(careless, 6);
}

TEST(FractionalFactorial, SaturatedFractionListsOnlyTheShortWords) {
  // 2^(15-11)_III: 15 factors in 16 runs; 2^11 defining words, too many to list.
  const auto f = fractional_factorial_with_resolution(15, 3);
  EXPECT_EQ(f.matrix.size(), 16u);
  EXPECT_EQ(f.resolution, 3);
  expect_orthogonal(f.matrix);
  long words = 0;
  for (long n : f.word_length_pattern) words += n;
  EXPECT_EQ(words, 2048);
  EXPECT_EQ(static_cast<long>(f.defining_relation.size()), 1 + f.word_length_pattern[3] + f.word_length_pattern[4]);
  for (const auto& w : f.defining_relation) EXPECT_LE(w.size(), 4u) << w;
}

TEST(FractionalFactorial, ResolutionBeyondEveryFractionGivesTheFullFactorial) {
  const auto f = fractional_factorial_with_resolution(4, 5);
  EXPECT_EQ(f.matrix.size(), 16u);
  EXPECT_EQ(f.resolution, 0);
  EXPECT_THAT(f.generators, IsEmpty());
  EXPECT_THAT(f.defining_relation, ElementsAre("I"));
}

TEST(FractionalFactorial, RefusesGeneratorsThatCannotBeBuilt) {
  EXPECT_THROW(fractional_factorial(3, {"D=AB"}), std::invalid_argument);          // no factor D
  EXPECT_THROW(fractional_factorial(4, {"D=A"}), std::invalid_argument);           // resolution II
  EXPECT_THROW(fractional_factorial(4, {"D=AD"}), std::invalid_argument);          // D in its own word
  EXPECT_THROW(fractional_factorial(4, {"D=AB", "D=BC"}), std::invalid_argument);  // D twice
  EXPECT_THROW(fractional_factorial(5, {"D=AB", "E=AD"}), std::invalid_argument);  // word uses generated D
  EXPECT_THROW(fractional_factorial(4, {"D=AAB"}), std::invalid_argument);         // repeated letter
  EXPECT_THROW(fractional_factorial(4, {"DAB"}), std::invalid_argument);           // no '='
  EXPECT_THROW(fractional_factorial(9, {"I=AB"}), std::invalid_argument);          // I is the identity
  EXPECT_THROW(fractional_factorial_with_resolution(5, 2), std::invalid_argument);
  EXPECT_THROW(fractional_factorial(26, {}), std::invalid_argument);  // letters A..Z without I
  EXPECT_THROW(fractional_factorial(20, {}), std::invalid_argument);  // 2^20 runs
  const std::vector<std::string> thirteen = {"E=AB",  "F=AC",  "G=AD",  "H=BC",   "J=BD",  "K=CD", "L=ABC",
                                             "M=ABD", "N=ACD", "O=BCD", "P=ABCD", "Q=-AB", "R=-AC"};
  EXPECT_THROW(fractional_factorial(17, thirteen), std::invalid_argument);  // 4 base factors give 11 words
}

TEST(FactorLetters, SkipI) {
  EXPECT_EQ(factor_letter(0), "A");
  EXPECT_EQ(factor_letter(7), "H");
  EXPECT_EQ(factor_letter(8), "J");
  EXPECT_EQ(factor_letter(24), "Z");
}

TEST(LatinHypercube, EachStratumOfEachFactorHoldsOneSample) {
  const int n = 17, k = 4;
  const auto x = latin_hypercube(n, k, 99, false);
  ASSERT_EQ(x.size(), static_cast<std::size_t>(n));
  for (int j = 0; j < k; ++j) {
    std::set<int> strata;
    for (const auto& row : x) {
      ASSERT_GE(row[j], 0.0);
      ASSERT_LT(row[j], 1.0);
      strata.insert(static_cast<int>(std::floor(row[j] * n)));
    }
    EXPECT_EQ(strata.size(), static_cast<std::size_t>(n)) << "factor " << j;
  }
}

TEST(LatinHypercube, CenteredSamplesSitMidStratum) {
  for (const auto& row : latin_hypercube(8, 2, 5, true))
    for (double v : row) EXPECT_DOUBLE_EQ(v * 8 - std::floor(v * 8), 0.5);
}

TEST(LatinHypercube, SeededGoldenMatrix) {
  // Pinned output: a change here changes every shipped study's Latin hypercube.
  EXPECT_EQ(latin_hypercube(4, 2, 1, true),
            (CodedMatrix{{0.625, 0.375}, {0.125, 0.625}, {0.875, 0.125}, {0.375, 0.875}}));
  EXPECT_EQ(latin_hypercube(20, 3, 1, false), latin_hypercube(20, 3, 1, false));
  EXPECT_NE(latin_hypercube(20, 3, 1, false), latin_hypercube(20, 3, 2, false));
}

TEST(CentralComposite, FaceCenteredThreeFactors) {
  const auto x = central_composite(3, 1.0, 1);
  ASSERT_EQ(x.size(), 15u);  // 8 corners + 6 axial + 1 center
  CodedMatrix expected;
  for (double a : {-1.0, 1.0})
    for (double b : {-1.0, 1.0})
      for (double c : {-1.0, 1.0}) expected.push_back({a, b, c});
  for (int j = 0; j < 3; ++j)
    for (double a : {-1.0, 1.0}) {
      expected.push_back({0, 0, 0});
      expected.back()[j] = a;
    }
  expected.push_back({0, 0, 0});
  EXPECT_THAT(x, UnorderedElementsAreArray(expected));
  EXPECT_EQ(x[0], (std::vector<double>{-1, -1, -1}));  // standard order first
  EXPECT_EQ(x[1], (std::vector<double>{1, -1, -1}));
}

TEST(CentralComposite, RotatableAxialDistance) {
  EXPECT_NEAR(rotatable_alpha(2), std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(rotatable_alpha(3), 1.681793, 1e-6);
  const auto x = central_composite(3, rotatable_alpha(3), 2);
  ASSERT_EQ(x.size(), 16u);
  EXPECT_EQ(x[8], (std::vector<double>{-rotatable_alpha(3), 0, 0}));
  EXPECT_EQ(x[15], (std::vector<double>{0, 0, 0}));
}

TEST(BoxBehnken, ThreeFactorsAreTheTwelveEdgeMidpointsPlusCenters) {
  const auto x = box_behnken(3, 3);
  ASSERT_EQ(x.size(), 15u);
  const CodedMatrix expected = {{-1, -1, 0}, {1, -1, 0}, {-1, 1, 0}, {1, 1, 0},   {-1, 0, -1},
                                {1, 0, -1},  {-1, 0, 1}, {1, 0, 1},  {0, -1, -1}, {0, 1, -1},
                                {0, -1, 1},  {0, 1, 1},  {0, 0, 0},  {0, 0, 0},   {0, 0, 0}};
  EXPECT_EQ(x, expected);
  EXPECT_EQ(box_behnken(4, 1).size(), 25u);  // the published 4-factor design: 24 + center
  EXPECT_THROW(box_behnken(2, 1), std::invalid_argument);
}

}  // namespace
}  // namespace sprawl::doe
