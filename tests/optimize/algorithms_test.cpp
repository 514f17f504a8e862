// Every algorithm family on analytic problems with known optima (optimize/optimizer.h).
#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "optimize/optimizer.h"
#include "optimize_test_util.h"

namespace sprawl::opt {
namespace {

using nlohmann::json;
using testing::analytic;
using testing::quadratic_spec;
using testing::quiet_in;
using testing::ScratchDir;

struct Case {
  std::string algorithm;
  int max_evaluations;
  double tolerance;                // on each coordinate of the optimum
  double objective_tolerance = 0;  // on the objective; 0: 2 tolerance^2 (+1e-9)
};

double objective_tolerance(const Case& c) {
  return c.objective_tolerance > 0 ? c.objective_tolerance : 2 * c.tolerance * c.tolerance + 1e-9;
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.algorithm << " (" << c.max_evaluations << " evaluations)"; }

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string s = info.param.algorithm;
  for (char& c : s)
    if (c == ':') c = '_';
  return s;
}

// maximize 1 - (x - 0.3)^2 - (y + 0.2)^2 on [-1, 1]^2: the optimum is (0.3, -0.2), f = 1.
class Unconstrained : public ::testing::TestWithParam<Case> {};

TEST_P(Unconstrained, FindsTheKnownOptimum) {
  const Case& c = GetParam();
  ScratchDir dir;
  json spec = quadratic_spec(c.algorithm, c.max_evaluations);
  if (c.algorithm.rfind("MULTISTART", 0) == 0) spec["starts"] = 3;
  const Spec s = parse_spec(spec, dir / "opt.json", nullptr);
  const Result r = optimize(s, analytic, quiet_in(dir.str()));
  ASSERT_TRUE(r.found) << r.stop_reason;
  EXPECT_NEAR(r.best_point["x"].get<double>(), 0.3, c.tolerance);
  EXPECT_NEAR(r.best_point["y"].get<double>(), -0.2, c.tolerance);
  EXPECT_NEAR(r.best_objective, 1.0, objective_tolerance(c));
  EXPECT_EQ(r.best_responses["f"].get<double>(), r.best_objective);
  EXPECT_LE(r.points, c.max_evaluations);
  EXPECT_EQ(r.simulated, r.points);  // a fresh directory: every distinct point was simulated here
  EXPECT_EQ(static_cast<int>(r.history["rows"].size()), r.evaluations);
  EXPECT_EQ(r.nlopt_code.rfind("NLOPT_", 0), 0u) << r.nlopt_code;
  EXPECT_FALSE(r.stop_reason.empty());
}

INSTANTIATE_TEST_SUITE_P(Local, Unconstrained,
                         ::testing::Values(Case{"LN_BOBYQA", 300, 1e-3}, Case{"LN_COBYLA", 300, 1e-3},
                                           Case{"LN_NELDERMEAD", 300, 1e-3}, Case{"LN_SBPLX", 300, 1e-3}),
                         case_name);
INSTANTIATE_TEST_SUITE_P(Global, Unconstrained,
                         ::testing::Values(Case{"GN_DIRECT_L", 300, 1e-2}, Case{"GN_CRS2_LM", 300, 1e-2},
                                           // ISRES (an evolution strategy, population 20 (n + 1)) converges
                                           // slowly: 600 evaluations leave it 2e-2 to 5e-2 away.
                                           Case{"GN_ISRES", 3000, 1e-2}),
                         case_name);
INSTANTIATE_TEST_SUITE_P(Multistart, Unconstrained,
                         ::testing::Values(Case{"MULTISTART:LN_SBPLX", 300, 1e-3},
                                           Case{"MULTISTART:LN_BOBYQA", 300, 1e-3},
                                           Case{"MULTISTART:LN_NELDERMEAD", 300, 1e-3},
                                           Case{"MULTISTART:LN_COBYLA", 300, 1e-3}),
                         case_name);

// maximize s = x + y subject to g = x^2 + y^2 <= 0.5: the optimum is (0.5, 0.5), s = 1.
class Constrained : public ::testing::TestWithParam<Case> {};

TEST_P(Constrained, FindsTheOptimumOnTheBoundary) {
  const Case& c = GetParam();
  ScratchDir dir;
  json spec = quadratic_spec(c.algorithm, c.max_evaluations);
  spec["objective"] = {{"maximize", "s"}};
  spec["constraints"] = {{{"response", "g"}, {"max", 0.5}}};
  if (c.algorithm.rfind("MULTISTART", 0) == 0) spec["starts"] = 3;
  const Spec s = parse_spec(spec, dir / "opt.json", nullptr);
  const Result r = optimize(s, analytic, quiet_in(dir.str()));
  ASSERT_TRUE(r.found) << r.stop_reason;
  const double x = r.best_point["x"].get<double>(), y = r.best_point["y"].get<double>();
  EXPECT_LE(x * x + y * y, 0.5);  // the best point is feasible, exactly
  EXPECT_NEAR(x, 0.5, c.tolerance);
  EXPECT_NEAR(y, 0.5, c.tolerance);
  // Along the circle s falls off quadratically, so s is much closer to 1 than (x, y) to (0.5, 0.5).
  EXPECT_NEAR(r.best_objective, 1.0, objective_tolerance(c));
  // Every feasible row satisfies the constraint and every infeasible one violates it.
  const bool native = s.native_constraints();
  std::map<int, double> worst_feasible_value;  // per start, so far
  int cached = 0;
  for (const auto& row : r.history["rows"]) {
    const double g = row["x"].get<double>() * row["x"].get<double>() + row["y"].get<double>() * row["y"].get<double>();
    const bool feasible = row["feasible"].get<bool>();
    EXPECT_EQ(feasible, g <= 0.5) << row.dump();
    EXPECT_DOUBLE_EQ(row["violation:g<=0.5"].get<double>(), std::max(0.0, g - 0.5)) << row.dump();
    const double value = row["value"].get<double>();
    const int start = row["start"].get<int>();
    if (feasible || native) {
      EXPECT_EQ(value, -row["objective"].get<double>());  // NLopt minimizes -s
    } else if (worst_feasible_value.count(start)) {
      // The barrier: worse (larger, as NLopt minimizes) than every feasible point seen before.
      EXPECT_GT(value, worst_feasible_value[start]) << row.dump();
    }
    if (feasible)
      worst_feasible_value[start] =
          worst_feasible_value.count(start) ? std::max(worst_feasible_value[start], value) : value;
    cached += row["cached"].get<bool>();
  }
  // Objective and constraints of a point come from one evaluation, hence one row, not two.
  EXPECT_LT(cached * 4, r.points);
}

INSTANTIATE_TEST_SUITE_P(Native, Constrained,
                         ::testing::Values(Case{"LN_COBYLA", 300, 1e-3}, Case{"GN_ISRES", 3000, 4e-2, 5e-3},
                                           Case{"MULTISTART:LN_COBYLA", 300, 1e-3}),
                         case_name);
INSTANTIATE_TEST_SUITE_P(Barrier, Constrained,
                         // The barrier makes the boundary a cliff: simplex and DIRECT methods still walk
                         // along it, quadratic models (BOBYQA) less precisely.
                         ::testing::Values(Case{"LN_SBPLX", 400, 1e-2}, Case{"LN_NELDERMEAD", 400, 1e-2},
                                           Case{"LN_BOBYQA", 400, 3e-2}, Case{"GN_DIRECT_L", 400, 3e-2},
                                           Case{"GN_CRS2_LM", 400, 2e-2}),
                         case_name);

// maximize f with "stable" (x <= 0.1) required true: f's optimum (0.3, -0.2) is unstable, the
// constrained optimum is (0.1, -0.2).
class BooleanConstraint : public ::testing::TestWithParam<Case> {};

TEST_P(BooleanConstraint, TheOptimumFoundIsStable) {
  const Case& c = GetParam();
  ScratchDir dir;
  json spec = quadratic_spec(c.algorithm, c.max_evaluations);
  spec["constraints"] = {{{"response", "stable"}, {"equals", true}}};
  const Spec s = parse_spec(spec, dir / "opt.json", nullptr);
  const Result r = optimize(s, analytic, quiet_in(dir.str()));
  ASSERT_TRUE(r.found) << r.stop_reason;
  EXPECT_TRUE(r.best_responses["stable"].get<bool>());
  EXPECT_LE(r.best_point["x"].get<double>(), 0.1);
  EXPECT_NEAR(r.best_point["x"].get<double>(), 0.1, c.tolerance);
  EXPECT_NEAR(r.best_point["y"].get<double>(), -0.2, c.tolerance);
  bool saw_unstable = false;
  for (const auto& row : r.history["rows"]) {
    const bool stable = row["x"].get<double>() <= 0.1;
    EXPECT_EQ(row["violation:stable==true"].get<double>(), stable ? 0.0 : 1.0);
    EXPECT_EQ(row["feasible"].get<bool>(), stable);
    saw_unstable = saw_unstable || !stable;
  }
  EXPECT_TRUE(saw_unstable);  // the search did try the unstable side
}

INSTANTIATE_TEST_SUITE_P(All, BooleanConstraint,
                         ::testing::Values(Case{"LN_SBPLX", 300, 2e-2}, Case{"LN_COBYLA", 300, 2e-2},
                                           Case{"GN_DIRECT_L", 300, 2e-2}, Case{"GN_ISRES", 1000, 3e-2}),
                         case_name);

TEST(Objective, MinimizeFindsTheMinimum) {
  ScratchDir dir;
  json spec = quadratic_spec("LN_SBPLX");
  spec["objective"] = {{"minimize", "g"}};  // minimum 0 at (0, 0)... start away from it
  spec["variables"][0]["start"] = 0.7;
  spec["variables"][1]["start"] = -0.6;
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), analytic, quiet_in(dir.str()));
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.best_point["x"].get<double>(), 0.0, 1e-3);
  EXPECT_NEAR(r.best_point["y"].get<double>(), 0.0, 1e-3);
  EXPECT_LT(r.best_objective, 1e-6);
}

