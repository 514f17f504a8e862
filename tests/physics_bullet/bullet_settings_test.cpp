// Bullet's btMultiBody defaults that would corrupt this model (docs/bullet_notes.md,
// section 1): link damping 0.04 (linear + quadratic, on every link and the base), generalized
// velocities clamped to +-100 (rad/s or m/s), sleeping below 0.05 (m/s)^2 after 2 s. Read back from
// the btMultiBody, and checked by behaviour: a leg swinging well above 100 rad/s, undamped.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "physics_bullet/robot_sim.h"
#include "test_util.h"

namespace sprawl {
namespace {

TEST(BulletSettings, DampingClampAndSleepingAreOff) {
  for (const SimOptions o : {SimOptions{false, true}, SimOptions{true, false}}) {
    RobotSim sim(test::model_with({}), o);
    const BulletSettings b = sim.bullet_settings();
    EXPECT_EQ(b.linear_damping, 0.0);
    EXPECT_EQ(b.angular_damping, 0.0);
    EXPECT_GE(b.max_coordinate_velocity, 1e6);
    EXPECT_FALSE(b.can_sleep);
  }
}

// Body fixed, no gravity, no contacts; leg 0 released from q0 = 0.5 rad on a stiff hip (K = 10 N*m/rad)
// with every damper off: it swings as I q'' = -K q, peak |q'| = q0 omega_n = q0 sqrt(K / I) ~ 300 rad/s,
// three times Bullet's default clamp (which would cap |q'| at exactly 100). The rod is held on its
// retracted stop against the centrifugal force m_rod L qdot^2 ~ 12 N by a 30 N preload (rod near
// x0 = -F0 / (k + k_stop), so the leg inertia is I = legs.inertia - m_rod (L^2 - (L + x0)^2)).
// Energy: with no damping, E(t) - E(0) is integration error only. The rod starts at x = 0 and rings
// undamped on the stop between 0 and 2 x0, touching the stop's edge, where the force has a kink, so
// the error is not a bounded shadow-energy oscillation but a slow O(dt) drift (-0.7 % at dt = 1e-5,
// -0.34 % at 5e-6 over 0.2 s = 38 periods). Bullet's default link damping (0.04, linear + quadratic
// in the link speeds of ~10-20 m/s) would remove several % over the same time, independently of dt.
// Checked: |E - E0| < 1 % of E0 at dt = 1e-5, and it halves (ratio 1.6-2.6) at dt = 5e-6.
struct SpinRun {
  double qd_peak = 0, max_dev = 0, E0 = 0, wn = 0;
};

SpinRun spin(double dt) {
  const RobotModel m = test::model_with({"environment.gravity=0", "hip.stiffness=10", "hip.damping=0",
                                         "piston.damping=0", "piston.stop_damping=0", "piston.preload=30",
                                         "pneumatics.p_max=0", "simulation.dt=" + std::to_string(dt)});
  const Scenario& s = m.scenario;
  const double q0 = 0.5, L = s.legs.length, x0 = -s.piston.preload / (s.piston.spring_k + s.piston.stop_stiffness);
  const double I = s.legs.inertia - m.rod_mass * (L * L - (L + x0) * (L + x0));
  SpinRun r;
  r.wn = std::sqrt(s.hip.stiffness / I);
  RobotSim sim(m, SimOptions{true, false});
  sim.set_hip_angle(0, q0);
  r.E0 = sim.energy();
  const long steps = std::lround(0.2 / dt);
  for (long n = 0; n < steps; ++n) {
    sim.step();
    r.qd_peak = std::max(r.qd_peak, std::abs(sim.sample().hip_qd[0]));
    r.max_dev = std::max(r.max_dev, std::abs(sim.energy() - r.E0));
  }
  return r;
}

TEST(BulletSettings, LegSwingsPast100RadPerSecondWithoutHiddenDamping) {
  const double q0 = 0.5;
  const SpinRun coarse = spin(1e-5), fine = spin(5e-6);
  std::printf(
      "[ measured ] peak |hip_qd| %.2f rad/s vs q0 omega_n %.2f rad/s (%+.2f %%); max |E - E0| / E0: "
      "dt 1e-5 %.2e, dt 5e-6 %.2e (ratio %.2f)\n",
      coarse.qd_peak, q0 * coarse.wn, 100 * (coarse.qd_peak / (q0 * coarse.wn) - 1), coarse.max_dev / coarse.E0,
      fine.max_dev / fine.E0, coarse.max_dev / fine.max_dev);
  EXPECT_GT(coarse.qd_peak, 100.0);
  EXPECT_NEAR(coarse.qd_peak, q0 * coarse.wn, 0.02 * q0 * coarse.wn);
  EXPECT_LT(coarse.max_dev, 0.01 * coarse.E0);
  EXPECT_GT(coarse.max_dev / fine.max_dev, 1.6);
  EXPECT_LT(coarse.max_dev / fine.max_dev, 2.6);
}

}  // namespace
}  // namespace sprawl
