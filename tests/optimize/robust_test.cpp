// Robust design (optimize/uncertainty.h): seeded samples, the robust statistics on an analytic
// objective, the same search for any --jobs, resume from the journal, and the spec's checks.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "optimize/optimizer.h"
#include "optimize/spec.h"
#include "optimize/uncertainty.h"
#include "optimize_test_util.h"

namespace sprawl::opt {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using testing::CountingEvaluator;
using testing::quiet_in;
using testing::ScratchDir;

// speed = x - y^2 + u/10; a run is period-1 when x + u < 0.5 and fails (a nose dive) when u > 0.18;
// u is the uncertain parameter (0 in the nominal run, which does not set it).
doe::RunRecord uncertain(const doe::RunRequest& r) {
  const double x = testing::x_of(r), y = testing::y_of(r);
  const double u = r.set.contains("u") ? r.set["u"].get<double>() : 0.0;
  doe::RunRecord rec;
  rec.responses = {{"speed", x - y * y + u / 10}, {"period1", x + u < 0.5}, {"period1_residual", x + u}};
  if (u > 0.18) {
    rec.status = "unstable";
    rec.failure_reason = "nose_dive";
  }
  return rec;
}

json robust_spec(int samples = 10) {
  return {
      {"name", "robust"},
      {"variables",
       {{{"path", "x"}, {"bounds", {-1.0, 1.0}}, {"unit", "m"}}, {{"path", "y"}, {"bounds", {-1.0, 1.0}}}}},
      {"objective", {{"maximize", "speed"}, {"statistic", "mean"}}},
      {"constraints", {{{"response", "period1"}, {"equals", true}}, {{"response", "stable_fraction"}, {"min", 0.9}}}},
      {"uncertainty",
       {{"parameters", {{{"path", "u"}, {"distribution", "uniform"}, {"bounds", {0.0, 0.2}}}}},
        {"samples", samples},
        {"seed", 4},
        {"fresh_samples", 20}}},
      {"algorithm", "SCREEN+LN_COBYLA"},
      {"screen", 12},
      {"refine", 2},
      {"max_evaluations", 40},
      {"seed", 3}};
}

Spec parse(const json& j) { return parse_spec(j, "robust.json", nullptr); }

TEST(RobustSamples, SeededAndIndependentOfTheCount) {
  const Spec s = parse(robust_spec());
  const auto a = draw_samples(s.uncertainty, 10, 4), b = draw_samples(s.uncertainty, 25, 4);
  ASSERT_EQ(a.size(), 10u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]) << i;  // bit for bit
    EXPECT_GE(a[i][0], 0.0);
    EXPECT_LT(a[i][0], 0.2);
  }
  EXPECT_NE(a, draw_samples(s.uncertainty, 10, 5));
  EXPECT_NE(a[0], draw_samples(s.uncertainty, 1, fresh_stream(4))[0]);  // the fresh stream is another
}

TEST(RobustSamples, NormalTruncatedToTheParameterRange) {
  // hip.stiffness must be > 0 (core/scenario_io.h): N(0.02, 0.01) puts 2.3 % below 0, truncated
  // (drawn again), not clamped: every value is > 0 and the tail near 0 is still there.
  json j = robust_spec();
  j["uncertainty"]["parameters"] = {
      {{"path", "hip.stiffness"}, {"distribution", "normal"}, {"mean", 0.02}, {"sd", 0.01}}};
  const Spec s = parse(j);
  ASSERT_TRUE(s.uncertainty.parameters[0].truncated);
  const auto x = draw_samples(s.uncertainty, 2000, 1);
  int near_zero = 0;
  for (const auto& row : x) {
    ASSERT_GT(row[0], 0.0);
    near_zero += row[0] < 0.002 ? 1 : 0;
  }
  EXPECT_GT(near_zero, 5);  // about 26 expected
}

TEST(RobustStatistics, QuantileInterpolates) {
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.1), 1.3);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({7}, 0.9), 7);
}

