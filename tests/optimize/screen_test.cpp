// SCREEN+<local>: a seeded space-filling screen, then local searches from its best points
// (optimize/optimizer.h, "SCREEN"); and the distance from the best point to the nearest
// infeasible one (Result::nearest_infeasible_*).
#include <cmath>
#include <set>
#include <tuple>
#include <vector>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "optimize/optimizer.h"
#include "optimize_test_util.h"

namespace sprawl::opt {
namespace {

using nlohmann::json;
using testing::analytic;
using testing::CountingEvaluator;
using testing::failing;
using testing::quadratic_spec;
using testing::quiet_in;
using testing::read_file;
using testing::ScratchDir;

// maximize s = x + y with g = x^2 + y^2 <= 0.5 and stable (x <= 0.1): the optimum is on both
// boundaries, x = 0.1, y = sqrt(0.49) = 0.7 (s = 0.8); y > 0.5 does not run (failing), so
// there it is x = 0.1, y = 0.5 (s = 0.6).
json screen_spec(int max_evaluations, int screen, int refine) {
  json spec = quadratic_spec("SCREEN+LN_COBYLA", max_evaluations);
  spec["objective"] = {{"maximize", "s"}};
  spec["constraints"] = {{{"response", "g"}, {"max", 0.5}}, {{"response", "stable"}, {"equals", true}}};
  spec["screen"] = screen;
  spec["refine"] = refine;
  return spec;
}

TEST(Screen, RunsTheScreenThenRefinesTheBestFeasiblePointsWithinTheBudget) {
  ScratchDir dir;
  json j = screen_spec(50, 20, 3);
  j["refine_from"] = "feasible";
  const Spec spec = parse_spec(j, dir / "opt.json", nullptr);
  EXPECT_TRUE(spec.screened);
  EXPECT_EQ(spec.nlopt_algorithm, "LN_COBYLA");
  CountingEvaluator count(failing);
  const Result r = optimize(spec, count.as_evaluator(), quiet_in(dir.str()));
  ASSERT_TRUE(r.found);
  EXPECT_LE(r.points, 50);
  EXPECT_EQ(count.total(), r.simulated);
  EXPECT_EQ(count.max_per_point(), 1);
  EXPECT_EQ(r.screen_points, 20);
  ASSERT_EQ(r.starts.size(), 3u);
  ASSERT_EQ(r.refined_rows.size(), 3u);
  const auto& rows = r.history["rows"];
  for (int i = 0; i < 20; ++i) EXPECT_EQ(rows[static_cast<std::size_t>(i)]["start"], -1) << i;
  // The local searches start from the three best feasible screen points (refine_from "feasible"),
  // best first, and each
  // budget counts its start (already simulated): 30 points left, 10 more each.
  double previous = 1e300;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& from = rows[static_cast<std::size_t>(r.refined_rows[k])];
    EXPECT_TRUE(from["feasible"].get<bool>());
    EXPECT_LE(from["objective"].get<double>(), previous);
    previous = from["objective"].get<double>();
    EXPECT_EQ(r.starts[k].x0["x"], from["x"]);
    EXPECT_EQ(r.starts[k].budget, 11);
    EXPECT_LE(r.starts[k].points, 11);
  }
  int better_than_screen = 0;
  for (const auto& row : rows)
    if (row["start"] != -1 && row["feasible"].get<bool>() &&
        row["objective"].get<double>() > rows[r.refined_rows[0]]["objective"].get<double>())
      ++better_than_screen;
  EXPECT_GT(better_than_screen, 0) << "the refinement improved nothing";
  EXPECT_LE(r.best_point["x"].get<double>(), 0.1);
  EXPECT_GT(r.best_objective, 0.5);
  EXPECT_LE(r.best_objective, 0.6 + 1e-9);
}

TEST(Screen, IsTheSameForEveryJobsAndSeedDependent) {
  ScratchDir a, b, c;
  const json j = screen_spec(60, 24, 4);
  const Result one = optimize(parse_spec(j, a / "opt.json", nullptr), failing, quiet_in(a.str(), 1));
  const Result three = optimize(parse_spec(j, b / "opt.json", nullptr), failing, quiet_in(b.str(), 3));
  EXPECT_EQ(one.history, three.history);
  EXPECT_EQ(read_file(a / "history.csv"), read_file(b / "history.csv"));
  EXPECT_EQ(one.refined_rows, three.refined_rows);
  json other = j;
  other["seed"] = 4;
  const Result reseeded = optimize(parse_spec(other, c / "opt.json", nullptr), failing, quiet_in(c.str(), 1));
  EXPECT_NE(reseeded.history["rows"][0]["x"], one.history["rows"][0]["x"]);
}

TEST(Screen, ScreenIsALatinHypercubeInTheBounds) {
  ScratchDir dir;
  json j = screen_spec(10, 10, 1);
  j["variables"][0]["bounds"] = {0.0, 4.0};
  const Result r = optimize(parse_spec(j, dir / "opt.json", nullptr), analytic, quiet_in(dir.str()));
  std::set<int> strata_x, strata_y;
  for (int i = 0; i < 10; ++i) {
    const auto& row = r.history["rows"][static_cast<std::size_t>(i)];
    strata_x.insert(static_cast<int>(std::floor(row["x"].get<double>() / 4.0 * 10)));
    strata_y.insert(static_cast<int>(std::floor((row["y"].get<double>() + 1) / 2.0 * 10)));
  }
  EXPECT_EQ(strata_x.size(), 10u);
  EXPECT_EQ(strata_y.size(), 10u);
  EXPECT_LE(r.points, 10);  // the budget is the screen: each local search has only its start
}

TEST(Screen, RefineFromPicksByFeasibilityByObjectiveOrAlternately) {
  // s = x + y is largest at infeasible points (stable is x <= 0.1), so the rankings differ.
  const auto first_rows = [](const std::string& from) {
    ScratchDir dir;
    json j = screen_spec(30, 20, 2);
    j["refine_from"] = from;
    const Result r = optimize(parse_spec(j, dir / "opt.json", nullptr), analytic, quiet_in(dir.str()));
    int best_feasible = -1, best_any = -1;
    const auto& rows = r.history["rows"];
    for (int i = 0; i < 20; ++i) {
      const auto& row = rows[static_cast<std::size_t>(i)];
      const double v = row["objective"].get<double>();
      if (best_any < 0 || v > rows[static_cast<std::size_t>(best_any)]["objective"].get<double>()) best_any = i;
      if (row["feasible"].get<bool>() &&
          (best_feasible < 0 || v > rows[static_cast<std::size_t>(best_feasible)]["objective"].get<double>()))
        best_feasible = i;
    }
    EXPECT_FALSE(rows[static_cast<std::size_t>(best_any)]["feasible"].get<bool>());
    return std::make_tuple(r.refined_rows, best_feasible, best_any);
  };
  const auto [feasible, f1, a1] = first_rows("feasible");
  EXPECT_EQ(feasible.at(0), f1);
  const auto [objective, f2, a2] = first_rows("objective");
  EXPECT_EQ(objective.at(0), a2);
  const auto [mixed, f3, a3] = first_rows("mixed");
  EXPECT_EQ(mixed, (std::vector<int>{f3, a3}));
}

TEST(Screen, SpecKeysAreCheckedAndGoIntoTheHash) {
  const json j = screen_spec(50, 20, 3);
  const Spec s = parse_spec(j, "opt.json", nullptr);
  EXPECT_EQ(s.screen, 20);
  EXPECT_EQ(s.refine, 3);
  EXPECT_EQ(s.refine_step, kDefaultRefineStep);
  json k = j;
  k["refine"] = 2;
  EXPECT_NE(parse_spec(k, "opt.json", nullptr).hash, s.hash);
  k = j;
  k["max_evaluations"] = 80;  // more budget continues the same search
  EXPECT_EQ(parse_spec(k, "opt.json", nullptr).hash, s.hash);
  k = j;
  k["max_evaluations"] = 19;
  EXPECT_THROW(parse_spec(k, "opt.json", nullptr), InputError);
  k = j;
  k["starts"] = 3;
  EXPECT_THROW(parse_spec(k, "opt.json", nullptr), InputError);
  k = j;
  k["refine_from"] = "best";
  EXPECT_THROW(parse_spec(k, "opt.json", nullptr), InputError);
  k = j;
  k["refine_step"] = 1.5;
  EXPECT_THROW(parse_spec(k, "opt.json", nullptr), InputError);
  k = j;
  k["algorithm"] = "SCREEN+GN_DIRECT_L";
  EXPECT_THROW(parse_spec(k, "opt.json", nullptr), InputError);
  k = quadratic_spec("LN_COBYLA");
  k["screen"] = 10;
  EXPECT_THROW(parse_spec(k, "opt.json", nullptr), InputError);
}

TEST(NearestInfeasible, IsTheDistanceInRangeNormalizedCoordinates) {
  // Hand-checkable: maximize f = x on x in [0, 4], y in [0, 1] (LN_COBYLA from (1, 0.5)),
  // feasible when x <= 3 ("stable" is x <= 0.1 in analytic, so a dedicated evaluator here).
  ScratchDir dir;
  json j = quadratic_spec("LN_COBYLA", 40);
  j["variables"][0]["bounds"] = {0.0, 4.0};
  j["variables"][0]["start"] = 1.0;
  j["variables"][1]["bounds"] = {0.0, 1.0};
  j["variables"][1]["start"] = 0.5;
  j["objective"] = {{"maximize", "x"}};
  j["constraints"] = {{{"response", "ok"}, {"equals", true}}};
  const doe::Evaluator evaluate = [](const doe::RunRequest& q) {
    doe::RunRecord rec;
    const double x = q.factors.at("x").get<double>();
    rec.responses = {{"x", x}, {"ok", x <= 3}};
    return rec;
  };
  const Result r = optimize(parse_spec(j, dir / "opt.json", nullptr), evaluate, quiet_in(dir.str()));
  ASSERT_TRUE(r.found);
  ASSERT_GE(r.nearest_infeasible_index, 0);
  const auto& rows = r.history["rows"];
  const auto& near = rows[static_cast<std::size_t>(r.nearest_infeasible_index)];
  EXPECT_FALSE(near["feasible"].get<bool>());
  EXPECT_GT(near["x"].get<double>(), 3.0);
  const double bx = r.best_point["x"].get<double>(), by = r.best_point["y"].get<double>();
  const double d = std::hypot((near["x"].get<double>() - bx) / 4.0, near["y"].get<double>() - by);
  EXPECT_DOUBLE_EQ(r.nearest_infeasible_distance, d);
  for (const auto& row : rows) {
    if (!row["feasible"].get<bool>()) {
      EXPECT_GE(std::hypot((row["x"].get<double>() - bx) / 4.0, row["y"].get<double>() - by), d);
    }
  }
  const nlohmann::ordered_json out = to_json(r);
  EXPECT_DOUBLE_EQ(out["nearest_infeasible"]["distance"].get<double>(), d);
  EXPECT_EQ(out["nearest_infeasible"]["point"]["x"], near["x"]);
  EXPECT_EQ(out["nearest_infeasible"]["status"], "ok");
  // Every row feasible: no nearest infeasible point, null in the JSON.
  ScratchDir all_ok;
  j["constraints"] = json::array();
  j["variables"][0]["bounds"] = {0.0, 3.0};
  const Result clean = optimize(parse_spec(j, all_ok / "opt.json", nullptr), evaluate, quiet_in(all_ok.str()));
  EXPECT_EQ(clean.nearest_infeasible_index, -1);
  EXPECT_TRUE(to_json(clean)["nearest_infeasible"].is_null());
}

TEST(NearestInfeasible, HandComputedDistance) {
  // Bounds [0, 4] x [0, 1]: (1, 0.5) to (3, 0.5) is half the x range; to (1, 0.2) is 0.3.
  Spec s =
      parse_spec({{"variables", {{{"path", "x"}, {"bounds", {0.0, 4.0}}}, {{"path", "y"}, {"bounds", {0.0, 1.0}}}}}},
                 "opt.json", nullptr);
  EXPECT_DOUBLE_EQ(normalized_distance(s, {1.0, 0.5}, {3.0, 0.5}), 0.5);
  EXPECT_DOUBLE_EQ(normalized_distance(s, {1.0, 0.5}, {1.0, 0.2}), 0.3);
  EXPECT_DOUBLE_EQ(normalized_distance(s, {0.0, 0.0}, {4.0, 1.0}), std::sqrt(2.0));
}

}  // namespace
}  // namespace sprawl::opt
