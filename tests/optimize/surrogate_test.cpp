// The surrogate phase of SCREEN+<local> (optimize/surrogate.h): the Gaussian process, the
// proposal, and the optimizer with "surrogate" (a known optimum inside a small feasible pocket,
// the same history for every jobs, the spec key; resume after a kill: resume_test.cpp).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "optimize/optimizer.h"
#include "optimize/surrogate.h"
#include "optimize_test_util.h"

namespace sprawl::opt {
namespace {

using nlohmann::json;
using testing::CountingEvaluator;
using testing::first_stalled_row;
using testing::quadratic_spec;
using testing::quiet_in;
using testing::read_file;
using testing::ScratchDir;

TEST(GaussianProcess, InterpolatesSmoothDataAndIsUncertainAwayFromIt) {
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; j += 5) {
      const double u = i / 10.0, v = j / 10.0;
      x.push_back({u, v});
      y.push_back(std::sin(3 * u) + 0.5 * v);
    }
  GaussianProcess gp;
  gp.fit(x, y);
  double m = 0, s = 0;
  gp.predict({0.35, 0.5}, m, s);  // between data points: close to the function
  EXPECT_NEAR(m, std::sin(1.05) + 0.25, 0.02);
  double m_data = 0, s_data = 0;
  gp.predict({0.3, 0.5}, m_data, s_data);
  EXPECT_NEAR(m_data, std::sin(0.9) + 0.25, 0.01);
  double m_far = 0, s_far = 0;
  gp.predict({0.35, 0.25}, m_far, s_far);  // between the rows of data: less sure
  EXPECT_GT(s_far, s_data);
  EXPECT_GT(s_far, 0);
  // Constant data: no variation to standardize by, the mean everywhere.
  GaussianProcess flat;
  flat.fit({{0.1}, {0.5}, {0.9}}, {2.0, 2.0, 2.0});
  flat.predict({0.3}, m, s);
  EXPECT_NEAR(m, 2.0, 1e-9);
}

TEST(SurrogateProposal, GoesWhereTheModelExpectsImprovementAndFeasibility) {
  // Score rises with u0; feasible only below u0 = 0.6 (h = u0 - 0.6). The proposal should be a
  // feasible-looking point at larger u0 than the best feasible one seen (0.5), not beyond the edge.
  std::vector<SurrogatePoint> pts;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 4; ++j) {
      SurrogatePoint p;
      p.u = {i / 10.0, j / 4.0};
      p.ran = true;
      p.score = p.u[0];
      p.h = p.u[0] - 0.55;
      p.feasible = p.h <= 0;
      pts.push_back(p);
    }
  const Proposal a = propose(pts, 2, 7);
  ASSERT_EQ(a.u.size(), 2u);
  EXPECT_GT(a.u[0], 0.5);
  EXPECT_LT(a.u[0], 0.62);
  EXPECT_GT(a.pof, 0.05);
  const Proposal b = propose(pts, 2, 7);  // deterministic
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(a.acquisition, b.acquisition);
}

TEST(SurrogateProposal, OneClusterLooksOnlyAroundItsCentre) {
  // Two feasible clusters: A around (0.2, 0.2), explored densely, score 1 at its centre; B at
  // (0.8, 0.8), one point of score 0.9. cluster 0 must propose within A's cubes (half-width 0.1
  // of its best point), cluster 1 within B's, cluster 2 (mod 2 centres) within A's again.
  std::vector<SurrogatePoint> pts;
  for (int i = -2; i <= 2; ++i)
    for (int j = -2; j <= 2; ++j) {
      SurrogatePoint p;
      p.u = {0.2 + 0.03 * i, 0.2 + 0.03 * j};
      p.ran = true;
      p.score = 1.0 - 0.01 * (i * i + j * j);
      p.h = -0.5;
      p.feasible = true;
      pts.push_back(p);
    }
  SurrogatePoint b;
  b.u = {0.8, 0.8};
  b.ran = true;
  b.score = 0.9;
  b.h = -0.5;
  b.feasible = true;
  pts.push_back(b);
  for (double u : {0.5, 0.1, 0.95}) {  // infeasible, slow points elsewhere
    SurrogatePoint p;
    p.u = {u, 1 - u};
    p.ran = true;
    p.score = 0.2;
    p.h = 1;
    pts.push_back(p);
  }
  const auto within = [](const Proposal& p, double cx, double cy) {
    return std::fabs(p.u[0] - cx) <= 0.1 + 1e-12 && std::fabs(p.u[1] - cy) <= 0.1 + 1e-12;
  };
  const Proposal a0 = propose(pts, 2, 11, true, 0);
  const Proposal a1 = propose(pts, 2, 11, true, 1);
  const Proposal a2 = propose(pts, 2, 11, true, 2);
  EXPECT_TRUE(within(a0, 0.2, 0.2)) << a0.u[0] << ", " << a0.u[1];
  EXPECT_TRUE(within(a1, 0.8, 0.8)) << a1.u[0] << ", " << a1.u[1];
  EXPECT_FALSE(within(a1, 0.2, 0.2));
  EXPECT_TRUE(within(a2, 0.2, 0.2));
  // Outside the local phase the cluster is ignored: the global candidates are there too.
  const Proposal g = propose(pts, 2, 11, false, 1);
  EXPECT_EQ(g.u, propose(pts, 2, 11, false, -1).u);
}

