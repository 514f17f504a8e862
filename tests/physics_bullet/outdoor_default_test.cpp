// The default outdoor robot (data/designs/outdoor_sprawl.json since 2026-12-20, made from the
// paper-damping Sprawlita, docs/validation.md "Checks"), pinned loosely with its own short run: the
// file is the default Sprawlita (data/designs/sprawlita.json) with exactly the outdoor differences
// that make outdoor_sprawl_tubing_drag.json from sprawlita_tubing_drag.json (100 g battery,
// 0.25 N*m/rad hips, damping in proportion), and the robot before the redesign runs under the
// paper's 0.40 m/s (V2). Measured 2026-12-20 at the design's own numerics (dt 1e-4 s, 6 s analysed
// after 4 s): 0.3584 m/s, stride speeds 0.3584-0.3584 m/s, period-1 residual 0.0165. (v2,
// 2026-12-19: 0.3692 m/s, residual 0.094, not period-1; the tubing-drag pair: 0.160 m/s.)
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "core/scenario_io.h"
#include "physics_bullet/run.h"
#include "test_util.h"

namespace sprawl {
namespace {

Scenario design(const std::string& name) {
  return load_scenario(std::string(SPRAWL_SOURCE_DIR) + "/data/designs/" + name + ".json");
}

TEST(OutdoorDefault, IsItsSprawlitaWithExactlyTheOutdoorDifferences) {
  const Scenario old = design("sprawlita_tubing_drag");
  const Scenario old_outdoor = design("outdoor_sprawl_tubing_drag");
  // The tubing-drag pair differs in these three values (data/parameters.md); the default pair
  // must differ in the same three, set to the same values.
  ASSERT_NE(old.hip.stiffness, old_outdoor.hip.stiffness);
  ASSERT_NE(old.battery.mass, old_outdoor.battery.mass);
  Scenario expected = design("sprawlita");
  expected.hip.stiffness = old_outdoor.hip.stiffness;  // [N*m/rad] 0.25
  expected.hip.damping = old_outdoor.hip.damping;      // [N*m*s/rad] 1.15e-3, 2.3e-4 x 0.25/0.05
  expected.battery.mass = old_outdoor.battery.mass;    // [kg] 0.100
  const Scenario outdoor = design("outdoor_sprawl");
  EXPECT_EQ(scenario_to_json(outdoor).dump(), scenario_to_json(expected).dump());
  EXPECT_FALSE(outdoor.extensions.hip_tubing_drag.enabled);                      // none (v2, v3)
  EXPECT_DOUBLE_EQ(outdoor.hip.damping / outdoor.hip.stiffness, 2.3e-4 / 0.05);  // [s] the paper's ratio
}

TEST(OutdoorDefault, RobotBeforeTheRedesignRunsUnderPointFourMetresPerSecond) {
  const RunResult r = run_scenario(design("outdoor_sprawl"));
  std::printf("[ measured ] %s, %.4f m/s (strides %.4f-%.4f), residual %.4f\n", r.metrics.status.c_str(),
              r.metrics.speed, r.metrics.speed_min, r.metrics.speed_max, r.metrics.period1_residual);
  ASSERT_EQ(r.metrics.status, "ok");
  EXPECT_LT(r.metrics.speed, 0.40);            // [m/s] paper, Results: "under 0.40 m/s"
  EXPECT_NEAR(r.metrics.speed, 0.358, 0.015);  // [m/s] measured 0.3584 on 2026-12-20, loose
  // A settled gait: every analysed stride within 1 cm/s of the others (measured 0.00002 m/s), and
  // period-1 by the simulator's criterion (measured residual 0.0165; v2's was 0.094, not period-1).
  EXPECT_LT(r.metrics.speed_max - r.metrics.speed_min, 0.01);
  EXPECT_TRUE(r.metrics.period1) << "residual " << r.metrics.period1_residual;
}

// Fig. 7's nose-dive region on this design (data/studies/leg_angles.json, measured
// 2026-12-19 on v2, rechecked 2026-12-20 on v3): with the redesign's 0.094 N*m/rad hips the design's
// own legs, through (0.0686, 0.1301) m (v2: (0.068, 0.1325)), nose-dive, while 2 cm further back,
// through (0.04, 0.12) m, the gait is stable (0.347 m/s, period-1; v2 0.358). The explain experiment
// "outdoor_after_redesign" (data/measured/paper_robot.json) keeps the design's legs and so meets this nose dive.
TEST(OutdoorDefault, RedesignHipsNoseDiveAtTheDesignsLegsNotFurtherBack) {
  const Scenario base = test::scenario_with({"hip.stiffness=0.094", "hip.damping=4.324e-4"}, design("outdoor_sprawl"));
  const RunResult own = run_scenario(base);
  const RunResult back =
      run_scenario(test::scenario_with({"legs.intersection.x=0.04", "legs.intersection.z=0.12"}, base));
  std::printf("[ measured ] design's legs: %s, %.4f m/s; (0.04, 0.12) m: %s, %.4f m/s\n", own.metrics.status.c_str(),
              own.metrics.speed, back.metrics.status.c_str(), back.metrics.speed);
  EXPECT_EQ(own.metrics.status, "nose_dive");
  ASSERT_EQ(back.metrics.status, "ok");
  EXPECT_GT(back.metrics.speed, 0.30);  // [m/s] measured 0.347 (v2 0.358), loose
}

}  // namespace
}  // namespace sprawl
