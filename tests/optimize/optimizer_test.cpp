// The optimizer's bookkeeping: requests, seeds, failures, the cache, parallel multi-start and
// the output files (optimize/optimizer.h).
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "optimize/journal.h"
#include "optimize/optimizer.h"
#include "optimize_test_util.h"

namespace sprawl::opt {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using testing::analytic;
using testing::CountingEvaluator;
using testing::failing;
using testing::quadratic_spec;
using testing::quiet_in;
using testing::read_file;
using testing::ScratchDir;

TEST(Request, SetHoldsBaseSimulationVariablesAndCoupledPaths) {
  ScratchDir dir;
  json spec = quadratic_spec("LN_SBPLX", 20);
  spec["base"] = {{"set", {{"gait.stride_period", 0.13}}}};
  spec["simulation"] = {{"duration", 3.0}};
  spec["variables"][0]["couple"] = {{"hip.damping", {{"scale", 0.0046}}}};
  std::vector<doe::RunRequest> seen;
  std::mutex mutex;
  const Result r = optimize(
      parse_spec(spec, dir / "opt.json", nullptr),
      [&](const doe::RunRequest& q) {
        std::lock_guard<std::mutex> lock(mutex);
        seen.push_back(q);
        return analytic(q);
      },
      quiet_in(dir.str()));
  ASSERT_EQ(static_cast<int>(seen.size()), r.simulated);
  ASSERT_FALSE(seen.empty());
  std::set<std::uint64_t> seeds;
  for (const auto& q : seen) {
    EXPECT_EQ(q.set["gait.stride_period"], 0.13);
    EXPECT_EQ(q.set["simulation.duration"], 3.0);
    EXPECT_EQ(q.set["x"], q.factors["x"]);
    EXPECT_EQ(q.set["y"], q.factors["y"]);
    EXPECT_DOUBLE_EQ(q.set["hip.damping"].get<double>(), 0.0046 * q.factors["x"].get<double>());
    EXPECT_EQ(q.factors.size(), 2u);
    EXPECT_EQ(q.set.size(), 5u);
    seeds.insert(q.seed);
  }
  EXPECT_EQ(seeds.size(), seen.size());  // distinct points, distinct seeds
  // best.json holds the overrides: base set, variables and coupled paths (not simulation.*).
  ASSERT_TRUE(r.found);
  const ordered_json best = ordered_json::parse(read_file(dir / "best.json"));
  EXPECT_EQ(best, r.best_set);
  EXPECT_EQ(best["gait.stride_period"], 0.13);
  EXPECT_EQ(best["x"], r.best_point["x"]);
  EXPECT_DOUBLE_EQ(best["hip.damping"].get<double>(), 0.0046 * r.best_point["x"].get<double>());
  EXPECT_FALSE(best.contains("simulation.duration"));
}

TEST(Request, SeedDependsOnlyOnSpecSeedAndPoint) {
  // The same spec seed gives the same seed to the same point under another algorithm.
  std::map<std::string, std::uint64_t> first;
  for (const char* algorithm : {"LN_SBPLX", "LN_COBYLA"}) {
    ScratchDir dir;
    json spec = quadratic_spec(algorithm, 30);
    bool overlap = false;
    optimize(
        parse_spec(spec, dir / "opt.json", nullptr),
        [&](const doe::RunRequest& q) {
          const auto [it, fresh] = first.emplace(q.factors.dump(), q.seed);
          if (!fresh) {
            EXPECT_EQ(it->second, q.seed);
            overlap = true;
          }
          return analytic(q);
        },
        quiet_in(dir.str()));
    if (std::string(algorithm) == "LN_COBYLA") {
      EXPECT_TRUE(overlap);  // both start at (0, 0)
    }
  }
  // Another spec seed gives the point another seed.
  ScratchDir dir;
  json spec = quadratic_spec("LN_SBPLX", 5);
  spec["seed"] = 4;
  optimize(
      parse_spec(spec, dir / "opt.json", nullptr),
      [&](const doe::RunRequest& q) {
        const auto it = first.find(q.factors.dump());
        if (it != first.end()) {
          EXPECT_NE(it->second, q.seed);
        }
        return analytic(q);
      },
      quiet_in(dir.str()));
}

TEST(PointKey, IsHexFloatPerCoordinate) {
  EXPECT_EQ(point_key({0.5, -1.0, 3.0}), "0x1p-1,-0x1p+0,0x1.8p+1");
  EXPECT_NE(point_key({0.1}), point_key({std::nextafter(0.1, 1.0)}));
}

class FailingEvaluator : public ::testing::TestWithParam<std::string> {};

TEST_P(FailingEvaluator, BestFeasiblePointIsReturnedAndFailuresAreMarked) {
  ScratchDir dir;
  json spec = quadratic_spec(GetParam(), 400);
  spec["objective"] = {{"maximize", "s"}};  // s = x + y: best would be (1, 1), inside the failures
  if (GetParam().rfind("MULTISTART", 0) == 0) spec["starts"] = 3;
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), failing, quiet_in(dir.str()));
  ASSERT_TRUE(r.found);
  EXPECT_LE(r.best_point["x"].get<double>(), 0.6);
  EXPECT_LE(r.best_point["y"].get<double>(), 0.5);
  // The optimum is the corner (0.6, 0.5) of the region that runs, s = 1.1; how close a method
  // gets to a corner of failures varies (COBYLA stalls on the 0/1 status constraint at y = 0.5).
  EXPECT_GT(r.best_objective, 0.9);
  EXPECT_LE(r.best_objective, 1.1);
  int threw = 0, unstable = 0;
  double best_feasible = -1e300;
  for (const auto& row : r.history["rows"]) {
    const double x = row["x"].get<double>(), y = row["y"].get<double>();
    if (x > 0.6) {
      ++threw;
      EXPECT_EQ(row["status"], "failed");
      EXPECT_NE(row["failure_reason"].get<std::string>().find("solver diverged"), std::string::npos);
    } else if (y > 0.5) {
      ++unstable;
      EXPECT_EQ(row["status"], "unstable");
      EXPECT_EQ(row["failure_reason"], "nose_dive");
    } else {
      EXPECT_EQ(row["status"], "ok");
    }
    if (row["feasible"].get<bool>()) best_feasible = std::max(best_feasible, row["objective"].get<double>());
    if (row["status"] != "ok") {
      EXPECT_FALSE(row["feasible"].get<bool>());
      EXPECT_TRUE(row["objective"].is_null());
      EXPECT_TRUE(std::isfinite(row["value"].get<double>()));
    }
  }
  EXPECT_GT(threw + unstable, 0) << "the search never entered the failing regions";
  EXPECT_EQ(r.best_objective, best_feasible);
  EXPECT_EQ(r.history["rows"][static_cast<std::size_t>(r.best_index)]["objective"].get<double>(), r.best_objective);
}

