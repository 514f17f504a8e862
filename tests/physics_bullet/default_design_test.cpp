// The default design (data/designs/sprawlita.json since 2026-12-20: the recalibration at the paper's
// own hip damping, docs/calibration.md "Paper damping, v3"), pinned loosely with its own short runs:
// the design keeps the paper's flexure damping with no tubing drag, runs period-1 at 130 ms at its
// own step and at half of it, near its calibrated speed, and Fig. 4's shape (100 and 160 ms both
// slower than 130 ms) holds. Measured 2026-12-20 on the v3 calibration
// (data/calibration/paper_damping_v3.json, evaluation 84, rounded to 4 digits): 0.5327 m/s, residual
// 0.0084 (dt 1e-4) and 0.0007 (5e-5, 0.5307 m/s); 100 ms 0.4880 m/s (-8.4 %), 160 ms 0.5018 m/s
// (-5.8 %), neither period-1 (residual 0.20, 0.08; not a target, not pinned). (v2, 2026-12-19:
// 0.5391 m/s, 100 / 160 ms -10.1 / -6.2 %.) Table 2 at 130 ms (docs/validation.md, "Calibration
// targets"): Delta Y 1.57 mm, rear swing 16.55 deg and mean pitch 12.08 deg are inside the issue's
// 30 % of the model column (the three entries v3 meets, pinned to that band); the front swing,
// 17.75 deg against 40.4, is pinned below 25 deg. The default until 2026-12-20, the stage-4
// tubing-drag calibration, is pinned by tests/apps/calibration_test.cpp.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/robot_model.h"
#include "physics_bullet/run.h"
#include "test_util.h"

namespace sprawl {
namespace {

Scenario default_design(std::initializer_list<std::string> sets) {
  const Scenario s = load_scenario(std::string(SPRAWL_SOURCE_DIR) + "/data/designs/sprawlita.json");
  return test::scenario_with(sets, s);
}

// The design's own 130 ms run (dt 1e-4 s, 6 s), made once and shared by the tests below.
const RunResult& at_130ms() {
  static const RunResult r = run_scenario(default_design({}));
  return r;
}

TEST(DefaultDesign, PaperHipDampingAndNoTubingDrag) {
  const Scenario s = default_design({});
  EXPECT_DOUBLE_EQ(s.hip.damping, 2.3e-4);  // paper, Fig. 2b's flexure
  EXPECT_FALSE(s.extensions.hip_tubing_drag.enabled);
  EXPECT_FALSE(s.extensions.lateral_hip_flexure.enabled);
  EXPECT_DOUBLE_EQ(s.contact.friction.v_s, 0.1);  // ADAMS's default transition speeds
  EXPECT_DOUBLE_EQ(s.contact.friction.v_t, 1.0);
}

TEST(DefaultDesign, PeriodOneAt130msAtItsStepAndHalfOfIt) {
  for (const char* dt : {"simulation.dt=1e-4", "simulation.dt=5e-5"}) {
    const RunResult r = run_scenario(default_design({dt}));
    std::printf("[ measured ] %s: %s, %.4f m/s, residual %.4f\n", dt, r.metrics.status.c_str(), r.metrics.speed,
                r.metrics.period1_residual);
    ASSERT_EQ(r.metrics.status, "ok") << dt;
    EXPECT_TRUE(r.metrics.period1) << dt << ": residual " << r.metrics.period1_residual;
    EXPECT_NEAR(r.metrics.speed, 0.532, 0.015) << dt;  // [m/s] measured 0.5327 / 0.5307
  }
}

TEST(DefaultDesign, ShorterAndLongerStridesAreSlower) {
  const RunResult& a = at_130ms();
  for (const char* t : {"gait.stride_period=0.1", "gait.stride_period=0.16"}) {
    const RunResult b = run_scenario(default_design({t}));
    std::printf("[ measured ] %s: %s, %.4f m/s (130 ms: %.4f)\n", t, b.metrics.status.c_str(), b.metrics.speed,
                a.metrics.speed);
    ASSERT_EQ(b.metrics.status, "ok") << t;
    // Fig. 4's shape target (issue 17): both band ends at least 5 % slower than 130 ms; measured
    // -8.4 % / -5.8 %, so 160 ms passes by 0.8 % of the speed.
    EXPECT_LT(b.metrics.speed, 0.95 * a.metrics.speed) << t;
  }
}

TEST(DefaultDesign, Table2EntriesItMeetsStayWithinThirtyPercent) {
  const Metrics& m = at_130ms().metrics;
  ASSERT_EQ(m.status, "ok");
  std::printf("[ measured ] dY %.4f mm, rear %.2f deg, mean pitch %.2f deg, front %.2f deg\n", 1e3 * m.delta_com_z,
              m.delta_theta_rear, m.mean_pitch, m.delta_theta_front);
  // Paper Table 2, model column, read from the project's one copy (data/measured/paper_table2.json,
  // experiment table2_model: ΔY 1.9 mm, rear 15.5 deg, mean pitch 9.6 deg), +-30 %.
  std::ifstream in(std::string(SPRAWL_SOURCE_DIR) + "/data/measured/paper_table2.json");
  const nlohmann::json table2 = nlohmann::json::parse(in);
  const nlohmann::json* model = nullptr;
  for (const auto& e : table2.at("experiments"))
    if (e.at("id") == "table2_model") model = &e.at("observations");
  ASSERT_NE(model, nullptr);
  const struct {
    const char* name;
    double value;
  } in_band[] = {{"delta_com_z", m.delta_com_z},            // [m] measured 1.57e-3
                 {"delta_theta_rear", m.delta_theta_rear},  // [deg] measured 16.55
                 {"mean_pitch", m.mean_pitch}};             // [deg] measured 12.08 (the band ends at 12.48)
  for (const auto& e : in_band) {
    const double table = model->at(e.name).at("value").get<double>();
    EXPECT_GE(e.value, 0.7 * table) << e.name;
    EXPECT_LE(e.value, 1.3 * table) << e.name;
  }
  EXPECT_LT(m.delta_theta_front, 25.0);  // [deg] measured 17.75; Table 2 40.4 (missed, docs/validation.md)
  EXPECT_GT(m.delta_theta_front, 10.0);  // [deg] the front legs do swing
}

}  // namespace
}  // namespace sprawl
