// Robust design's validation of the chosen point (optimize/uncertainty.h, "Validation"): a third
// seeded stream, a lucky candidate of the search rejected and a truly robust one accepted on an
// analytic stand-in, the same for any --jobs, resume from the journal, the spec's checks.
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/errors.h"
#include "core/error.h"
#include "doe/seed.h"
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

// The known rule. speed = x - y^2. A candidate with x <= robust_up_to (0.6) is stable on every
// model (true stable fraction 1). One with x above is stable only on the search's own models (the
// values of u the search draws): 20 of 20 in the search, true fraction 0 -- the winner's curse
// taken to its end, a lucky pocket that a per-candidate bound on the search's samples cannot see.
// The nominal run (u not set) is stable. Every run's seed and u are logged (`runs`, when set).
struct RunLog {
  std::mutex mutex;
  std::map<std::uint64_t, ordered_json> by_seed;  // seed -> u (null: a nominal run)
};
struct Pocket {
  std::set<double> search_u;
  double robust_up_to = 0.6;
  std::shared_ptr<RunLog> runs;
  doe::RunRecord operator()(const doe::RunRequest& r) const {
    const double x = testing::x_of(r), y = testing::y_of(r);
    if (runs) {
      std::lock_guard<std::mutex> lock(runs->mutex);
      runs->by_seed[r.seed] = r.set.contains("u") ? r.set["u"] : ordered_json();
    }
    bool stable = true;
    if (r.set.contains("u") && x > robust_up_to) stable = search_u.count(r.set["u"].get<double>()) > 0;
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
    EXPECT_NE(validation_stream(seed), validation_stream(seed + 1));  // each seed its own stream
  }
  const auto search = draw_samples(s.uncertainty, kSearch, 4);
  const auto fresh = draw_samples(s.uncertainty, 50, fresh_stream(4));
  const auto validation = draw_samples(s.uncertainty, kValidation, validation_stream(4));
  ASSERT_FALSE(search.empty() || fresh.empty() || validation.empty());
  EXPECT_EQ(draw_samples(s.uncertainty, kValidation, validation_stream(4)), validation);  // seeded, no state
  EXPECT_NE(search[0][0], fresh[0][0]);  // the streams' first models differ
  EXPECT_NE(search[0][0], validation[0][0]);
  EXPECT_NE(fresh[0][0], validation[0][0]);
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
  // Validation does not steer the search: the same rows, but for the validation column and the
  // refused rows' verdict.
  ASSERT_EQ(r1.history["rows"].size(), cursed.history["rows"].size());
  int refused = 0;
  for (std::size_t i = 0; i < r1.history["rows"].size(); ++i) {
    ordered_json a = r1.history["rows"][i], b = cursed.history["rows"][i];
    const std::string verdict = a["validation"].get<std::string>();
    if (!verdict.empty() && verdict != "passed") {
      ++refused;
      EXPECT_TRUE(b["feasible"].get<bool>()) << i;
      EXPECT_FALSE(a["feasible"].get<bool>()) << i;
      a.erase("feasible");
      b.erase("feasible");
    }
    a.erase("validation");
    EXPECT_EQ(a.dump(), b.dump()) << i;
  }
  EXPECT_GE(refused, 1);
  ASSERT_TRUE(r1.found);
  EXPECT_LE(r1.best_point["x"].get<double>(), 0.6);
  const ordered_json& v = r1.validation;
  const int made = v["made"].get<int>();
  ASSERT_GE(made, 2);  // at least one lucky candidate was tried and refused
  EXPECT_EQ(count.total(), r1.simulated * (kSearch + 1) + made * (kValidation + 1));
  EXPECT_EQ(v["samples"], kValidation);
  EXPECT_EQ(v["runs"], made * (kValidation + 1));
  EXPECT_TRUE(v["passed"].get<bool>());
  // Bonferroni over every feasible candidate (any could have been the one validated), not the made.
  std::set<std::string> feasible_points;
  for (const auto& row : cursed.history["rows"])
    if (row["feasible"].get<bool>()) feasible_points.insert(row["x"].dump() + "," + row["y"].dump());
  ASSERT_GT(feasible_points.size(), static_cast<std::size_t>(made));  // the two bounds differ here
  EXPECT_EQ(v["feasible_candidates"].get<std::size_t>(), feasible_points.size());
  EXPECT_NEAR(v["family_wise_error_bound"].get<double>(), std::min(1.0, feasible_points.size() * 0.2), 1e-12);
  EXPECT_EQ(v["status"], "passed");
  EXPECT_EQ(to_json(r1)["validation_runs"], made * (kValidation + 1));
  EXPECT_EQ(not_found_text(r1), "");
  // The screen's feasible count leaves the refused rows out.
  int screen_refused = 0;
  for (const auto& row : r1.history["rows"])
    if (row["start"] == -1 && !row["cached"].get<bool>() && !row["validation"].get<std::string>().empty() &&
        row["validation"] != "passed")
      ++screen_refused;
  EXPECT_EQ(r1.screen_feasible, cursed.screen_feasible - screen_refused);
  // A refused row nearest to the best says why it was refused.
  ASSERT_GE(r1.nearest_infeasible_index, 0);
  const auto& nearest = r1.history["rows"][static_cast<std::size_t>(r1.nearest_infeasible_index)];
  ASSERT_EQ(nearest["status"], "ok");  // here it is a refused row (found so on this stand-in)
  ASSERT_NE(nearest["validation"], "");
  EXPECT_EQ(r1.nearest_infeasible_status, nearest["validation"].get<std::string>());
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
    if (k > 0) {
      EXPECT_LE(c["objective"].get<double>(), list[static_cast<std::size_t>(k - 1)]["objective"].get<double>());
    }
    if (!last) {
      EXPECT_EQ(c["reason"].get<std::string>().rfind("failed validation: 0 of 30 validation samples stable", 0), 0u)
          << c["reason"];
    }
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
  // The first refused candidate (the search's best, x > 0.6) is re-evaluated in the same report: it fails.
  const auto& first = report["reevaluated"]["first_refused"];
  EXPECT_EQ(first["point"].dump(), list[0]["point"].dump());
  EXPECT_EQ(first["fresh"]["stable_fraction"].get<double>(), 0.0);
  EXPECT_FALSE(first["holds_stable_fraction_bound"].get<bool>());
  EXPECT_FALSE(robust_report(plain, cursed, pocket, 2)["reevaluated"].contains("first_refused"));
}