// maximize s = x + y on [-1, 1]^2, feasible only in a disc of radius 0.12 around (-0.5, 0.4)
// ("g" = distance <= 0.12; 1.1 % of the box), and nothing runs for x > 0.6 (status unstable, a
// speed-like s still reported). The optimum is the disc's point in the direction (1, 1):
// s* = -0.1 + 0.12 * sqrt(2) = 0.0697.
doe::RunRecord pocket(const doe::RunRequest& r) {
  const double x = r.factors.at("x").get<double>(), y = r.factors.at("y").get<double>();
  doe::RunRecord rec;
  rec.responses = {{"s", x + y}, {"g", std::hypot(x + 0.5, y - 0.4)}};
  if (x > 0.6) {
    rec.status = "unstable";
    rec.failure_reason = "nose_dive";
  }
  return rec;
}
const double kPocketBest = -0.1 + 0.12 * std::sqrt(2.0);

json pocket_spec(int screen, int surrogate, int max_evaluations) {
  json spec = quadratic_spec("SCREEN+LN_COBYLA", max_evaluations);
  spec["objective"] = {{"maximize", "s"}};
  spec["constraints"] = {{{"response", "g"}, {"max", 0.12}}};
  spec["screen"] = screen;
  spec["refine"] = 1;
  spec["refine_step"] = 0.02;
  if (surrogate > 0) spec["surrogate"] = surrogate;
  return spec;
}

TEST(Surrogate, FindsTheOptimumInsideASmallFeasiblePocket) {
  for (int seed : {1, 2, 3}) {
    ScratchDir dir;
    json j = pocket_spec(15, 35, 60);
    j["seed"] = seed;
    const Spec spec = parse_spec(j, dir / "opt.json", nullptr);
    CountingEvaluator count(pocket);
    const Result r = optimize(spec, count.as_evaluator(), quiet_in(dir.str()));
    ASSERT_TRUE(r.found) << "seed " << seed;
    EXPECT_EQ(count.max_per_point(), 1);
    EXPECT_LE(r.points, 60);
    EXPECT_EQ(r.surrogate_points, 35);
    EXPECT_LE(r.best_objective, kPocketBest + 1e-9);
    EXPECT_GT(r.best_objective, kPocketBest - 0.01) << "seed " << seed;
    // The surrogate's rows come right after the screen's, marked start -2.
    const auto& rows = r.history["rows"];
    for (int i = 0; i < 15; ++i) EXPECT_EQ(rows[static_cast<std::size_t>(i)]["start"], -1);
    for (int i = 15; i < 50; ++i) EXPECT_EQ(rows[static_cast<std::size_t>(i)]["start"], -2);
    EXPECT_EQ(to_json(r)["surrogate"]["points"], 35);
  }
}

TEST(Surrogate, TheScreenAndCobylaAloneMissThePocket) {
  // The same budget without the surrogate: a screen of 50 and one COBYLA search (a check that
  // the pocket is hard, so the test above says something about the surrogate).
  int missed = 0;
  for (int seed : {1, 2, 3}) {
    ScratchDir dir;
    json j = pocket_spec(50, 0, 60);
    j["seed"] = seed;
    const Result r = optimize(parse_spec(j, dir / "opt.json", nullptr), pocket, quiet_in(dir.str()));
    missed += !r.found || r.best_objective < kPocketBest - 0.01;
  }
  EXPECT_GE(missed, 1);
}

