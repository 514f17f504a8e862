// Robust design (optimize/uncertainty.h): seeded samples, the robust statistics on an analytic
// objective, the same search for any --jobs, resume from the journal, the spec's checks, the
// default intervals placed on the design, the nominal-value warnings and the confidence bound.
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/errors.h"
#include "core/error.h"
#include "core/scenario.h"
#include "core/scenario_io.h"
#include "optimize/optimizer.h"
#include "optimize/spec.h"
#include "optimize/uncertainty.h"
#include "optimize_test_util.h"

namespace sprawl::opt {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using testing::CountingEvaluator;
using ::testing::HasSubstr;
using testing::quiet_in;
using testing::ScratchDir;
using ::testing::StartsWith;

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
  const auto message_of = [](const json& j) {
    return test::error_of([&] {
      parse_spec(j, "robust.json", [](const std::string& p) {
        if (p != "x" && p != "y" && p != "u" && p != "hip.stiffness")
          throw InputError("", "", "unknown parameter path '" + p + "'");
      });
    });
  };
  const auto names = [](const std::string& key) { return StartsWith("robust.json: key '" + key + "': "); };
  const std::string p0 = "uncertainty.parameters[0]";
  json j = robust_spec();
  j["uncertainty"]["parameters"][0] = {{"path", "u"}, {"distribution", "normal"}, {"mean", 0}, {"sd", -1}};
  EXPECT_THAT(message_of(j), names(p0 + ".sd"));
  j["uncertainty"]["parameters"][0] = {{"path", "u"}, {"distribution", "uniform"}, {"bounds", {0.2, 0.0}}};
  EXPECT_THAT(message_of(j), names(p0 + ".bounds"));
  j["uncertainty"]["parameters"][0] = {{"path", "w"}, {"distribution", "uniform"}, {"bounds", {0.0, 0.2}}};
  EXPECT_THAT(message_of(j), names(p0 + ".path"));
  j["uncertainty"]["parameters"][0] = {{"path", "x"}, {"distribution", "uniform"}, {"bounds", {0.0, 0.2}}};
  EXPECT_THAT(message_of(j), names(p0 + ".path"));  // a variable: one value per run
  // Mostly below hip.stiffness's range (> 0): refused, not truncated.
  j["uncertainty"]["parameters"][0] = {
      {"path", "hip.stiffness"}, {"distribution", "normal"}, {"mean", 0.01}, {"sd", 0.1}};
  EXPECT_THAT(message_of(j), names(p0));
  j = robust_spec();
  j["uncertainty"]["samples"] = 0;
  EXPECT_THAT(message_of(j), names("uncertainty.samples"));
  j = robust_spec();
  j["objective"] = {{"maximize", "speed"}, {"statistic", "quantile"}};
  EXPECT_THAT(message_of(j), names("objective.q"));
  j.erase("uncertainty");
  j["objective"] = {{"maximize", "speed"}, {"statistic", "mean"}};
  EXPECT_THAT(message_of(j), names("objective.statistic"));
}

// ---- the one-sided Clopper-Pearson lower bound ----

TEST(RobustConfidence, ClopperPearsonClosedFormsAndATabulatedValue) {
  for (int n : {1, 7, 20, 50})
    for (double c : {0.5, 0.8, 0.95}) {
      EXPECT_NEAR(clopper_pearson_lower(n, n, c), std::pow(1 - c, 1.0 / n), 1e-12) << n << " " << c;  // p^n = 1 - c
      EXPECT_EQ(clopper_pearson_lower(0, n, c), 0.0);
      EXPECT_NEAR(clopper_pearson_lower(1, n, c), 1 - std::pow(c, 1.0 / n), 1e-12);  // 1 - (1 - p)^n = 1 - c
    }
  // The exact (Clopper-Pearson) 95 % interval of 19 of 20 is [0.7513, 0.9987]: its lower end is the
  // one-sided 97.5 % bound.
  EXPECT_NEAR(clopper_pearson_lower(19, 20, 0.975), 0.7513, 5e-5);
  // Bounds at c = 0.8 tabulated outside the code (bisection in p of the binomial tail
  // P(X >= k | n, p) = 1 - c, by a separate script), checked by hand: 19 of 20 solves
  // p^20 + 20 p^19 (1 - p) = 0.2 at p = 0.857568; 38 of 40 solves
  // p^40 + 40 p^39 q + 780 p^38 q^2 = 0.2 (q = 1 - p) at p = 0.896042 (at p = 0.896 the terms
  // are 0.01237 + 0.05743 + 0.12998 = 0.19977, just below 0.2); 39 of 40 at p = 0.926985.
  EXPECT_NEAR(clopper_pearson_lower(19, 20, 0.8), 0.857568, 5e-6);
  EXPECT_NEAR(clopper_pearson_lower(38, 40, 0.8), 0.896042, 5e-6);
  EXPECT_NEAR(clopper_pearson_lower(39, 40, 0.8), 0.926985, 5e-6);
  // Monotone in k; below the sample fraction; N = 20 at c = 0.8 reaches 0.9 only with 20 of 20.
  for (int k = 1; k <= 20; ++k) {
    EXPECT_LT(clopper_pearson_lower(k - 1, 20, 0.8), clopper_pearson_lower(k, 20, 0.8));
    EXPECT_LT(clopper_pearson_lower(k, 20, 0.8), k / 20.0);
  }
  EXPECT_LT(clopper_pearson_lower(19, 20, 0.8), 0.9);
  EXPECT_GE(clopper_pearson_lower(20, 20, 0.8), 0.9);
  EXPECT_THROW(clopper_pearson_lower(3, 2, 0.8), std::invalid_argument);
  EXPECT_THROW(clopper_pearson_lower(1, 2, 1.0), std::invalid_argument);
}