TEST(RobustStatistics, MeanQuantileAndStableFractionOfACandidate) {
  json j = robust_spec(16);
  j["objective"] = {{"maximize", "speed"}, {"statistic", "quantile"}, {"q", 0.25}};
  const Spec s = parse(j);
  EXPECT_EQ(s.objective, "speed_q0.25");
  const auto samples = draw_samples(s.uncertainty, 16, 4);
  const double x = 0.35, y = 0.5;
  doe::RunRequest nominal = point_request(s, {x, y});
  for (int jobs : {1, 2}) {
    const doe::RunRecord rec =
        robust_record(s.uncertainty, samples, "speed", "quantile", 0.25, uncertain, nominal, jobs);
    std::vector<double> speeds;
    int stable = 0;
    for (const auto& row : samples) {
      const double u = row[0];
      speeds.push_back(u > 0.18 ? 0.0 : x - y * y + u / 10);  // a failed sample counts 0
      stable += u <= 0.18 && x + u < 0.5;
    }
    double mean = 0;
    for (double v : speeds) mean += v / 16;
    ASSERT_GT(stable, 0);
    ASSERT_LT(stable, 16);        // the case tests something: some samples are unstable
    EXPECT_EQ(rec.status, "ok");  // the nominal run's
    EXPECT_DOUBLE_EQ(rec.responses["speed"].get<double>(), x - y * y);
    EXPECT_DOUBLE_EQ(rec.responses["stable_fraction"].get<double>(), stable / 16.0);
    EXPECT_NEAR(rec.responses["speed_mean"].get<double>(), mean, 1e-15);
    EXPECT_DOUBLE_EQ(rec.responses["speed_q0.25"].get<double>(), quantile(speeds, 0.25));
    ASSERT_EQ(rec.responses["samples"].size(), 16u);
    EXPECT_EQ(rec.responses["samples"][0]["at"]["u"].get<double>(), samples[0][0]);
  }
}

TEST(RobustSearch, SameForAnyJobsAndSaferThanTheNominalOptimum) {
  const Spec s = parse(robust_spec());
  ScratchDir d1, d2;
  CountingEvaluator count(uncertain);
  const Result r1 = optimize(s, count.as_evaluator(), quiet_in(d1.str(), 1));
  const Result r2 = optimize(s, uncertain, quiet_in(d2.str(), 2));
  EXPECT_EQ(to_json(r1).dump(), to_json(r2).dump());
  EXPECT_EQ(r1.history.dump(), r2.history.dump());
  EXPECT_EQ(count.total(), r1.points * 11);  // nominal + 10 samples per candidate
  ASSERT_TRUE(r1.found);
  ASSERT_TRUE(r1.nominal_found);
  EXPECT_GE(r1.best_responses["stable_fraction"].get<double>(), 0.9);
  // The nominal optimum sits nearer x = 0.5, where the uncertain models lose period-1.
  const double x_robust = r1.best_point["x"].get<double>(), x_nominal = r1.nominal_point["x"].get<double>();
  EXPECT_LT(x_robust, x_nominal);
  EXPECT_LT(x_nominal, 0.5);
  const ordered_json report = robust_report(s, r1, uncertain, 2);
  EXPECT_EQ(report.dump(), robust_report(s, r1, uncertain, 1).dump());
  EXPECT_EQ(report["fresh_draws"].size(), 20u);
  const double fresh_robust = report["reevaluated"]["robust_optimum"]["fresh"]["stable_fraction"].get<double>();
  const double fresh_nominal = report["reevaluated"]["nominal_optimum"]["fresh"]["stable_fraction"].get<double>();
  EXPECT_GT(fresh_robust, fresh_nominal);
  EXPECT_GT(report["price_of_robustness"]["nominal_speed"].get<double>(), 0);
}

