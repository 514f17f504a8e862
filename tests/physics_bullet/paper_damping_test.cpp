// The recalibration at the paper's own hip damping (data/designs/sprawlita_paper_damping.json,
// docs/calibration.md "Paper damping"), pinned loosely with its own short runs: the design keeps
// the paper's flexure damping with no tubing drag, runs period-1 at 130 ms at its own step and at
// half of it, near its calibrated speed, and Fig. 4's shape (100 and 160 ms both slower than 130 ms)
// holds. Measured 2026-12-20 on the v3 calibration (data/calibration/paper_damping_v3.json,
// evaluation 84, rounded to 4 digits): 0.5327 m/s, residual 0.0084 (dt 1e-4) and 0.0007 (5e-5,
// 0.5307 m/s); 100 ms 0.4880 m/s (-8.4 %), 160 ms 0.5018 m/s (-5.8 %), neither period-1 (residual
// 0.20, 0.08; not a target, not pinned). (v2, 2026-12-19: 0.5391 m/s, 100 / 160 ms -10.1 / -6.2 %.)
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
    EXPECT_NEAR(r.metrics.speed, 0.532, 0.015) << dt;  // [m/s] measured 0.5327 / 0.5307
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