INSTANTIATE_TEST_SUITE_P(Algorithms, FailingEvaluator,
                         ::testing::Values("LN_SBPLX", "LN_COBYLA", "LN_BOBYQA", "GN_DIRECT_L", "GN_CRS2_LM",
                                           "GN_ISRES", "MULTISTART:LN_NELDERMEAD"),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           std::string s = p.param;
                           for (char& c : s)
                             if (c == ':') c = '_';
                           return s;
                         });

TEST(FailingEvaluator, BadRecordsBecomeFailedOrNonfiniteRows) {
  ScratchDir dir;
  json spec = quadratic_spec("GN_DIRECT_L", 60);
  spec["constraints"] = {{{"response", "stable"}, {"equals", true}}};
  // By quadrant of (x, y): a missing objective, a NaN objective, a number where a bool is
  // expected, an unknown status.
  const auto bad = [](const doe::RunRequest& q) {
    doe::RunRecord rec = analytic(q);
    const double x = testing::x_of(q), y = testing::y_of(q);
    if (x < -0.3 && y < -0.3)
      rec.responses.erase("f");
    else if (x < -0.3 && y > 0.3)
      rec.responses["f"] = std::nan("");
    else if (x > 0.3 && y > 0.3)
      rec.responses["stable"] = 1;
    else if (x > 0.3 && y < -0.3)
      rec.status = "exploded";
    return rec;
  };
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), bad, quiet_in(dir.str()));
  std::set<std::string> reasons;
  for (const auto& row : r.history["rows"]) {
    const double x = row["x"].get<double>(), y = row["y"].get<double>();
    const std::string status = row["status"], reason = row["failure_reason"];
    if (x < -0.3 && y < -0.3) {
      EXPECT_EQ(status, "failed");
      EXPECT_EQ(reason, "evaluator returned no value for: f");
    } else if (x < -0.3 && y > 0.3) {
      EXPECT_EQ(status, "nonfinite");
      EXPECT_EQ(reason, "non-finite value of: f");
    } else if (x > 0.3 && y > 0.3) {
      EXPECT_EQ(status, "failed");
      EXPECT_EQ(reason, "wrong type: stable (not a bool)");
    } else if (x > 0.3 && y < -0.3) {
      EXPECT_EQ(status, "failed");
      EXPECT_EQ(reason, "evaluator returned unknown status 'exploded'");
    } else {
      EXPECT_EQ(status, "ok");
    }
    reasons.insert(status);
  }
  EXPECT_EQ(reasons, (std::set<std::string>{"ok", "failed", "nonfinite"}));
  ASSERT_TRUE(r.found);
  EXPECT_LE(r.best_point["x"].get<double>(), 0.1);
}