TEST(Objective, DefaultIsMaximizeSpeed) {
  ScratchDir dir;
  json spec = quadratic_spec("LN_SBPLX");
  spec.erase("objective");
  const Spec s = parse_spec(spec, dir / "opt.json", nullptr);
  EXPECT_EQ(s.objective, "speed");
  EXPECT_TRUE(s.maximize);
  const Result r = optimize(
      s,
      [](const doe::RunRequest& q) {
        doe::RunRecord rec = analytic(q);
        rec.responses["speed"] = rec.responses["f"];
        return rec;
      },
      quiet_in(dir.str()));
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.best_point["x"].get<double>(), 0.3, 1e-3);
}

TEST(Budget, MaxEvaluationsStopsTheSearch) {
  ScratchDir dir;
  json spec = quadratic_spec("GN_DIRECT_L", 37);
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), analytic, quiet_in(dir.str()));
  EXPECT_EQ(r.points, 37);
  EXPECT_EQ(r.simulated, 37);
  EXPECT_EQ(r.nlopt_code, "NLOPT_MAXEVAL_REACHED");
  EXPECT_EQ(r.stop_reason.rfind("max_evaluations", 0), 0u) << r.stop_reason;
}

TEST(Budget, MultistartSplitsTheBudgetAmongStarts) {
  ScratchDir dir;
  json spec = quadratic_spec("MULTISTART:LN_SBPLX", 23);
  spec["starts"] = 4;
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), analytic, quiet_in(dir.str(), 2));
  ASSERT_EQ(r.starts.size(), 4u);
  const int budgets[] = {6, 6, 6, 5};  // 23 = 4 * 5 + 3: the first three get one more
  int total = 0;
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(r.starts[static_cast<std::size_t>(k)].budget, budgets[k]);
    EXPECT_EQ(r.starts[static_cast<std::size_t>(k)].points, budgets[k]);  // SBPLX uses it all
    EXPECT_EQ(r.starts[static_cast<std::size_t>(k)].nlopt_code, "NLOPT_MAXEVAL_REACHED");
    total += r.starts[static_cast<std::size_t>(k)].points;
  }
  EXPECT_EQ(total, 23);
  EXPECT_LE(r.simulated, 23);
  EXPECT_EQ(r.stop_reason, "4 starts: 4 max_evaluations");
  // Start points are inside the bounds, one per quarter of each variable (Latin hypercube).
  for (const char* path : {"x", "y"}) {
    std::vector<int> strata;
    for (const auto& st : r.starts) {
      const double v = st.x0[path].get<double>();
      ASSERT_GE(v, -1.0);
      ASSERT_LE(v, 1.0);
      strata.push_back(static_cast<int>(std::floor((v + 1) / 2 * 4)));
    }
    std::sort(strata.begin(), strata.end());
    EXPECT_EQ(strata, (std::vector<int>{0, 1, 2, 3})) << path;
  }
}

