// The edge phase of SCREEN+<local> ("edge", optimize/optimizer.h 2c): on an analytic objective
// that rises towards a feasibility cliff, the bisections move the best point onto the boundary
// optimum; the spec key; the same history for every jobs. Resume after a kill in the phase:
// resume_test.cpp's _e cases.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "common/errors.h"
#include "core/error.h"
#include "optimize/optimizer.h"
#include "optimize_test_util.h"

namespace sprawl::opt {
namespace {

using nlohmann::json;
using testing::CountingEvaluator;
using testing::quadratic_spec;
using testing::quiet_in;
using testing::read_file;
using testing::ScratchDir;

// On [-1, 1]^2: s = x - 0.2 (y - 0.2)^2 rises towards larger x; feasible when
// g = x + 0.1 y^2 - 0.3 <= 0 (a cliff: s is largest just inside it), and beyond x = 0.5 nothing
// runs ok (status unstable, s still reported, like a nose dive's speed). On the boundary
// s = 0.3 - 0.1 y^2 - 0.2 (y - 0.2)^2, largest at y* = 0.04 / 0.3: s* = 0.3 - 0.008 / 3 (0.29733).
doe::RunRecord cliff(const doe::RunRequest& r) {
  const double x = r.factors.at("x").get<double>(), y = r.factors.at("y").get<double>();
  doe::RunRecord rec;
  rec.responses = {{"s", x - 0.2 * (y - 0.2) * (y - 0.2)}, {"g", x + 0.1 * y * y - 0.3}};
  if (x > 0.5) {
    rec.status = "unstable";
    rec.failure_reason = "nose_dive";
  }
  return rec;
}
const double kCliffBest = 0.3 - 0.008 / 3;
// The tolerance: a segment ends below 0.004 of the range (optimizer.cpp kEdgeResolution), 0.008
// here, and s rises with slope 1 in x; twice that for the boundary's curvature along y.
const double kCliffTolerance = 0.016;

json cliff_spec(int screen, int surrogate, int edge, int max_evaluations) {
  json spec = quadratic_spec("SCREEN+LN_COBYLA", max_evaluations);
  spec["objective"] = {{"maximize", "s"}};
  spec["constraints"] = {{{"response", "g"}, {"max", 0.0}}};
  spec["screen"] = screen;
  spec["refine"] = 1;
  if (surrogate > 0) spec["surrogate"] = surrogate;
  if (edge > 0) spec["edge"] = edge;
  return spec;
}

// The best feasible objective among history rows [0, end) (-inf: none).
double best_before(const json& rows, std::size_t end) {
  double best = -INFINITY;
  for (std::size_t i = 0; i < end && i < rows.size(); ++i)
    if (rows[i]["feasible"].get<bool>()) best = std::max(best, rows[i]["objective"].get<double>());
  return best;
}

TEST(Edge, BisectionsReachTheBoundaryAndTheSearchItsOptimum) {
  // A screen of 30, then 20 edge points (fewer when no target is left: the rest goes to the
  // COBYLA search from the best point), against the same screen with the 20 points given to
  // COBYLA. Per seed: the edge phase ends on the boundary (the best point's g within the
  // tolerance in x) and not below the screen's best. Over seeds 1-8 the search with it ends
  // within the tolerance of s* in at least 7 (measured: 7), the one without it in fewer.
  int reached = 0, reached_plain = 0;
  for (int seed = 1; seed <= 8; ++seed) {
    ScratchDir dir, plain_dir;
    json j = cliff_spec(30, 0, 20, 50);
    j["seed"] = seed;
    CountingEvaluator count(cliff);
    const Result r = optimize(parse_spec(j, dir / "opt.json", nullptr), count.as_evaluator(), quiet_in(dir.str()));
    ASSERT_TRUE(r.found) << "seed " << seed;
    EXPECT_EQ(count.max_per_point(), 1);
    EXPECT_LE(r.points, 50);
    const int edge = r.edge_points;
    EXPECT_GT(edge, 0) << "seed " << seed;
    EXPECT_LE(edge, 20);
    EXPECT_EQ(to_json(r)["edge"]["points"], edge);
    EXPECT_LE(r.best_objective, kCliffBest + 1e-9);  // feasible, so never beyond the optimum
    // The edge rows come right after the screen's, marked start -3, numbered by position.
    const auto& rows = r.history["rows"];
    const std::size_t end = 30 + static_cast<std::size_t>(edge);
    ASSERT_GE(rows.size(), end);
    for (std::size_t i = 0; i < 30; ++i) EXPECT_EQ(rows[i]["start"], -1);
    for (std::size_t i = 30; i < end; ++i) {
      EXPECT_EQ(rows[i]["start"], -3);
      EXPECT_EQ(rows[i]["step"], static_cast<int>(i - 30));
    }
    // The phase's best point: on the boundary.
    const double phase_best = best_before(rows, end);
    EXPECT_GE(phase_best, best_before(rows, 30));
    for (std::size_t i = 0; i < end; ++i)
      if (rows[i]["feasible"].get<bool>() && rows[i]["objective"].get<double>() == phase_best) {
        const double x = rows[i]["x"].get<double>(), y = rows[i]["y"].get<double>();
        EXPECT_GT(x + 0.1 * y * y - 0.3, -kCliffTolerance) << "seed " << seed;
        break;
      }
    reached += r.best_objective > kCliffBest - kCliffTolerance;
    json p = cliff_spec(30, 0, 0, 50);
    p["seed"] = seed;
    const Result plain = optimize(parse_spec(p, plain_dir / "opt.json", nullptr), cliff, quiet_in(plain_dir.str()));
    ASSERT_TRUE(plain.found);
    reached_plain += plain.best_objective > kCliffBest - kCliffTolerance;
    for (std::size_t i = 0; i < 30; ++i) EXPECT_EQ(plain.history["rows"][i], rows[i]);  // the same screen
  }
  EXPECT_GE(reached, 7);
  EXPECT_LT(reached_plain, reached);
}

TEST(Edge, AfterTheSurrogateAndTheSameForEveryJobs) {
  ScratchDir a, b;
  const json j = cliff_spec(12, 15, 12, 45);
  const Result one = optimize(parse_spec(j, a / "opt.json", nullptr), cliff, quiet_in(a.str(), 1));
  const Result three = optimize(parse_spec(j, b / "opt.json", nullptr), cliff, quiet_in(b.str(), 3));
  EXPECT_EQ(one.history, three.history);
  EXPECT_EQ(read_file(a / "history.csv"), read_file(b / "history.csv"));
  ASSERT_TRUE(one.found);
  EXPECT_EQ(one.surrogate_points, 15);
  EXPECT_EQ(one.edge_points, 12);
  const auto& rows = one.history["rows"];
  for (std::size_t i = 12; i < 27; ++i) EXPECT_EQ(rows[i]["start"], -2);
  for (std::size_t i = 27; i < 39; ++i) EXPECT_EQ(rows[i]["start"], -3);
  EXPECT_GT(one.best_objective, kCliffBest - kCliffTolerance);
}

TEST(Edge, WithoutAFeasiblePointOrATargetItSpendsNothing) {
  // Nothing feasible (g <= -5 never holds): no segment has a feasible end, the budget goes on.
  ScratchDir dir;
  json j = cliff_spec(10, 0, 10, 20);
  j["constraints"] = {{{"response", "g"}, {"max", -5.0}}};
  const Result r = optimize(parse_spec(j, dir / "opt.json", nullptr), cliff, quiet_in(dir.str()));
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.edge_points, 0);
  EXPECT_FALSE(to_json(r).contains("edge"));
  // Everything feasible (g <= 5 always holds, and every run is ok): a best point but no
  // infeasible row to bisect towards; the budget goes on to the local search.
  ScratchDir all_dir;
  json k = cliff_spec(10, 0, 10, 20);
  k["constraints"] = {{{"response", "g"}, {"max", 5.0}}};
  const auto always_ok = [](const doe::RunRequest& q) {
    doe::RunRecord rec = cliff(q);
    rec.status = "ok";
    rec.failure_reason.clear();
    return rec;
  };
  const Result all = optimize(parse_spec(k, all_dir / "opt.json", nullptr), always_ok, quiet_in(all_dir.str()));
  EXPECT_TRUE(all.found);
  EXPECT_EQ(all.edge_points, 0);
  EXPECT_FALSE(to_json(all).contains("edge"));
  EXPECT_GT(all.points, 10);  // the local search spent the budget the edge phase did not
}

std::string message_of(const json& j) {
  return test::error_of([&] { parse_spec(j, "opt.json", nullptr); });
}

TEST(Edge, SpecKeyIsCheckedAndOnlyInTheHashWhenUsed) {
  const json j = cliff_spec(10, 10, 0, 40);
  const Spec plain = parse_spec(j, "opt.json", nullptr);
  EXPECT_EQ(plain.edge, 0);
  EXPECT_FALSE(plain.canonical.contains("edge"));
  json k = j;
  k["edge"] = 0;  // the default written out: the same spec, the same hash
  EXPECT_EQ(parse_spec(k, "opt.json", nullptr).hash, plain.hash);
  k["edge"] = 20;  // screen 10 + surrogate 10 + 20 = 40: fits
  const Spec with = parse_spec(k, "opt.json", nullptr);
  EXPECT_EQ(with.edge, 20);
  EXPECT_EQ(with.canonical["edge"], 20);
  EXPECT_NE(with.hash, plain.hash);
  k["edge"] = 21;  // one more than the budget holds
  const std::string budget = message_of(k);
  EXPECT_NE(budget.find("max_evaluations"), std::string::npos) << budget;
  EXPECT_NE(budget.find("screen + surrogate + edge = 41"), std::string::npos) << budget;
  k["edge"] = -1;
  const std::string negative = message_of(k);
  EXPECT_NE(negative.find("'edge'"), std::string::npos) << negative;
  k["edge"] = 2.5;
  EXPECT_NE(message_of(k).find("'edge'"), std::string::npos);
  json l = quadratic_spec("LN_COBYLA", 40);  // not a SCREEN+ algorithm
  l["edge"] = 5;
  const std::string screen_only = message_of(l);
  EXPECT_NE(screen_only.find("SCREEN+"), std::string::npos) << screen_only;
}

}  // namespace
}  // namespace sprawl::opt