// u in [0, 0.18]: no sample nose-dives, so a candidate holds k of N by x alone (x + u < 0.5).
json confident_spec(int samples, double confidence) {
  json j = robust_spec(samples);
  j["uncertainty"]["parameters"][0]["bounds"] = {0.0, 0.18};
  j["constraints"][1]["confidence"] = confidence;
  return j;
}

TEST(RobustConfidence, TheConstraintHoldsOnTheBoundNotOnTheSampleFraction) {
  const Spec s = parse(confident_spec(20, 0.8));
  EXPECT_DOUBLE_EQ(s.uncertainty.confidence, 0.8);
  EXPECT_EQ(s.constraints[1].measured(), "stable_fraction_lower");
  EXPECT_EQ(s.canonical["constraints"][1]["confidence"].get<double>(), 0.8);
  EXPECT_NE(s.hash, parse(robust_spec(20)).hash);  // a journal of the plain bound is another search
  EXPECT_FALSE(parse(robust_spec(20)).canonical["constraints"][1].contains("confidence"));  // older hashes hold
  ScratchDir d;
  const Result r = optimize(s, uncertain, quiet_in(d.str(), 2));
  ASSERT_TRUE(r.found);
  int below_but_passing = 0, candidates = 0;  // 18 or 19 of 20: the plain bound takes them, this one not
  std::istringstream journal(testing::read_file(d.str() + "/evaluations.jsonl"));
  std::string text;
  std::getline(journal, text);  // the header
  while (std::getline(journal, text)) {
    const json line = json::parse(text);
    const json& resp = line["responses"];
    ASSERT_TRUE(resp.contains("samples")) << text;
    ++candidates;
    int k = 0;
    for (const auto& smp : resp["samples"]) k += smp["stable"].get<bool>() ? 1 : 0;
    ASSERT_TRUE(resp.contains("stable_fraction_lower"));
    EXPECT_DOUBLE_EQ(resp["stable_fraction_lower"].get<double>(), clopper_pearson_lower(k, 20, 0.8));
    below_but_passing += k >= 18 && k < 20 ? 1 : 0;
  }
  EXPECT_EQ(candidates, r.simulated);
  EXPECT_GT(below_but_passing, 0);  // the case tests something: 18 or 19 of 20 was seen and refused
  EXPECT_EQ(r.best_responses["stable_fraction"].get<double>(), 1.0);  // 20 of 20 is the only way at N = 20
  EXPECT_GE(r.best_responses["stable_fraction_lower"].get<double>(), 0.9);
  // The fresh re-evaluation reports the plain fraction against min.
  const ordered_json report = robust_report(s, r, uncertain, 1);
  EXPECT_EQ(report["stable_fraction_bound"].get<double>(), 0.9);
  const auto& fresh = report["reevaluated"]["robust_optimum"];
  EXPECT_EQ(fresh["holds_stable_fraction_bound"].get<bool>(), fresh["fresh"]["stable_fraction"].get<double>() >= 0.9);
}