TEST(RobustValidation, ValidationRunsCarryTheValidationSeedsAndModels) {
  const Spec s = parse(validated_spec(kValidation));
  Pocket pocket = pocket_of(s);
  pocket.runs = std::make_shared<RunLog>();
  ScratchDir d;
  const Result r = optimize(s, pocket, quiet_in(d.str(), 2));
  const auto validation = draw_samples(s.uncertainty, kValidation, validation_stream(4));
  const auto& list = r.validation["candidates"];
  ASSERT_GE(list.size(), 2u);
  for (const auto& c : list) {
    const std::uint64_t seed = r.history["rows"][c["index"].get<std::size_t>()]["seed"].get<std::uint64_t>();
    const std::uint64_t vseed = doe::run_seed(seed, kValidationSeedTag);
    const auto& log = pocket.runs->by_seed;
    ASSERT_TRUE(log.count(vseed)) << "no nominal run on the validation seed of " << c.dump();
    EXPECT_TRUE(log.at(vseed).is_null());  // the nominal run
    for (int i = 0; i < kValidation; ++i) {
      const std::uint64_t si = doe::run_seed(vseed, static_cast<std::uint64_t>(i + 1));
      ASSERT_TRUE(log.count(si)) << i;
      EXPECT_EQ(log.at(si).get<double>(), validation[static_cast<std::size_t>(i)][0]) << i;
    }
  }
  // The journal's validation lines carry the same seed.
  std::istringstream journal(testing::read_file(d.str() + "/evaluations.jsonl"));
  int validation_lines = 0;
  for (std::string line; std::getline(journal, line);) {
    const json j = json::parse(line);
    if (!j.contains("validation_of")) continue;
    ++validation_lines;
    const std::string of = j["validation_of"].get<std::string>();
    bool matched = false;
    for (const auto& row : r.history["rows"])
      if (j["seed"].get<std::uint64_t>() == doe::run_seed(row["seed"].get<std::uint64_t>(), kValidationSeedTag))
        matched = true;
    EXPECT_TRUE(matched) << of;
  }
  EXPECT_EQ(validation_lines, static_cast<int>(list.size()));
}

TEST(RobustValidation, EveryFeasibleCandidateRefusedMeansNoOptimum) {
  // No robust region: every candidate is stable only on the search's models.
  const Spec s = parse(validated_spec(kValidation));
  Pocket pocket = pocket_of(s);
  pocket.robust_up_to = -1;
  ScratchDir d;
  const Result r = optimize(s, pocket, quiet_in(d.str(), 2));
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.best_index, -1);
  EXPECT_TRUE(r.best_point.is_null());
  const ordered_json& v = r.validation;
  ASSERT_GE(r.feasible_candidates, 2);
  EXPECT_EQ(v["made"].get<int>(), r.feasible_candidates);  // each was tried, none passed
  EXPECT_FALSE(v["passed"].get<bool>());
  EXPECT_EQ(v["status"], "all refused");
  EXPECT_EQ(v["family_wise_error_bound"].get<double>(), std::min(1.0, r.feasible_candidates * 0.2));
  for (const auto& c : v["candidates"]) EXPECT_FALSE(c["passed"].get<bool>());
  for (const auto& row : r.history["rows"]) EXPECT_FALSE(row["feasible"].get<bool>());
  EXPECT_EQ(not_found_text(r),
            std::to_string(r.feasible_candidates) + " feasible candidates, all refused by validation");
  EXPECT_FALSE(std::filesystem::exists(d.str() + "/best.json"));
  // robust_report re-evaluates no robust optimum.
  EXPECT_FALSE(robust_report(s, r, pocket, 2)["reevaluated"].contains("robust_optimum"));
}

