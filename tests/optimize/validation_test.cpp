// Robust design's validation of the chosen point (optimize/uncertainty.h, "Validation"): a third
// seeded stream, a lucky candidate of the search rejected and a truly robust one accepted on an
// analytic stand-in, the same for any --jobs, resume from the journal, the spec's checks.
#include <cmath>
#include <set>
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

constexpr int kSearch = 20, kValidation = 30;

json validated_spec(int validation_samples) {
  json j = {
      {"name", "validated"},
      {"variables", {{{"path", "x"}, {"bounds", {0.0, 1.0}}, {"unit", "m"}}, {{"path", "y"}, {"bounds", {-1.0, 1.0}}}}},
      {"objective", {{"maximize", "speed"}, {"statistic", "mean"}}},
      {"constraints",
       {{{"response", "period1"}, {"equals", true}},
        {{"response", "stable_fraction"}, {"min", 0.9}, {"confidence", 0.8}}}},
      {"uncertainty",
       {{"parameters", {{{"path", "u"}, {"distribution", "uniform"}, {"bounds", {0.0, 0.2}}}}},
        {"samples", kSearch},
        {"seed", 4},
        {"fresh_samples", 20}}},
      {"algorithm", "SCREEN+LN_COBYLA"},
      {"screen", 12},
      {"refine", 2},
      {"max_evaluations", 30},
      {"seed", 3}};
  if (validation_samples > 0) j["uncertainty"]["validation_samples"] = validation_samples;
  return j;
}

Spec parse(const json& j) { return parse_spec(j, "validated.json", nullptr); }

// The known rule. speed = x - y^2. A candidate with x <= 0.6 is stable on every model (true
// stable fraction 1). One with x > 0.6 is stable only on the search's own models (the values of u
// the search draws): 20 of 20 in the search, true fraction 0 -- the winner's curse taken to its
// end, a lucky pocket that a per-candidate bound on the search's samples cannot see. The nominal
// run (u not set) is stable.
struct Pocket {
  std::set<double> search_u;
  doe::RunRecord operator()(const doe::RunRequest& r) const {
    const double x = testing::x_of(r), y = testing::y_of(r);
    bool stable = true;
    if (r.set.contains("u") && x > 0.6) stable = search_u.count(r.set["u"].get<double>()) > 0;
    doe::RunRecord rec;
    rec.responses = {{"speed", x - y * y}, {"period1", stable}, {"period1_residual", stable ? 0.01 : 0.2}};
    return rec;
  }
};

Pocket pocket_of(const Spec& s) {
  Pocket p;
  for (const auto& row : draw_samples(s.uncertainty, s.uncertainty.samples, s.uncertainty.seed))
    p.search_u.insert(row[0]);
  return p;
}

TEST(RobustValidation, ThreeDistinctSeededStreams) {
  const Spec s = parse(validated_spec(kValidation));
  EXPECT_EQ(s.uncertainty.validation_samples, kValidation);
  for (std::uint64_t seed : {0ULL, 1ULL, 4ULL, 12345ULL}) {
    EXPECT_NE(validation_stream(seed), seed);
    EXPECT_NE(validation_stream(seed), fresh_stream(seed));
    EXPECT_EQ(validation_stream(seed), validation_stream(seed));  // seeded, no state
  }
  const auto search = draw_samples(s.uncertainty, kSearch, 4);
  const auto fresh = draw_samples(s.uncertainty, 50, fresh_stream(4));
  const auto validation = draw_samples(s.uncertainty, kValidation, validation_stream(4));
  EXPECT_EQ(validation, draw_samples(s.uncertainty, kValidation, validation_stream(4)));  // bit for bit
  std::set<double> seen;
  for (const auto* set : {&search, &fresh, &validation})
    for (const auto& row : *set) seen.insert(row[0]);
  EXPECT_EQ(seen.size(), search.size() + fresh.size() + validation.size());  // no model shared
}

