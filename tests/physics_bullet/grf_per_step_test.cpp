// Ground-reaction metrics (core/metrics.h, "Ground reaction forces") are accumulated at every
// integration step inside simulate(), not integrated from the recorded samples: the same run at two
// record rates reports the same impulses and peaks, and each impulse equals sum F_n * dt over the
// stride's steps (semi-implicit Euler holds step n's force over [t_n, t_n + dt), docs/timestep.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/metrics.h"
#include "physics_bullet/robot_sim.h"
#include "physics_bullet/run.h"
#include "test_util.h"

namespace sprawl {
namespace {

Scenario tubing_drag(double record_rate) {
  Scenario s = load_scenario(std::string(SPRAWL_SOURCE_DIR) + "/data/designs/sprawlita_tubing_drag.json");
  return test::scenario_with({"simulation.duration=2.0", "simulation.transient=1.0", "simulation.dt=1e-4",
                              "simulation.record_rate=" + std::to_string(record_rate)},
                             s);
}

TEST(GrfPerStep, IndependentOfRecordRate) {
  const RunResult a = run_scenario(tubing_drag(1000.0));
  const RunResult b = run_scenario(tubing_drag(250.0));
  ASSERT_EQ(a.metrics.status, "ok");
  ASSERT_GE(a.metrics.strides, 3);
  for (int p = 0; p < 3; ++p) {
    const GrfPair& x = a.metrics.grf[p];
    const GrfPair& y = b.metrics.grf[p];
    // The dynamics do not depend on the record rate, so the accumulators agree to rounding.
    EXPECT_NEAR(x.impulse_x, y.impulse_x, 1e-12) << "pair " << p;
    EXPECT_NEAR(x.propulsive_impulse, y.propulsive_impulse, 1e-12) << "pair " << p;
    EXPECT_NEAR(x.braking_impulse, y.braking_impulse, 1e-12) << "pair " << p;
    EXPECT_NEAR(x.swing_impulse_x, y.swing_impulse_x, 1e-12) << "pair " << p;
    EXPECT_DOUBLE_EQ(x.peak_z, y.peak_z) << "pair " << p;
  }
  // The sample-based integrals (the old behaviour) do depend on it: a touchdown spike lasts a few
  // steps, and 1 kHz or 250 Hz samples miss most of it.
  Trajectory ta = a.trajectory, tb = b.trajectory;
  ta.grf_per_step = tb.grf_per_step = false;
  const Metrics oa = compute_metrics(ta, metrics_options(tubing_drag(1000.0)));
  const Metrics ob = compute_metrics(tb, metrics_options(tubing_drag(250.0)));
  std::printf("front peak_z: per step %.3f N, 1 kHz samples %.3f N, 250 Hz samples %.3f N\n", a.metrics.grf[0].peak_z,
              oa.grf[0].peak_z, ob.grf[0].peak_z);
  std::printf("front braking impulse: per step %.3f mN*s, 1 kHz samples %.3f, 250 Hz samples %.3f\n",
              1e3 * a.metrics.grf[0].braking_impulse, 1e3 * oa.grf[0].braking_impulse, 1e3 * ob.grf[0].braking_impulse);
  EXPECT_GE(a.metrics.grf[0].peak_z, oa.grf[0].peak_z);
  EXPECT_NE(oa.grf[0].peak_z, ob.grf[0].peak_z);
}

// The nose-dive test's front-corner impulse is accumulated the same way: a nose-diving run (the
// tubing-drag Sprawlita, the default design until 2026-12-20, at an 80 ms stride) gives the same impulse and verdict at
// any record rate, and the impulse is the hand sum of |F_z| * dt of spheres 6 and 7 over the analysis window.
TEST(GrfPerStep, NoseDiveImpulseIndependentOfRecordRate) {
  auto at = [](double rate) {
    Scenario s = tubing_drag(rate);
    s.gait.stride_period = 0.08;
    return s;
  };
  const RunResult a = run_scenario(at(1000.0));
  const RunResult b = run_scenario(at(100.0));
  ASSERT_GE(a.metrics.strides, 3);
  ASSERT_GT(a.metrics.front_body_contact_impulse, 0.0) << "the 80 ms stride touches the nose down";
  EXPECT_NEAR(a.metrics.front_body_contact_impulse, b.metrics.front_body_contact_impulse, 1e-12);
  EXPECT_EQ(a.metrics.status, b.metrics.status);

  const Scenario s = at(1000.0);
  const double dt = s.simulation.dt;
  const long n0 = std::lround(a.metrics.analysis_start / dt), n1 = std::lround(a.metrics.analysis_end / dt);
  RobotSim sim(compile_model(s), SimOptions{});
  double hand = 0;
  for (long n = 0; n < n1; ++n) {
    sim.step();
    if (n < n0) continue;
    const Sample x = sim.sample();
    hand += (std::abs(x.contact_force[kFrontCorners[0]][2]) + std::abs(x.contact_force[kFrontCorners[1]][2])) * dt;
  }
  std::printf("front-corner impulse: metric %.6f N*s, hand sum %.6f N*s\n", a.metrics.front_body_contact_impulse, hand);
  EXPECT_NEAR(a.metrics.front_body_contact_impulse, hand, 1e-9 * hand + 1e-12);
}

// The period-1 residual (core/metrics.h "Period-1") scales each state's stride-to-stride change by
// its range over the stride, taken from the recorded samples, not from every step. Measured
// (2026-12-18, 4 s runs, dt 2e-4): tubing-drag Sprawlita 0.013606 / 0.013552 / 0.013544 at 250 / 1000 /
// 5000 Hz, the outdoor Fig. 8 optimum 0.016177 / 0.016083 / 0.016082: below 0.7 % of the value.
// Pinned here: 1 kHz and 4 kHz give the same verdict and residuals within 1 %.
TEST(GrfPerStep, Period1ResidualNearlyIndependentOfRecordRate) {
  const RunResult a = run_scenario(tubing_drag(1000.0));
  const RunResult b = run_scenario(tubing_drag(4000.0));
  ASSERT_EQ(a.metrics.status, "ok");
  ASSERT_TRUE(std::isfinite(a.metrics.period1_residual));
  EXPECT_EQ(a.metrics.period1, b.metrics.period1);
  EXPECT_NEAR(a.metrics.period1_residual, b.metrics.period1_residual, 0.01 * a.metrics.period1_residual);
  // The speed's heading is the stride's mean over the recorded samples (core/metrics.h): measured
  // 2026-12-24, 0.51219465310 / 0.51219465291 m/s at 1 / 4 kHz (4e-10 apart).
  EXPECT_NEAR(a.metrics.speed, b.metrics.speed, 1e-8 * a.metrics.speed);
}

// Recomputes the front-left foot's impulses over the analysed strides by stepping a RobotSim by
// hand and summing F_n * dt, n over the steps with t_start <= t_n < t_end.
TEST(GrfPerStep, ImpulseIsSumOfStepForces) {
  const Scenario s = tubing_drag(1000.0);
  const RunResult r = run_scenario(s);
  ASSERT_EQ(r.metrics.status, "ok");
  const double dt = s.simulation.dt, T = s.gait.stride_period;
  const long n0 = std::lround(r.metrics.analysis_start / dt), n1 = std::lround(r.metrics.analysis_end / dt);
  const double strides = std::round((r.metrics.analysis_end - r.metrics.analysis_start) / T);
  ASSERT_EQ(strides, r.metrics.strides);
  RobotSim sim(compile_model(s), SimOptions{});
  double ix[2] = {0, 0};
  for (long n = 0; n < n1; ++n) {
    // step() computes the forces at t_n from the state at t_n, then integrates; the sample after it
    // holds those forces, the sample before it the heading at t_n.
    const double yaw = sim.sample().yaw;
    sim.step();
    if (n < n0) continue;
    const Sample x = sim.sample();
    for (int leg = 0; leg < 2; ++leg)
      ix[leg] += (x.contact_force[leg][0] * std::cos(yaw) + x.contact_force[leg][1] * std::sin(yaw)) * dt;
  }
  // grf_front_impulse_x is the mean over the two front legs and the strides.
  const double expected = 0.5 * (ix[0] + ix[1]) / strides;
  std::printf("front impulse_x: metric %.6f mN*s, hand sum %.6f mN*s\n", 1e3 * r.metrics.grf[0].impulse_x,
              1e3 * expected);
  EXPECT_NEAR(r.metrics.grf[0].impulse_x, expected, 1e-9 * std::abs(expected) + 1e-12);
}

}  // namespace
}  // namespace sprawl