TEST(RobustValidation, TheDeadlineStopsValidationWhichIsThenIncomplete) {
  // The first validation model run sleeps past max_time_s: that validation finishes (refused, a
  // lucky candidate), the next is not started, and no point is called validated. The search before
  // it takes about 0.1 s in a Release build; 5 s leaves room for a sanitizer build or a loaded
  // machine (the search must end before the deadline for a validation to start at all).
  json j = validated_spec(kValidation);
  j["max_time_s"] = 5.0;
  const Spec s = parse(j);
  const Pocket pocket = pocket_of(s);
  const auto validation = draw_samples(s.uncertainty, kValidation, validation_stream(4));
  std::set<double> validation_u;
  for (const auto& row : validation) validation_u.insert(row[0]);
  auto slept = std::make_shared<std::atomic<bool>>(false);
  const doe::Evaluator slow = [&, slept](const doe::RunRequest& r) {
    if (r.set.contains("u") && validation_u.count(r.set["u"].get<double>()) && !slept->exchange(true))
      std::this_thread::sleep_for(std::chrono::milliseconds(5500));
    return pocket(r);
  };
  ScratchDir d;
  const Result r = optimize(s, slow, quiet_in(d.str(), 1));
  ASSERT_TRUE(slept->load());
  EXPECT_FALSE(r.found);
  EXPECT_TRUE(r.validation_incomplete);
  EXPECT_EQ(r.validation["status"], "validation incomplete");
  EXPECT_EQ(r.validation["made"], 1);
  EXPECT_FALSE(r.validation["candidates"][0]["passed"].get<bool>());
  EXPECT_EQ(
      not_found_text(r).find(std::to_string(r.feasible_candidates) + " feasible candidates, validation incomplete"), 0u)
      << not_found_text(r);
  // Resumed without a deadline, the validation goes on from the journal and finds the robust point.
  const Spec open = parse(validated_spec(kValidation));
  CountingEvaluator count(pocket);
  const Result again = optimize(open, count.as_evaluator(), quiet_in(d.str(), 1));
  EXPECT_TRUE(again.found);
  EXPECT_EQ(again.validation["replayed"], 1);
  EXPECT_LE(again.best_point["x"].get<double>(), 0.6);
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
  const auto message_of = [](const json& j) { return test::error_of([&] { parse(j); }); };
  const auto names = [](const std::string& key) { return StartsWith("validated.json: key '" + key + "': "); };
  json j = validated_spec(0);
  j["uncertainty"]["validation_samples"] = 0;
  EXPECT_THAT(message_of(j), names("uncertainty.validation_samples"));
  j["uncertainty"]["validation_samples"] = "many";
  EXPECT_THAT(message_of(j), names("uncertainty.validation_samples"));
  // Nothing to validate without a stable_fraction min.
  j = validated_spec(kValidation);
  j["constraints"].erase(1);
  EXPECT_THAT(message_of(j), names("uncertainty.validation_samples"));
  // 10 of 10 cannot reach 0.9 at 80 %: the validation could never pass.
  j = validated_spec(10);
  const std::string text = message_of(j);
  // The validation's count is the short one: the message names its key, not the level's.
  EXPECT_THAT(text, names("uncertainty.validation_samples"));
  EXPECT_THAT(text, HasSubstr("at least 16 validation samples"));
  EXPECT_EQ(message_of(validated_spec(16)), "(no error)");
  // The edge phase would bisect onto the search's stable_fraction boundary, the candidates
  // validation refuses: the two are refused together, and each alone is accepted.
  j = validated_spec(kValidation);
  j["edge"] = 4;  // screen 12 + edge 4 <= max_evaluations 30: only the combination is at fault
  const std::string edge = message_of(j);
  EXPECT_THAT(edge, names("edge"));
  EXPECT_THAT(edge, HasSubstr("uncertainty.validation_samples"));
  EXPECT_THAT(edge, HasSubstr("stable_fraction boundary"));
  j["uncertainty"].erase("validation_samples");
  EXPECT_EQ(message_of(j), "(no error)");
  EXPECT_EQ(message_of(validated_spec(kValidation)), "(no error)");
}

}  // namespace
}  // namespace sprawl::opt