TEST(RobustSearch, ResumesFromItsJournalAndRefusesAnotherSamplesJournal) {
  json j = robust_spec();
  const Spec full = parse(j);
  ScratchDir whole, parts;
  const Result once = optimize(full, uncertain, quiet_in(whole.str()));
  j["max_evaluations"] = 20;  // stopped half way (max_evaluations is outside the hash)
  const Result half = optimize(parse(j), uncertain, quiet_in(parts.str()));
  EXPECT_LT(half.points, once.points);
  CountingEvaluator count(uncertain);
  const Result resumed = optimize(full, count.as_evaluator(), quiet_in(parts.str()));
  EXPECT_EQ(resumed.replayed, half.points);
  EXPECT_EQ(count.total(), (once.points - half.points) * 11);
  EXPECT_EQ(resumed.history.dump(), once.history.dump());
  EXPECT_EQ(resumed.best_point.dump(), once.best_point.dump());
  EXPECT_EQ(resumed.nominal_point.dump(), once.nominal_point.dump());
  // fresh_samples changes no candidate (outside the hash); samples does.
  j["max_evaluations"] = 40;
  j["uncertainty"]["fresh_samples"] = 30;
  EXPECT_EQ(parse(j).hash, full.hash);
  j["uncertainty"]["samples"] = 11;
  EXPECT_THROW(optimize(parse(j), uncertain, quiet_in(parts.str())), InputError);
}

TEST(RobustSpec, NoUncertaintyKeepsTheCanonicalForm) {
  json j = robust_spec();
  j.erase("uncertainty");
  j["objective"] = {{"maximize", "speed"}};
  j["constraints"] = {{{"response", "period1"}, {"equals", true}}};
  const Spec s = parse(j);
  EXPECT_FALSE(s.uncertainty.enabled);
  EXPECT_FALSE(s.canonical.contains("uncertainty"));
  EXPECT_EQ(s.canonical["objective"].dump(), R"({"maximize":"speed"})");
}

TEST(RobustSpec, BadInputNamesTheKey) {
  const auto key_of = [](const json& j) {
    try {
      parse_spec(j, "robust.json", [](const std::string& p) {
        if (p != "x" && p != "y" && p != "u" && p != "hip.stiffness")
          throw InputError("", "", "unknown parameter path '" + p + "'");
      });
    } catch (const InputError& e) {
      return e.key();
    }
    return std::string("(accepted)");
  };
  const std::string p0 = "uncertainty.parameters[0]";
  json j = robust_spec();
  j["uncertainty"]["parameters"][0] = {{"path", "u"}, {"distribution", "normal"}, {"mean", 0}, {"sd", -1}};
  EXPECT_EQ(key_of(j), p0 + ".sd");
  j["uncertainty"]["parameters"][0] = {{"path", "u"}, {"distribution", "uniform"}, {"bounds", {0.2, 0.0}}};
  EXPECT_EQ(key_of(j), p0 + ".bounds");
  j["uncertainty"]["parameters"][0] = {{"path", "w"}, {"distribution", "uniform"}, {"bounds", {0.0, 0.2}}};
  EXPECT_EQ(key_of(j), p0 + ".path");
  j["uncertainty"]["parameters"][0] = {{"path", "x"}, {"distribution", "uniform"}, {"bounds", {0.0, 0.2}}};
  EXPECT_EQ(key_of(j), p0 + ".path");  // a variable: one value per run
  // Mostly below hip.stiffness's range (> 0): refused, not truncated.
  j["uncertainty"]["parameters"][0] = {
      {"path", "hip.stiffness"}, {"distribution", "normal"}, {"mean", 0.01}, {"sd", 0.1}};
  EXPECT_EQ(key_of(j), p0);
  j = robust_spec();
  j["uncertainty"]["samples"] = 0;
  EXPECT_EQ(key_of(j), "uncertainty.samples");
  j = robust_spec();
  j["objective"] = {{"maximize", "speed"}, {"statistic", "quantile"}};
  EXPECT_EQ(key_of(j), "objective.q");
  j.erase("uncertainty");
  j["objective"] = {{"maximize", "speed"}, {"statistic", "mean"}};
  EXPECT_EQ(key_of(j), "objective.statistic");
}

}  // namespace
}  // namespace sprawl::opt