TEST(Surrogate, IsTheSameForEveryJobs) {
  ScratchDir a, b;
  const json j = pocket_spec(12, 20, 45);
  const Result one = optimize(parse_spec(j, a / "opt.json", nullptr), pocket, quiet_in(a.str(), 1));
  const Result three = optimize(parse_spec(j, b / "opt.json", nullptr), pocket, quiet_in(b.str(), 3));
  EXPECT_EQ(one.history, three.history);
  EXPECT_EQ(read_file(a / "history.csv"), read_file(b / "history.csv"));
  EXPECT_EQ(one.refined_rows, three.refined_rows);
}

TEST(Surrogate, ClustersChangeOnlyTheLocalPointsAndStillFindThePocket) {
  // surrogate_clusters 2 against 0 (every centre at once), the same seed: the screen and the
  // surrogate's global points (its first two thirds: 15 + 24 rows) are the same, the local ones
  // are not, and the pocket's optimum is still found. (Where each local point may lie: the
  // proposal's test above.)
  int changed = 0;
  for (int seed : {1, 2, 3}) {
    ScratchDir plain_dir, split_dir;
    json j = pocket_spec(15, 36, 60);
    j["seed"] = seed;
    const Result plain = optimize(parse_spec(j, plain_dir / "opt.json", nullptr), pocket, quiet_in(plain_dir.str()));
    j["surrogate_clusters"] = 2;
    const Result split = optimize(parse_spec(j, split_dir / "opt.json", nullptr), pocket, quiet_in(split_dir.str()));
    ASSERT_TRUE(split.found) << "seed " << seed;
    EXPECT_GT(split.best_objective, kPocketBest - 0.01) << "seed " << seed;
    EXPECT_EQ(split.surrogate_points, 36);
    const auto& a = plain.history["rows"];
    const auto& b = split.history["rows"];
    ASSERT_GE(a.size(), 51u);
    ASSERT_GE(b.size(), 51u);
    for (std::size_t i = 0; i < 39; ++i) EXPECT_EQ(a[i], b[i]) << "seed " << seed << " row " << i;
    bool differ = false;
    for (std::size_t i = 39; i < 51; ++i) differ = differ || a[i] != b[i];
    changed += differ;
  }
  EXPECT_GE(changed, 2);
}

TEST(Surrogate, StallHandsStalledLocalPointsBackToTheGlobalSearch) {
  // surrogate_stall 4 against 0 (clusters 2 both): the two histories agree up to the first local
  // row at which the stall condition holds in the stall run (first_stalled_row: the best feasible
  // speed did not rise over the last 4 points), and differ there. So the rule is false at every
  // row before it (else the histories would part earlier) and acts at once when it holds (a rule
  // that waited one point more would part later); the pocket's optimum is still found.
  const std::size_t screen = 15, surrogate = 36, w = 4;
  const std::size_t local = screen + static_cast<std::size_t>(local_third_start(static_cast<int>(surrogate)));
  const std::size_t end = screen + surrogate;
  ASSERT_EQ(local, 15u + 25u);  // 36 * (1 - 1/3) is just above 24 in double arithmetic
  int changed = 0;
  for (int seed : {1, 2, 3}) {
    ScratchDir plain_dir, stall_dir;
    json j = pocket_spec(static_cast<int>(screen), static_cast<int>(surrogate), 60);
    j["seed"] = seed;
    j["surrogate_clusters"] = 2;
    const Result plain = optimize(parse_spec(j, plain_dir / "opt.json", nullptr), pocket, quiet_in(plain_dir.str()));
    j["surrogate_stall"] = static_cast<int>(w);
    const Result st = optimize(parse_spec(j, stall_dir / "opt.json", nullptr), pocket, quiet_in(stall_dir.str()));
    ASSERT_TRUE(st.found) << "seed " << seed;
    EXPECT_GT(st.best_objective, kPocketBest - 0.01) << "seed " << seed;
    const auto& a = plain.history["rows"];
    const auto& b = st.history["rows"];
    ASSERT_GE(a.size(), end);
    ASSERT_GE(b.size(), end);
    std::size_t first = end;  // the first row that differs
    for (std::size_t i = 0; i < end && first == end; ++i)
      if (a[i] != b[i]) first = i;
    const std::size_t stalled = first_stalled_row(b, local + w, end, w);
    EXPECT_EQ(first, stalled) << "seed " << seed;
    changed += first < end;
  }
  EXPECT_GE(changed, 1);  // the rule fired in some search
}

// Resume after a kill (in the screen, in the surrogate phase, in the refinement): resume_test.cpp's
// SCREEN_LN_COBYLA_gp cases.