TEST(RobustValidation, ALuckyCandidateIsRejectedAndARobustOneAccepted) {
  // Without validation the search's best is in the lucky pocket (20 of 20 on its samples).
  const Spec plain = parse(validated_spec(0));
  const Pocket pocket = pocket_of(plain);
  ScratchDir d0;
  const Result cursed = optimize(plain, pocket, quiet_in(d0.str(), 2));
  ASSERT_TRUE(cursed.found);
  ASSERT_GT(cursed.best_point["x"].get<double>(), 0.6);  // the case tests something
  EXPECT_TRUE(cursed.validation.is_null());
  EXPECT_EQ(robust_report(plain, cursed, pocket, 2)["reevaluated"]["robust_optimum"]["fresh"]["stable_fraction"], 0.0);

  // With validation the same search (its journal lines are the same candidates) picks a robust point.
  const Spec s = parse(validated_spec(kValidation));
  ASSERT_EQ(pocket_of(s).search_u, pocket.search_u);
  ScratchDir d1, d2;
  CountingEvaluator count(pocket);
  const Result r1 = optimize(s, count.as_evaluator(), quiet_in(d1.str(), 1));
  const Result r2 = optimize(s, pocket, quiet_in(d2.str(), 2));
  EXPECT_EQ(to_json(r1).dump(), to_json(r2).dump());  // identical across --jobs
  EXPECT_EQ(r1.history.dump(), r2.history.dump());
  EXPECT_EQ(r1.points, cursed.points);  // validation does not steer the search
  ASSERT_TRUE(r1.found);
  EXPECT_LE(r1.best_point["x"].get<double>(), 0.6);
  const ordered_json& v = r1.validation;
  const int made = v["made"].get<int>();
  ASSERT_GE(made, 2);  // at least one lucky candidate was tried and refused
  EXPECT_EQ(count.total(), r1.simulated * (kSearch + 1) + made * (kValidation + 1));
  EXPECT_EQ(v["samples"], kValidation);
  EXPECT_EQ(v["runs"], made * (kValidation + 1));
  EXPECT_TRUE(v["passed"].get<bool>());
  EXPECT_NEAR(v["family_wise_error_bound"].get<double>(), std::min(1.0, made * 0.2), 1e-12);
  EXPECT_EQ(v["draws"].size(), static_cast<std::size_t>(kValidation));
  const auto& list = v["candidates"];
  ASSERT_EQ(list.size(), static_cast<std::size_t>(made));
  for (int k = 0; k < made; ++k) {
    const auto& c = list[static_cast<std::size_t>(k)];
    const bool last = k == made - 1;
    EXPECT_EQ(c["passed"].get<bool>(), last) << c.dump();
    EXPECT_EQ(c["search_stable_fraction"].get<double>(), 1.0);  // every one held 20 of 20 in the search
    EXPECT_EQ(c["point"]["x"].get<double>() > 0.6, !last);
    EXPECT_EQ(c["stable"].get<int>(), last ? kValidation : 0);
    if (k > 0)
      EXPECT_LE(c["objective"].get<double>(), list[static_cast<std::size_t>(k - 1)]["objective"].get<double>());
    if (!last)
      EXPECT_EQ(c["reason"].get<std::string>().rfind("failed validation: 0 of 30 validation samples stable", 0), 0u)
          << c["reason"];
    // The history row says so too, and a refused row is not feasible.
    const auto& row = r1.history["rows"][c["index"].get<std::size_t>()];
    EXPECT_EQ(row["validation"].get<std::string>(), last ? "passed" : c["reason"].get<std::string>());
    EXPECT_EQ(row["feasible"].get<bool>(), last);
  }
  EXPECT_EQ(list[static_cast<std::size_t>(made - 1)]["index"].get<int>(), r1.best_index);
  // The fresh re-evaluation is independent of both and unchanged: the robust point holds on it.
  const ordered_json report = robust_report(s, r1, pocket, 2);
  EXPECT_EQ(report["reevaluated"]["robust_optimum"]["fresh"]["stable_fraction"].get<double>(), 1.0);
  EXPECT_TRUE(report["reevaluated"]["robust_optimum"]["holds_stable_fraction_bound"].get<bool>());
}

TEST(RobustValidation, ResumeReplaysTheValidationsFromTheJournal) {
  const Spec s = parse(validated_spec(kValidation));
  const Pocket pocket = pocket_of(s);
  ScratchDir d;
  const Result once = optimize(s, pocket, quiet_in(d.str(), 2));
  CountingEvaluator count(pocket);
  const Result again = optimize(s, count.as_evaluator(), quiet_in(d.str(), 1));
  EXPECT_EQ(count.total(), 0);  // every candidate and every validation came from the journal
  EXPECT_EQ(again.validation["replayed"], once.validation["made"]);
  EXPECT_EQ(again.history.dump(), once.history.dump());
  EXPECT_EQ(again.best_point.dump(), once.best_point.dump());
  ordered_json a = again.validation, b = once.validation;
  a.erase("replayed");
  b.erase("replayed");
  EXPECT_EQ(a.dump(), b.dump());
  // A validation killed half way is made again: drop the journal's last line (a validation).
  const std::string path = d.str() + "/evaluations.jsonl";
  std::string text = testing::read_file(path);
  text.pop_back();
  text = text.substr(0, text.rfind('\n') + 1);
  testing::write_file(path, text);
  CountingEvaluator count2(pocket);
  const Result third = optimize(s, count2.as_evaluator(), quiet_in(d.str(), 2));
  EXPECT_EQ(count2.total(), kValidation + 1);
  EXPECT_EQ(third.best_point.dump(), once.best_point.dump());
  // validation_samples is part of the hash: another count is another search.
  json j = validated_spec(kValidation + 1);
  EXPECT_NE(parse(j).hash, s.hash);
  EXPECT_EQ(parse(validated_spec(0)).canonical["uncertainty"].contains("validation_samples"), false);
}

TEST(RobustValidation, BadSpecsAreRefusedNamingTheKey) {
  const auto key_of = [](const json& j) {
    try {
      parse(j);
    } catch (const InputError& e) {
      return e.key() + " | " + e.what();
    }
    return std::string("(accepted)");
  };
  const auto key = [&](const json& j) {
    const std::string k = key_of(j);
    return k.substr(0, k.find(" | "));
  };
  json j = validated_spec(0);
  j["uncertainty"]["validation_samples"] = 0;
  EXPECT_EQ(key(j), "uncertainty.validation_samples");
  j["uncertainty"]["validation_samples"] = "many";
  EXPECT_EQ(key(j), "uncertainty.validation_samples");
  // Nothing to validate without a stable_fraction min.
  j = validated_spec(kValidation);
  j["constraints"].erase(1);
  EXPECT_EQ(key(j), "uncertainty.validation_samples");
  // 10 of 10 cannot reach 0.9 at 80 %: the validation could never pass.
  j = validated_spec(10);
  const std::string text = key_of(j);
  EXPECT_EQ(text.substr(0, text.find(" | ")), "constraints[1].confidence");
  EXPECT_NE(text.find("at least 16 validation samples"), std::string::npos) << text;
  EXPECT_EQ(key_of(validated_spec(16)), "(accepted)");
}

}  // namespace
}  // namespace sprawl::opt