TEST(Cache, APointRequestedTwiceIsSimulatedOnce) {
  // Integer variables: DIRECT's many requests round onto a 5 x 5 grid.
  ScratchDir dir;
  json spec = quadratic_spec("GN_DIRECT_L", 100);
  spec["variables"] = {{{"path", "x"}, {"bounds", {-2.0, 2.0}}, {"integer", true}},
                       {{"path", "y"}, {"bounds", {-2.4, 2.4}}, {"integer", true}}};
  spec["xtol_rel"] = 0;
  CountingEvaluator count;
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), count.as_evaluator(), quiet_in(dir.str()));
  EXPECT_EQ(count.max_per_point(), 1);
  EXPECT_EQ(count.total(), r.simulated);
  EXPECT_EQ(r.simulated, r.points);
  EXPECT_LE(r.points, 25);
  EXPECT_GT(r.evaluations, r.points);  // repeats happened and were served from the cache
  int cached = 0;
  std::set<std::string> seen;
  for (const auto& row : r.history["rows"]) {
    ASSERT_TRUE(row["x"].is_number_integer());
    const std::string key = row["x"].dump() + "," + row["y"].dump();
    EXPECT_EQ(row["cached"].get<bool>(), seen.count(key) > 0);
    seen.insert(key);
    cached += row["cached"].get<bool>();
    EXPECT_GE(row["x"].get<int>(), -2);
    EXPECT_LE(row["y"].get<int>(), 2);
  }
  EXPECT_EQ(cached, r.evaluations - r.points);
  ASSERT_TRUE(r.found);
  EXPECT_EQ(r.best_point, (ordered_json{{"x", 0}, {"y", 0}}));  // the grid point nearest (0.3, -0.2)
}

TEST(Cache, ASecondRunOfTheSameSpecSimulatesNothing) {
  ScratchDir dir;
  const Spec s = parse_spec(quadratic_spec("LN_COBYLA", 100), dir / "opt.json", nullptr);
  const Result first = optimize(s, analytic, quiet_in(dir.str()));
  const std::string history = read_file(dir / "history.json");
  CountingEvaluator count;
  const Result second = optimize(s, count.as_evaluator(), quiet_in(dir.str()));
  EXPECT_EQ(count.total(), 0);
  EXPECT_EQ(second.simulated, 0);
  EXPECT_EQ(second.replayed, first.points);
  EXPECT_EQ(read_file(dir / "history.json"), history);
  EXPECT_EQ(second.best_point, first.best_point);
}

