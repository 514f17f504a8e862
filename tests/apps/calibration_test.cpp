// Regression tests that pin the calibration findings loosely (docs/calibration.md), with short
// runs, so that a model change that breaks them is caught.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/measured.h"
#include "tests/apps/cli_util.h"

namespace {

nlohmann::json simulate(const std::string& design, const std::string& sets = "") {
  return nlohmann::json::parse(
      sprawl::test::run_cli(std::string("simulate ") + SPRAWL_SOURCE_DIR + "/data/designs/" + design + " " + sets +
                            " 2>/dev/null")
          .out);
}

// The shipped Sprawlita (first estimates): Fig. 4's shape, an interior speed optimum between
// 100 and 160 ms, shown by 130 ms beating both ends of the sweep.
TEST(Calibration, ShippedSprawlitaHasAnInteriorStridePeriodOptimum) {
  const double v90 = simulate("sprawlita.json", "--set gait.stride_period=0.09")["speed"].get<double>();
  const double v130 = simulate("sprawlita.json")["speed"].get<double>();
  const double v180 = simulate("sprawlita.json", "--set gait.stride_period=0.18")["speed"].get<double>();
  EXPECT_GT(v130, 1.05 * v90);
  EXPECT_GT(v130, 1.05 * v180);
  EXPECT_GT(v130, 0.35);  // in the robot's reported range (0.42 to over 0.8 m/s), loosely
  EXPECT_LT(v130, 0.85);
}

// The Table 2 fit: stable period-1 running at 130 ms with Table 2's model column within the
// 30 % sigmas except the front legs' swing (about half of the paper's 40 deg).
TEST(Calibration, Table2FitRunsPeriodOneAndMatchesTable2) {
  const nlohmann::json j = simulate("sprawlita_table2_fit.json");
  ASSERT_EQ(j["status"], "ok");
  EXPECT_TRUE(j["period1"].get<bool>()) << "residual " << j["period1_residual"];
  const sprawl::MeasuredData d =
      sprawl::load_measured(std::string(SPRAWL_SOURCE_DIR) + "/data/measured/paper_table2.json", {});
  const sprawl::Experiment* e = d.find("table2_model");
  ASSERT_NE(e, nullptr);
  const std::vector<double> z = sprawl::z_scores(j, *e);
  for (std::size_t k = 0; k < z.size(); ++k) {
    if (e->observations[k].name == "delta_theta_front") {
      EXPECT_LT(z[k], -1.0) << "the front-swing gap closed: update docs/calibration.md";
      continue;
    }
    EXPECT_LT(std::abs(z[k]), 1.5) << e->observations[k].name;
  }
  EXPECT_LT(sprawl::misfit(j, *e), 7.0);
}

}  // namespace
