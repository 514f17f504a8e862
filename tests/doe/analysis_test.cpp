// Effects and ANOVA against hand-computed sums of squares, p-values against closed forms of
// the F distribution, and the stability summaries.
#include "doe/analysis.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "doe/runner.h"
#include "doe_test_util.h"

namespace sprawl::doe {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using testing::analytic;
using ::testing::HasSubstr;
using testing::kPathX;
using testing::kPathY;
using testing::ScratchDir;

// A results table with factors "a", "b" and response "y".
json table(const std::vector<std::tuple<double, double, json, std::string>>& runs) {
  json rows = json::array();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& [a, b, y, status] = runs[i];
    rows.push_back({{"run_index", i}, {"a", a}, {"b", b}, {"status", status}, {"y", y}});
  }
  return {{"study", {{"name", "hand"}, {"hash", "0"}}},
          {"columns",
           {{{"name", "run_index"}, {"unit", "-"}, {"role", "meta"}},
            {{"name", "a"}, {"unit", "kg"}, {"role", "factor"}},
            {{"name", "b"}, {"unit", "m"}, {"role", "factor"}},
            {{"name", "status"}, {"unit", ""}, {"role", "meta"}},
            {{"name", "y"}, {"unit", "m/s"}, {"role", "response"}}}},
          {"rows", rows}};
}

const ordered_json& anova_row(const ordered_json& response, const std::string& source) {
  for (const auto& row : response["anova"])
    if (row["source"] == source) return row;
  throw std::out_of_range("no ANOVA row " + source);
}

// P(F > f) for F(2, d2), in closed form: (1 + 2 f / d2)^(-d2 / 2).
double f_tail_df1_2(double f, double d2) { return std::pow(1 + 2 * f / d2, -d2 / 2); }

// P(F > f) for F(1, 6) = P(|T| > sqrt f) for Student's t with 6 degrees of freedom:
// 1 - sin(th) (1 + cos^2(th) / 2 + 3 cos^4(th) / 8), th = atan(t / sqrt 6) (Abramowitz-Stegun 26.7.3).
double f_tail_1_6(double f) {
  const double th = std::atan(std::sqrt(f) / std::sqrt(6.0)), c2 = std::cos(th) * std::cos(th);
  return 1 - std::sin(th) * (1 + c2 / 2 + 3 * c2 * c2 / 8);
}

TEST(Anova, TwoByThreeFactorialWithReplicatesMatchesTheHandComputation) {
  // Cells (a, b): two replicates each.      b = 10   b = 20    b = 30
  //                                a = 1:   3, 5     6, 8      9, 7
  //                                a = 2:   4, 6     10, 12    14, 12
  // Grand mean 96/12 = 8. Means of a: 38/6, 58/6; of b: 4.5, 9, 10.5; cells: 4, 7, 8, 5, 11, 13.
  // SS_a = 6 [(38/6-8)^2 + (58/6-8)^2] = 100/3; SS_b = 4 [3.5^2 + 1^2 + 2.5^2] = 78;
  // SS_cells = 2 [16+1+0+9+9+25] = 120, so SS_ab = 120 - 100/3 - 78 = 26/3;
  // SS_error = 6 cells x (1^2 + 1^2) = 12 on 6 df; SS_total = 132 on 11 df.
  const json results = table({{1, 10, 3, "ok"},
                              {1, 10, 5, "ok"},
                              {1, 20, 6, "ok"},
                              {1, 20, 8, "ok"},
                              {1, 30, 9, "ok"},
                              {1, 30, 7, "ok"},
                              {2, 10, 4, "ok"},
                              {2, 10, 6, "ok"},
                              {2, 20, 10, "ok"},
                              {2, 20, 12, "ok"},
                              {2, 30, 14, "ok"},
                              {2, 30, 12, "ok"}});
  const ordered_json r = analyze(results, "y")["responses"][0];
  EXPECT_EQ(r["model"], "main effects + two-factor interactions");
  EXPECT_EQ(r["balanced"], true);
  const auto& a = anova_row(r, "a");
  const auto& b = anova_row(r, "b");
  const auto& ab = anova_row(r, "a:b");
  const auto& err = anova_row(r, "residual");
  EXPECT_NEAR(a["ss"].get<double>(), 100.0 / 3, 1e-10);
  EXPECT_EQ(a["df"], 1);
  EXPECT_NEAR(b["ss"].get<double>(), 78, 1e-10);
  EXPECT_EQ(b["df"], 2);
  EXPECT_NEAR(ab["ss"].get<double>(), 26.0 / 3, 1e-10);
  EXPECT_EQ(ab["df"], 2);
  EXPECT_NEAR(err["ss"].get<double>(), 12, 1e-10);
  EXPECT_EQ(err["df"], 6);
  EXPECT_NEAR(anova_row(r, "total")["ss"].get<double>(), 132, 1e-10);
  EXPECT_NEAR(a["f"].get<double>(), (100.0 / 3) / 2, 1e-10);
  EXPECT_NEAR(b["f"].get<double>(), 39.0 / 2, 1e-10);
  EXPECT_NEAR(ab["f"].get<double>(), (13.0 / 3) / 2, 1e-10);
  EXPECT_NEAR(a["p"].get<double>(), f_tail_1_6(50.0 / 3), 1e-9);
  EXPECT_NEAR(b["p"].get<double>(), f_tail_df1_2(19.5, 6), 1e-12);
  EXPECT_NEAR(ab["p"].get<double>(), f_tail_df1_2(13.0 / 6, 6), 1e-12);
  // Main effects: level means, and the change from the lowest to the highest level.
  const auto& ma = r["main_effects"][0];
  EXPECT_EQ(ma["coding"], "categorical");
  EXPECT_NEAR(ma["levels"][0]["mean"].get<double>(), 38.0 / 6, 1e-12);
  EXPECT_NEAR(ma["effect"].get<double>(), 20.0 / 6, 1e-12);
  EXPECT_NEAR(r["main_effects"][1]["effect"].get<double>(), 6, 1e-12);
  EXPECT_NEAR(r["interactions"][0]["cells"][5]["mean"].get<double>(), 13, 1e-12);
}

