// The recalibration at the paper's own hip damping (data/designs/sprawlita_paper_damping.json,
// docs/calibration.md "Paper damping"), pinned loosely with its own short runs: the design keeps
// the paper's flexure damping with no tubing drag, runs period-1 at 130 ms at its own step and at
// half of it, near its calibrated speed, and Fig. 4's shape (100 and 160 ms both slower than 130 ms)
// holds. Measured 2026-12-19 on the v2 calibration (data/calibration/paper_damping_v2.json):
// 0.5391 m/s, residual 0.0044 (dt 1e-4) and 0.0042 (5e-5); 100 ms 0.4849 m/s (-10.1 %), 160 ms
// 0.5057 m/s (-6.2 %). (The v1 design it replaced: 0.5502 m/s, 160 ms only 0.4 % slower.)
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "core/robot_model.h"
#include "physics_bullet/run.h"
#include "test_util.h"

namespace sprawl {
namespace {

Scenario paper_damping(std::initializer_list<std::string> sets) {
  const Scenario s = load_scenario(std::string(SPRAWL_SOURCE_DIR) + "/data/designs/sprawlita_paper_damping.json");
  return test::scenario_with(sets, s);
}

TEST(PaperDamping, PaperHipDampingAndNoTubingDrag) {
  const Scenario s = paper_damping({});
  EXPECT_DOUBLE_EQ(s.hip.damping, 2.3e-4);  // paper, Fig. 2b's flexure
  EXPECT_FALSE(s.extensions.hip_tubing_drag.enabled);
  EXPECT_FALSE(s.extensions.lateral_hip_flexure.enabled);
  EXPECT_DOUBLE_EQ(s.contact.friction.v_s, 0.1);  // ADAMS's default transition speeds
  EXPECT_DOUBLE_EQ(s.contact.friction.v_t, 1.0);
}

TEST(PaperDamping, PeriodOneAt130msAtItsStepAndHalfOfIt) {
  for (const char* dt : {"simulation.dt=1e-4", "simulation.dt=5e-5"}) {
    const RunResult r = run_scenario(paper_damping({dt}));
    std::printf("[ measured ] %s: %s, %.4f m/s, residual %.4f\n", dt, r.metrics.status.c_str(), r.metrics.speed,
                r.metrics.period1_residual);
    ASSERT_EQ(r.metrics.status, "ok") << dt;
    EXPECT_TRUE(r.metrics.period1) << dt << ": residual " << r.metrics.period1_residual;
    EXPECT_NEAR(r.metrics.speed, 0.539, 0.015) << dt;
  }
}

TEST(PaperDamping, ShorterAndLongerStridesAreSlower) {
  const RunResult a = run_scenario(paper_damping({}));
  for (const char* t : {"gait.stride_period=0.1", "gait.stride_period=0.16"}) {
    const RunResult b = run_scenario(paper_damping({t}));
    std::printf("[ measured ] %s: %s, %.4f m/s (130 ms: %.4f)\n", t, b.metrics.status.c_str(), b.metrics.speed,
                a.metrics.speed);
    ASSERT_EQ(b.metrics.status, "ok") << t;
    EXPECT_LT(b.metrics.speed, 0.97 * a.metrics.speed) << t;
  }
}

}  // namespace
}  // namespace sprawl