TEST(Multistart, ParallelEqualsSerial) {
  json spec = quadratic_spec("MULTISTART:LN_SBPLX", 240);
  spec["starts"] = 6;
  spec["constraints"] = {{{"response", "stable"}, {"equals", true}}};
  ScratchDir serial_dir, parallel_dir;
  const Spec s = parse_spec(spec, serial_dir / "opt.json", nullptr);
  CountingEvaluator serial_count, parallel_count;
  const Result serial = optimize(s, serial_count.as_evaluator(), quiet_in(serial_dir.str(), 1));
  const Result parallel = optimize(s, parallel_count.as_evaluator(), quiet_in(parallel_dir.str(), 2));
  EXPECT_EQ(serial.best_point, parallel.best_point);
  EXPECT_EQ(serial.best_objective, parallel.best_objective);
  EXPECT_EQ(serial.history, parallel.history);
  EXPECT_EQ(read_file(serial_dir / "history.json"), read_file(parallel_dir / "history.json"));
  EXPECT_EQ(read_file(serial_dir / "history.csv"), read_file(parallel_dir / "history.csv"));
  EXPECT_EQ(read_file(serial_dir / "best.json"), read_file(parallel_dir / "best.json"));
  EXPECT_EQ(serial.points, parallel.points);
  EXPECT_EQ(serial_count.max_per_point(), 1);
  EXPECT_EQ(parallel_count.max_per_point(), 1);  // a point two threads want is simulated once
  EXPECT_EQ(to_json(serial), to_json(parallel));
}

TEST(Output, HistoryCsvAndResultJson) {
  ScratchDir dir;
  json spec = quadratic_spec("LN_SBPLX", 40);
  spec["constraints"] = {{{"response", "stable"}, {"equals", true}}, {{"response", "g"}, {"max", 0.5}}};
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), failing, quiet_in(dir.str()));
  const ordered_json history = ordered_json::parse(read_file(dir / "history.json"));
  EXPECT_EQ(history, r.history);
  EXPECT_EQ(history["schema_version"], kHistorySchemaVersion);
  EXPECT_EQ(history["spec"]["hash"].get<std::string>().size(), 16u);
  std::vector<std::string> names;
  for (const auto& c : history["columns"]) names.push_back(c["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"index", "start", "step", "x", "y", "seed", "status", "failure_reason",
                                             "objective", "violation:stable==true", "violation:g<=0.5", "feasible",
                                             "cached", "value"}));
  const std::string csv = read_file(dir / "history.csv");
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line,
            "index,start,step,x,y,seed,status,failure_reason,objective,violation:stable==true,"
            "violation:g<=0.5,feasible,cached,value");
  int n = 0;
  while (std::getline(lines, line)) {
    const ordered_json& row = history["rows"][static_cast<std::size_t>(n)];
    EXPECT_EQ(line.rfind(std::to_string(n) + ",0," + std::to_string(n) + ",", 0), 0u) << line;
    if (row["status"] == "failed") {
      EXPECT_NE(line.find(",failed,evaluator threw: solver diverged,,,,false,"), std::string::npos) << line;
    }
    ++n;
  }
  EXPECT_EQ(n, r.evaluations);
  const ordered_json j = to_json(r);
  EXPECT_EQ(j["found"], r.found);
  EXPECT_EQ(j["best_point"], r.best_point);
  EXPECT_EQ(j["evaluations"], r.evaluations);
  EXPECT_EQ(j["starts"].size(), 1u);
  EXPECT_EQ(j["starts"][0]["budget"], 40);
  EXPECT_FALSE(j.contains("history"));
}

TEST(Output, ProgressLine) {
  EXPECT_EQ(progress_line(37, 150, 30, "speed", true, 0.41234567),
            "optimize: 37/150 points, 30 feasible, best speed = 0.412346");
  EXPECT_EQ(progress_line(3, 150, 0, "speed", false, 0), "optimize: 3/150 points, 0 feasible");
  EXPECT_EQ(progress_line(9, 150, 2, "speed", true, 0.25, "(0.075, 0.04, 0.12)"),
            "optimize: 9/150 points, 2 feasible, best speed = 0.25 at (0.075, 0.04, 0.12)");
}

}  // namespace
}  // namespace sprawl::opt
