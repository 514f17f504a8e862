// Regression tests that pin the calibration findings loosely (docs/calibration.md), with short
// runs, so that a model change that breaks them is caught.
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "identify/measured.h"
#include "tests/apps/cli_util.h"

namespace {

nlohmann::json simulate(const std::string& design, const std::string& sets = "") {
  return nlohmann::json::parse(sprawl::test::run_cli(std::string("simulate ") + SPRAWL_SOURCE_DIR + "/data/designs/" +
                                                     design + " " + sets + " 2>/dev/null")
                                   .out);
}

// The tubing-drag Sprawlita (data/designs/sprawlita_tubing_drag.json: the joint calibration, stage 4
// of docs/calibration.md, the default design until 2026-12-20; the default since is pinned by
// tests/physics_bullet/default_design_test.cpp): stable period-1
// running at 130 ms, and Fig. 4's shape, a speed optimum inside 100-160 ms that beats both
// ends of the sweep (100 and 180 ms) by more than 3 % (the calibration found it at 120 ms, 0.542 m/s; 0.481 at 100 ms,
// 0.455 at 180 ms). Table 2's model column with its 30 % sigmas (data/measured/paper_table2.json).
const sprawl::identify::Experiment* table2_model() {
  static const sprawl::identify::MeasuredData d =
      sprawl::identify::load_measured(std::string(SPRAWL_SOURCE_DIR) + "/data/measured/paper_table2.json", {});
  return d.find("table2_model");
}

// The speed at one stride period; the run must be stable (a nose dive at the sweep's ends would
// make the shape checks below pass for the wrong reason).
double speed_at(double period) {
  const nlohmann::json j = simulate("sprawlita_tubing_drag.json", "--set gait.stride_period=" + std::to_string(period));
  EXPECT_EQ(j["status"], "ok") << "at " << period << " s";
  return j["status"] == "ok" ? j["speed"].get<double>() : NAN;
}

TEST(Calibration, TubingDragSprawlitaRunsPeriodOneWithAnInteriorStridePeriodOptimum) {
  const nlohmann::json j = simulate("sprawlita_tubing_drag.json");
  ASSERT_EQ(j["status"], "ok");
  EXPECT_TRUE(j["period1"].get<bool>()) << "residual " << j["period1_residual"];
  const double v130 = j["speed"].get<double>();
  const double inside = std::max({speed_at(0.12), v130, speed_at(0.16)});
  EXPECT_GT(inside, 1.03 * speed_at(0.10));
  EXPECT_GT(inside, 1.03 * speed_at(0.18));
  EXPECT_GT(v130, 0.42);  // in the robot's reported range (0.42 to over 0.8 m/s)
  EXPECT_LT(v130, 0.85);
}

// The tubing-drag Sprawlita against Table 2's model column: the body's bounce and pitch and the rear
// legs' swing inside 1.5 sigma (30 % sigmas), the middle legs' inside 2 sigma (33 % short); the
// front legs' swing is the known gap (about half of the paper's 40 deg, docs/calibration.md).
TEST(Calibration, TubingDragSprawlitaMatchesTable2ButTheFrontSwing) {
  const nlohmann::json j = simulate("sprawlita_tubing_drag.json");
  ASSERT_EQ(j["status"], "ok");
  const sprawl::identify::Experiment* e = table2_model();
  ASSERT_NE(e, nullptr);
  const std::vector<double> z = sprawl::identify::z_scores(j, *e);
  for (std::size_t k = 0; k < z.size(); ++k) {
    const std::string& name = e->observations[k].name;
    if (name == "delta_theta_front") {
      EXPECT_LT(z[k], -1.0) << "the front-swing gap closed: update docs/calibration.md";
    } else if (name == "delta_theta_middle") {
      EXPECT_LT(std::abs(z[k]), 2.0) << name;
    } else {
      EXPECT_LT(std::abs(z[k]), 1.5) << name;
    }
  }
  EXPECT_LT(sprawl::identify::misfit(j, *e), 9.0);
}

// The Table 2 fit: stable period-1 running at 130 ms with Table 2's model column within the
// 30 % sigmas except the front legs' swing (about half of the paper's 40 deg).
TEST(Calibration, Table2FitRunsPeriodOneAndMatchesTable2) {
  const nlohmann::json j = simulate("sprawlita_table2_fit.json");
  ASSERT_EQ(j["status"], "ok");
  EXPECT_TRUE(j["period1"].get<bool>()) << "residual " << j["period1_residual"];
  const sprawl::identify::Experiment* e = table2_model();
  ASSERT_NE(e, nullptr);
  const std::vector<double> z = sprawl::identify::z_scores(j, *e);
  for (std::size_t k = 0; k < z.size(); ++k) {
    if (e->observations[k].name == "delta_theta_front") {
      EXPECT_LT(z[k], -1.0) << "the front-swing gap closed: update docs/calibration.md";
      continue;
    }
    EXPECT_LT(std::abs(z[k]), 1.5) << e->observations[k].name;
  }
  EXPECT_LT(sprawl::identify::misfit(j, *e), 7.0);
}

}  // namespace
