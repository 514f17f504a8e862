// Stability measures of real robot configurations (simulate --stability): a robustly stable
// period-1 gait, the fastest period-1 gait on the nose-dive boundary, and an irregular gait.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/apps/cli_util.h"

namespace {

// The outdoor Sprawl with the first-estimate parameters these configurations were measured on
// (pinned here, so that recalibrating the shipped designs does not move the tests).
const char* kOutdoor =
    " --set battery.mass=0.1 --set pneumatics.p_max=3e5 --set pneumatics.tau=0.02 --set tether.c=0.3"
    " --set contact.friction.v_s=0.3 --set contact.friction.v_t=0.6 --set gait.duty=0.5 --set legs.splay_deg=20"
    " --set body.com_x=-0.012 --set legs.intersection.x=0.04 --set legs.intersection.z=0.10"
    " --set hip.stiffness=0.25 --set hip.damping=0.00115 --set simulation.duration=3 --set simulation.transient=1 ";

nlohmann::json stability_of(const std::string& sets) {
  return nlohmann::json::parse(sprawl::test::run_cli(std::string("simulate ") + SPRAWL_SOURCE_DIR +
                                                     "/data/designs/outdoor_sprawl_first_estimate.json --stability " +
                                                     kOutdoor + sets + " 2>/dev/null")
                                   .out);
}

TEST(Stability, StablePeriodOneGaitHasMultipliersInsideTheUnitCircle) {
  // Outdoor Sprawl with 0.175 N*m/rad hips: period-1 in the hip-stiffness study.
  const auto j = stability_of("--set hip.stiffness=0.175 --set hip.damping=8.05e-4");
  ASSERT_TRUE(j["period1"].get<bool>());
  EXPECT_LT(j["floquet_max"].get<double>(), 0.9);
  EXPECT_LT(j["floquet_fixed_point_residual"].get<double>(), 1.0);  // x0 is on the orbit
  EXPECT_EQ(j["disturbance_survived"].get<double>(), 1.0);
}

TEST(Stability, BoundaryGaitIsNearlyNeutralAndTrips) {
  // The fastest period-1 point of the optimizer without a margin: next to the nose-dive region.
  const auto j = stability_of(
      "--set hip.stiffness=0.0902 --set hip.damping=4.15e-4 "
      "--set legs.intersection.x=0.066 --set legs.intersection.z=0.2157");
  ASSERT_TRUE(j["period1"].get<bool>());
  EXPECT_GT(j["floquet_max"].get<double>(), 0.8);
  EXPECT_LT(j["disturbance_survived"].get<double>(), 1.0);  // small knocks make it nose-dive
}

TEST(Stability, IrregularGaitHasAMultiplierOutsideTheUnitCircle) {
  const auto j = stability_of("");  // the outdoor robot before the redesign: not period-1
  ASSERT_FALSE(j["period1"].get<bool>());
  EXPECT_GT(j["floquet_max"].get<double>(), 1.0);
  EXPECT_GT(j["floquet_fixed_point_residual"].get<double>(), 1.0);
}

}  // namespace