TEST(Budget, TimeLimitStopsTheSearch) {
  ScratchDir dir;
  json spec = quadratic_spec("GN_DIRECT_L", 10000);
  spec["max_time_s"] = 0.15;
  const auto slow = [](const doe::RunRequest& q) {
    ::usleep(10000);
    return analytic(q);
  };
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), slow, quiet_in(dir.str()));
  EXPECT_EQ(r.nlopt_code, "NLOPT_MAXTIME_REACHED");
  EXPECT_EQ(r.stop_reason.rfind("max_time_s", 0), 0u) << r.stop_reason;
  EXPECT_GE(r.points, 1);
  EXPECT_LE(r.points, 16);  // 0.15 s / 10 ms, plus the one under way at the deadline
}

TEST(Budget, TolerancesStopTheSearch) {
  ScratchDir dir;
  json spec = quadratic_spec("LN_SBPLX", 10000);
  spec["xtol_rel"] = 1e-4;
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), analytic, quiet_in(dir.str()));
  EXPECT_EQ(r.nlopt_code, "NLOPT_XTOL_REACHED");
  EXPECT_EQ(r.stop_reason.rfind("xtol_rel", 0), 0u) << r.stop_reason;
  EXPECT_LT(r.points, 10000);

  ScratchDir dir2;
  spec["xtol_rel"] = 0;
  spec["ftol_rel"] = 1e-6;
  const Result r2 = optimize(parse_spec(spec, dir2 / "opt.json", nullptr), analytic, quiet_in(dir2.str()));
  EXPECT_EQ(r2.nlopt_code, "NLOPT_FTOL_REACHED");
  EXPECT_EQ(r2.stop_reason.rfind("ftol_rel", 0), 0u) << r2.stop_reason;
}

TEST(NoFeasiblePoint, ResultSaysNoneAndWritesNoBest) {
  ScratchDir dir;
  json spec = quadratic_spec("LN_SBPLX", 40);
  spec["constraints"] = {{{"response", "g"}, {"min", 5.0}}};  // g <= 2 on the square
  testing::write_file(dir / "best.json", "{\"stale\": 1}");
  const Result r = optimize(parse_spec(spec, dir / "opt.json", nullptr), analytic, quiet_in(dir.str()));
  EXPECT_FALSE(r.found);
  EXPECT_TRUE(r.best_point.is_null());
  EXPECT_EQ(r.best_index, -1);
  EXPECT_FALSE(std::filesystem::exists(dir / "best.json"));
  EXPECT_EQ(r.points, 40);
  // The barrier drives the search toward less violation: toward the corners, g -> 2.
  double best_g = 0;
  for (const auto& row : r.history["rows"]) best_g = std::max(best_g, 5.0 - row["violation:g>=5"].get<double>());
  EXPECT_GT(best_g, 1.0);  // from g = 0 at the start
}

}  // namespace
}  // namespace sprawl::opt
