// A physically backward runner (core/metrics.h "Status": "backward"): the outdoor Sprawl of the
// Fig. 7 leg-angle study (data/studies/leg_angles.json: 0.094 N*m/rad hips, damping coupled to the
// stiffness, 6 s runs analysed after 4 s) with the legs' intersection 4 cm behind the middle hips
// runs tail first, and 6 cm ahead of them nose first. The signed speed along the heading and the
// world-x speed agree in both (the body keeps its heading), so the sign is the robot's, not the
// definition's. Measured 2026-12-24: -0.447 and +0.434 m/s.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/robot_model.h"
#include "core/scenario_io.h"
#include "physics_bullet/disturbance.h"
#include "physics_bullet/run.h"

namespace sprawl {
namespace {

// The leg-angle study's base design with its sets, and the legs' intersection at (x, z) [m].
Scenario leg_angle_cell(double x, double z) {
  const std::string dir = std::string(SPRAWL_SOURCE_DIR) + "/data/studies/";
  std::ifstream in(dir + "leg_angles.json");
  const nlohmann::json study = nlohmann::json::parse(in);
  const Scenario base = load_scenario(dir + study["base"]["design"].get<std::string>());
  std::vector<std::pair<std::string, Json>> sets;
  for (auto it = study["base"]["set"].begin(); it != study["base"]["set"].end(); ++it) sets.emplace_back(it.key(), *it);
  for (auto it = study["simulation"].begin(); it != study["simulation"].end(); ++it)
    sets.emplace_back("simulation." + it.key(), *it);
  sets.emplace_back("legs.intersection.x", x);
  sets.emplace_back("legs.intersection.z", z);
  return apply_overrides(base, sets, "leg_angles cell");
}

TEST(BackwardRunner, LegsBehindTheMiddleHipsRunTailFirst) {
  const Scenario back = leg_angle_cell(-0.04, 0.24);
  // The study couples the damping to the stiffness: the design's damping ratio at 0.094 N*m/rad.
  const Scenario design = load_scenario(std::string(SPRAWL_SOURCE_DIR) + "/data/designs/outdoor_sprawl.json");
  EXPECT_DOUBLE_EQ(back.hip.stiffness, 0.094);
  EXPECT_NEAR(back.hip.damping, design.hip.damping * 0.094 / design.hip.stiffness, 1e-12);
  EXPECT_DOUBLE_EQ(back.simulation.duration, 6.0);
  EXPECT_DOUBLE_EQ(back.simulation.transient, 4.0);

  const Metrics b = run_scenario(back).metrics;
  const Metrics f = run_scenario(leg_angle_cell(0.06, 0.24)).metrics;
  std::printf("[ measured ] x = -0.04 m: %s, speed %.4f m/s, speed_forward %.4f m/s; x = +0.06 m: %s, %.4f, %.4f\n",
              b.status.c_str(), b.speed, b.speed_forward, f.status.c_str(), f.speed, f.speed_forward);
  EXPECT_EQ(b.status, "backward") << b.failure_reason;
  EXPECT_NEAR(b.speed, -0.447, 0.005);
  EXPECT_NEAR(b.speed_forward, b.speed, 0.01 * std::abs(b.speed));
  EXPECT_EQ(f.status, "ok") << f.failure_reason;
  EXPECT_NEAR(f.speed, 0.434, 0.005);
  EXPECT_NEAR(f.speed_forward, f.speed, 0.01 * f.speed);
}

// The disturbance trials (physics_bullet/disturbance.h) give the undisturbed reference run the
// trials' status: the same backward runner, settled for 4 s (31 strides, as the study's
// transient), is a "backward" reference, not an "ok" one with a negative speed.
TEST(BackwardRunner, DisturbanceReferenceIsBackward) {
  DisturbanceOptions o;
  o.trials = 1;
  o.settle_strides = 31;
  o.strides_after = 8;
  const DisturbanceResult d = disturbance_rejection(compile_model(leg_angle_cell(-0.04, 0.24)), o);
  std::printf("[ measured ] reference %s, %.4f m/s; trial %s %s\n", d.reference_status.c_str(), d.reference_speed,
              d.detail.at(0).kind.c_str(), d.detail.at(0).status.c_str());
  EXPECT_EQ(d.reference_status, "backward");
  EXPECT_LT(d.reference_speed, -0.4);
}

}  // namespace
}  // namespace sprawl