TEST(RobustConfidence, BadLevelsAndUnreachableBoundsAreRefused) {
  const auto message_of = [](const json& j) { return test::error_of([&] { parse(j); }); };
  // (1 - 0.8)^(1/10) = 0.851 < 0.9: not even 10 of 10 could pass; 16 samples are needed.
  const std::string unreachable = message_of(confident_spec(10, 0.8));
  EXPECT_THAT(unreachable, StartsWith("robust.json: key 'constraints[1].confidence': "));
  EXPECT_THAT(unreachable, HasSubstr("at least 16 samples"));  // 0.2^(1/16) = 0.9044
  EXPECT_EQ(message_of(confident_spec(16, 0.8)), "(no error)");
  // The key starts with the constraint's confidence (the level itself or a part of it).
  EXPECT_THAT(message_of(confident_spec(20, 1.0)), StartsWith("robust.json: key 'constraints[1].confidence"));
  EXPECT_THAT(message_of(confident_spec(20, 0.0)), StartsWith("robust.json: key 'constraints[1].confidence"));
  json j = confident_spec(20, 0.8);
  j["constraints"][0]["confidence"] = 0.8;  // on period1: not a fraction
  EXPECT_THAT(message_of(j), StartsWith("robust.json: key 'constraints[0].confidence"));
}

// ---- the default intervals belong to the design; explicit ones are checked against it ----

TEST(RobustDefaults, CentredOnTheDesignBeingOptimized) {
  Scenario design;
  design.pneumatics.tau = 0.02344;  // v3's, not the stage-4 design's 29.4 ms
  design.legs.length = 0.07544;
  design.contact.friction.v_t = 1.0;
  const auto list = default_uncertainty(design);
  ASSERT_EQ(list.size(), 3u);
  for (const auto& p : list) {
    const double x = scenario_number(design, p.path);
    EXPECT_LE(p.lo, x) << p.path;
    EXPECT_GE(p.hi, x) << p.path;
    EXPECT_EQ(nominal_warning(p, x), "") << p.path;
  }
  EXPECT_EQ(list[2].path, "pneumatics.tau");
  EXPECT_NEAR(list[2].lo, 0.02144, 1e-12);  // one-sided: only a faster valve (docs/optimize.md)
  EXPECT_EQ(list[2].hi, 0.02344);
  EXPECT_NEAR(list[1].lo, 0.07344, 1e-12);
  EXPECT_NEAR(list[1].hi, 0.07744, 1e-12);
  // Through the spec: without "parameters" the list is placed on the resolved base design.
  json j = robust_spec();
  j["uncertainty"].erase("parameters");
  const Spec s = parse_spec(j, "robust.json", nullptr, [&](const std::string& d) {
    EXPECT_EQ(d, "");
    return design;
  });
  ASSERT_TRUE(s.uncertainty.defaulted);
  EXPECT_EQ(s.uncertainty.parameters[2].hi, 0.02344);
  EXPECT_TRUE(s.uncertainty.warnings.empty());
  EXPECT_EQ(s.canonical["uncertainty"]["parameters"][2]["bounds"][1].get<double>(), 0.02344);
  // Another design, another list (and another hash).
  Scenario slow = design;
  slow.pneumatics.tau = 0.0294;
  const Spec t = parse_spec(j, "robust.json", nullptr, [&](const std::string&) { return slow; });
  EXPECT_EQ(t.uncertainty.parameters[2].hi, 0.0294);
  EXPECT_NE(t.hash, s.hash);
}

TEST(RobustDefaults, AnExplicitIntervalThatMissesTheNominalIsWarnedAbout) {
  Scenario design;
  design.pneumatics.tau = 0.02344;
  const auto with = [&](const json& p) {
    json j = robust_spec();
    j["uncertainty"]["parameters"] = {p};
    return parse_spec(j, "robust.json", nullptr, [&](const std::string&) { return design; }).uncertainty.warnings;
  };
  const auto stage4 = with({{"path", "pneumatics.tau"}, {"distribution", "uniform"}, {"bounds", {0.0274, 0.0294}}});
  ASSERT_EQ(stage4.size(), 1u);
  EXPECT_NE(stage4[0].find("uncertainty.parameters[0]"), std::string::npos) << stage4[0];
  EXPECT_NE(stage4[0].find("pneumatics.tau"), std::string::npos);
  EXPECT_NE(stage4[0].find("0.02344"), std::string::npos);
  EXPECT_TRUE(with({{"path", "pneumatics.tau"}, {"distribution", "uniform"}, {"bounds", {0.02244, 0.02444}}}).empty());
  // A normal: its mean +- 3 sd. 28 +- 3 ms misses 23.44 ms; 25 +- 3 ms holds it.
  EXPECT_EQ(with({{"path", "pneumatics.tau"}, {"distribution", "normal"}, {"mean", 0.028}, {"sd", 0.001}}).size(), 1u);
  EXPECT_TRUE(with({{"path", "pneumatics.tau"}, {"distribution", "normal"}, {"mean", 0.025}, {"sd", 0.001}}).empty());
  // A path that is no scenario parameter (the analytic "u") has no nominal value to miss.
  EXPECT_TRUE(with({{"path", "u"}, {"distribution", "uniform"}, {"bounds", {5.0, 6.0}}}).empty());
}

}  // namespace
}  // namespace sprawl::opt