TEST(Surrogate, SpecKeyIsCheckedAndOnlyInTheHashWhenUsed) {
  const json j = pocket_spec(10, 0, 40);
  const Spec plain = parse_spec(j, "opt.json", nullptr);
  EXPECT_EQ(plain.surrogate, 0);
  EXPECT_FALSE(plain.canonical.contains("surrogate"));
  json k = j;
  k["surrogate"] = 0;  // the default written out: the same spec, the same hash
  EXPECT_EQ(parse_spec(k, "opt.json", nullptr).hash, plain.hash);
  k["surrogate"] = 20;
  const Spec with = parse_spec(k, "opt.json", nullptr);
  EXPECT_EQ(with.surrogate, 20);
  EXPECT_NE(with.hash, plain.hash);
  k["surrogate"] = 31;  // screen 10 + 31 > 40
  EXPECT_THROW(parse_spec(k, "opt.json", nullptr), InputError);
  k["surrogate"] = -1;
  EXPECT_THROW(parse_spec(k, "opt.json", nullptr), InputError);
  k["surrogate"] = 2.5;
  EXPECT_THROW(parse_spec(k, "opt.json", nullptr), InputError);
  json l = quadratic_spec("LN_COBYLA", 40);
  l["surrogate"] = 5;
  EXPECT_THROW(parse_spec(l, "opt.json", nullptr), InputError);
  // surrogate_clusters: absent from the hash at 0, in 0..kLocalCentres, only with a surrogate.
  json c = j;
  c["surrogate"] = 20;
  c["surrogate_clusters"] = 0;
  EXPECT_EQ(parse_spec(c, "opt.json", nullptr).hash, with.hash);
  c["surrogate_clusters"] = 2;
  const Spec clustered = parse_spec(c, "opt.json", nullptr);
  EXPECT_EQ(clustered.surrogate_clusters, 2);
  EXPECT_NE(clustered.hash, with.hash);
  c["surrogate_clusters"] = kLocalCentres + 1;
  EXPECT_THROW(parse_spec(c, "opt.json", nullptr), InputError);
  c["surrogate_clusters"] = -1;
  EXPECT_THROW(parse_spec(c, "opt.json", nullptr), InputError);
  json n = j;  // no surrogate
  n["surrogate_clusters"] = 2;
  EXPECT_THROW(parse_spec(n, "opt.json", nullptr), InputError);
  // surrogate_stall: likewise.
  for (const char* key : {"surrogate_stall"}) {
    json t = j;
    t["surrogate"] = 20;
    t[key] = 0;
    EXPECT_EQ(parse_spec(t, "opt.json", nullptr).hash, with.hash) << key;
    t[key] = 2;
    EXPECT_NE(parse_spec(t, "opt.json", nullptr).hash, with.hash) << key;
    t[key] = -1;
    EXPECT_THROW(parse_spec(t, "opt.json", nullptr), InputError) << key;
    t[key] = 2000;
    EXPECT_THROW(parse_spec(t, "opt.json", nullptr), InputError) << key;
    json u = j;  // no surrogate
    u[key] = 2;
    EXPECT_THROW(parse_spec(u, "opt.json", nullptr), InputError) << key;
  }
  // W must be shorter than the local third (the rule acts only after its first W points): 20
  // surrogate points have a local third of 6 (points 14..19), 120 (the shipped spec) one of 39
  // (points 81..119), 2 none.
  EXPECT_EQ(local_third_start(20), 14);
  EXPECT_EQ(local_third_start(120), 81);
  for (const auto& [m, longest] : {std::pair{20, 5}, std::pair{120, 38}}) {
    json t = j;
    t["surrogate"] = m;
    t["max_evaluations"] = 200;  // at least the screen's 10 and the surrogate's points
    t["surrogate_stall"] = longest;
    EXPECT_EQ(parse_spec(t, "opt.json", nullptr).surrogate_stall, longest) << m;
    t["surrogate_stall"] = longest + 1;
    EXPECT_THROW(parse_spec(t, "opt.json", nullptr), InputError) << m;
  }
  json t = j;
  t["surrogate"] = 120;
  t["max_evaluations"] = 200;
  t["surrogate_stall"] = 10;
  EXPECT_EQ(parse_spec(t, "opt.json", nullptr).surrogate_stall, 10);
  t["surrogate"] = 2;
  t["surrogate_stall"] = 1;
  EXPECT_THROW(parse_spec(t, "opt.json", nullptr), InputError);
}

}  // namespace
}  // namespace sprawl::opt