TEST(Anova, FailedRunsAreExcludedAndCounted) {
  json results = table({{1, 10, 3, "ok"},
                        {1, 10, 5, "ok"},
                        {1, 20, 6, "ok"},
                        {1, 20, 8, "ok"},
                        {2, 10, 4, "ok"},
                        {2, 10, 6, "ok"},
                        {2, 20, 10, "ok"},
                        {2, 20, 12, "ok"},
                        {2, 20, nullptr, "failed"},
                        {1, 10, 99, "unstable"},
                        {1, 20, nullptr, "ok"}});
  const ordered_json r = analyze(results, "y")["responses"][0];
  EXPECT_EQ(r["n_used"], 8);
  EXPECT_EQ(r["excluded"], (ordered_json{{"failed", 1}, {"ok without a value", 1}, {"unstable", 1}}));
  EXPECT_NEAR(anova_row(r, "total")["ss"].get<double>(), 65.5, 1e-10);  // of the 8 ok values, mean 6.75
}

TEST(Anova, InertFactorShowsNoEffect) {
  ScratchDir dir;
  json spec = testing::analytic_study(3);
  spec["factors"].push_back({{"path", "battery.mass"}, {"unit", "kg"}, {"levels", {0.02, 0.06, 0.10}}});
  const Study s = parse_study(spec, dir / "study.json", nullptr);
  run_study(s, analytic, {2, true, dir.str()});
  const ordered_json r = analyze_file(dir / "results.json")["responses"][0];
  ASSERT_EQ(r["name"], "speed");
  const auto& x = anova_row(r, kPathX);
  const auto& dummy = anova_row(r, "battery.mass");
  EXPECT_LT(x["p"].get<double>(), 1e-12);
  EXPECT_GT(dummy["p"].get<double>(), 0.05);
  EXPECT_LT(dummy["ss"].get<double>(), 1e-4 * x["ss"].get<double>());
  EXPECT_GT(anova_row(r, std::string(kPathX) + ":battery.mass")["p"].get<double>(), 0.05);
}

TEST(Anova, UnreplicatedFactorialPoolsTheInteraction) {
  const json results = table(
      {{1, 10, 3, "ok"}, {1, 20, 6, "ok"}, {1, 30, 9, "ok"}, {2, 10, 4, "ok"}, {2, 20, 10, "ok"}, {2, 30, 14, "ok"}});
  const ordered_json r = analyze(results, "y")["responses"][0];
  EXPECT_THAT(r["model"].get<std::string>(), HasSubstr("main effects only"));
  EXPECT_EQ(anova_row(r, "residual")["df"], 2);  // (2-1)(3-1): the interaction's
  EXPECT_THROW(anova_row(r, "a:b"), std::out_of_range);
  EXPECT_TRUE(anova_row(r, "a")["p"].is_number());
}

TEST(Anova, AliasedInteractionsInAFractionHaveNoDegreesOfFreedom) {
  // 2^(3-1) with C = AB, run twice: each two-factor interaction is aliased with a main effect.
  json results = table({});
  results["columns"].push_back({{"name", "c"}, {"unit", "-"}, {"role", "factor"}});
  const double y[8] = {1.0, 2.1, 2.9, 4.2, 1.1, 1.9, 3.1, 3.8};
  for (int i = 0; i < 8; ++i) {
    const int a = (i & 1) ? 1 : -1, b = (i & 2) ? 1 : -1;
    results["rows"].push_back({{"run_index", i}, {"a", a}, {"b", b}, {"c", a * b}, {"status", "ok"}, {"y", y[i]}});
  }
  const ordered_json r = analyze(results, "y")["responses"][0];
  EXPECT_EQ(r["balanced"], true);
  EXPECT_EQ(anova_row(r, "a")["df"], 1);
  EXPECT_EQ(anova_row(r, "a:b")["df"], 0);
  EXPECT_EQ(anova_row(r, "a:b")["note"], "aliased with earlier terms: not estimable");
  EXPECT_TRUE(anova_row(r, "a:b")["p"].is_null());
  EXPECT_EQ(anova_row(r, "residual")["df"], 4);
}

TEST(Anova, LatinHypercubeFactorsAreLinearRegressors) {
  ScratchDir dir;
  json spec = testing::analytic_study(1);
  spec["design"] = {{"type", "latin_hypercube"}, {"samples", 30}};
  const Study s = parse_study(spec, dir / "study.json", nullptr);
  const Evaluator linear = [](const RunRequest& q) {
    RunRecord rec;
    rec.responses = {{"speed", 2 * q.factors[kPathX].get<double>() + testing::seed_noise(q.seed)}, {"period1", true}};
    return rec;
  };
  run_study(s, linear, {1, true, dir.str()});
  const ordered_json r = analyze_file(dir / "results.json")["responses"][0];
  EXPECT_EQ(r["balanced"], false);
  EXPECT_EQ(r["main_effects"][0]["coding"], "linear");
  EXPECT_NEAR(r["main_effects"][0]["slope"].get<double>(), 2, 0.01);
  EXPECT_EQ(anova_row(r, kPathX)["df"], 1);
  EXPECT_EQ(anova_row(r, std::string(kPathX) + ":" + kPathY)["df"], 1);
  EXPECT_GT(anova_row(r, kPathY)["p"].get<double>(), 0.01);
}

TEST(Stability, FractionAndFastestStableRun) {
  json results = table({{1, 10, 0.3, "ok"}, {1, 20, 0.5, "ok"}, {2, 10, 0.9, "unstable"}, {2, 20, 0.4, "ok"}});
  results["columns"].push_back({{"name", "period1"}, {"unit", "-"}, {"role", "response"}});
  for (auto& row : results["rows"]) row["period1"] = true;
  results["rows"][1]["period1"] = false;  // fast but not period-1
  const ordered_json a = analyze(results, "y");
  EXPECT_EQ(a["stable_fraction"]["definition"], "status ok and period1 true");
  EXPECT_EQ(a["stable_fraction"]["stable"], 2);
  EXPECT_DOUBLE_EQ(a["stable_fraction"]["fraction"].get<double>(), 0.5);
  EXPECT_EQ(a["stable_fraction"]["by_factor"][0]["levels"][0]["fraction"], 0.5);
  EXPECT_EQ(a["fastest_stable"]["run_index"], 3);
  EXPECT_EQ(a["fastest_stable"]["value"], 0.4);
  EXPECT_EQ(a["fastest_stable"]["factors"], (ordered_json{{"a", 2.0}, {"b", 20.0}}));
  EXPECT_EQ(a["responses"][1]["kind"], "bool");
  EXPECT_TRUE(analyze(results)["fastest_stable"]["run_index"].is_null()) << "no response named speed";
}

TEST(AnalysisText, ShowsTheTablesAndTheBestRun) {
  const json results = table({{1, 10, 3, "ok"},
                              {1, 10, 5, "ok"},
                              {2, 10, 4, "ok"},
                              {2, 10, 6, "failed"},
                              {1, 20, 6, "ok"},
                              {1, 20, 8, "ok"},
                              {2, 20, 10, "ok"},
                              {2, 20, 12, "ok"}});
  const std::string text = analysis_text(analyze(results, "y"));
  EXPECT_THAT(text, HasSubstr("Response y [m/s]: 7 runs analysed; excluded: 1 failed"));
  EXPECT_THAT(text, HasSubstr("sequential (Type I)"));
  EXPECT_THAT(text, HasSubstr("design not balanced"));
  EXPECT_THAT(text, HasSubstr("a:b"));
  EXPECT_THAT(text, HasSubstr("residual"));
  EXPECT_THAT(text, HasSubstr("Stable runs (status ok): 7 of 8"));
  EXPECT_THAT(text, HasSubstr("Fastest stable run (y): run 7, y = 12 at a = 2.0 b = 20.0"));
}

TEST(AnalysisInput, ATableWithoutRowsIsAnInputError) {
  json results = table({});
  results.erase("rows");
  EXPECT_THROW(analyze(results), InputError);
  ScratchDir dir;
  testing::write_file(dir / "results.json", "[");
  try {
    analyze_file(dir / "results.json");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("results.json: not valid JSON"));
  }
}

}  // namespace
}  // namespace sprawl::doe
