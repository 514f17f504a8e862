// Energy conservation with every damper, actuator, friction and the tether off, and free fall.
// RobotSim::energy() = kinetic + gravity + hip and piston springs + hard stops + contact springs
// (k x^(n+1) / (n+1)); with nothing dissipating, the exact flow conserves it. Semi-implicit
// (symplectic) Euler conserves a nearby "shadow" energy instead: E(t) - E(0) oscillates without
// secular drift, with an amplitude ~ omega dt of each mode's energy, so it halves with dt.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "physics_bullet/robot_sim.h"
#include "test_util.h"

namespace sprawl {
namespace {

using test::model_with;

const double kDrop = 0.01;  // [m]
const std::initializer_list<std::string> kConservative = {"pneumatics.p_max=0",
                                                          "hip.damping=0",
                                                          "piston.damping=0",
                                                          "piston.stop_damping=0",
                                                          "contact.b=0",
                                                          "contact.friction.law=regularized",
                                                          "contact.friction.mu_s=0",
                                                          "contact.friction.mu_d=0",
                                                          "tether.enabled=false",
                                                          "simulation.drop_height=0.01"};

struct EnergyRun {
  double max_dev = 0;    // max |E(t) - E(0)| [J]
  double final_dev = 0;  // E(end) - E(0) [J]
  double mgh = 0;        // total weight * drop height [J]: the kinetic energy at touchdown
  bool touched = false;
};

EnergyRun energy_run(double dt, double duration) {
  const RobotModel m = model_with({"simulation.dt=" + std::to_string(dt)}, test::scenario_with(kConservative));
  RobotSim sim(m);
  EnergyRun r;
  r.mgh = m.total_mass * m.scenario.environment.gravity * kDrop;
  const double E0 = sim.energy();
  const long steps = std::lround(duration / dt);
  for (long n = 0; n < steps; ++n) {
    sim.step();
    const double d = sim.energy() - E0;
    r.max_dev = std::max(r.max_dev, std::abs(d));
    r.final_dev = d;
    if (!r.touched)
      for (double x : sim.sample().penetration) r.touched = r.touched || x > 0;
  }
  EXPECT_TRUE(sim.finite());
  return r;
}

// The robot falls 1 cm, lands on undamped, frictionless penalty springs and keeps bouncing (several
// impacts in 0.5 s). Bound: 2 % of the touchdown kinetic energy m g h at dt = 1e-4 (measured 1.3 %),
// and first order: halving dt halves the deviation (ratio 2 +- 25 %).
TEST(Energy, ConservedWithinFirstOrderShadowErrorWhenNothingDissipates) {
  const EnergyRun coarse = energy_run(1e-4, 0.5), fine = energy_run(5e-5, 0.5);
  std::printf(
      "[ measured ] m g h = %.5f J; max |E - E0|: dt 1e-4 %.4e J (%.3f %% of mgh), dt 5e-5 %.4e J "
      "(%.3f %%); ratio %.3f; E(end) - E0: %.2e J, %.2e J\n",
      coarse.mgh, coarse.max_dev, 100 * coarse.max_dev / coarse.mgh, fine.max_dev, 100 * fine.max_dev / fine.mgh,
      coarse.max_dev / fine.max_dev, coarse.final_dev, fine.final_dev);
  ASSERT_TRUE(coarse.touched);
  EXPECT_LT(coarse.max_dev, 0.02 * coarse.mgh);
  EXPECT_LT(fine.max_dev, 0.01 * fine.mgh);
  EXPECT_GT(coarse.max_dev / fine.max_dev, 1.5);
  EXPECT_LT(coarse.max_dev / fine.max_dev, 2.5);
}

// Free fall before touchdown. The whole robot's COM obeys z'' = -g; semi-implicit Euler
// (v += -g dt, then z += v dt) gives exactly v_n = -g n dt and
//   z_n = z0 - g dt^2 n (n + 1) / 2 = z0 - g t^2 / 2 - g t dt / 2,
// i.e. the continuous z0 - g t^2/2 with a first-order error g t dt / 2.
// With piston.preload = 0 nothing inside the robot is loaded in uniform gravity, so the base moves
// exactly as the COM: discrete formula to rounding (1e-12 m), continuous within g t dt / 2.
TEST(Energy, FreeFallIsSemiImplicitEulerOfGravity) {
  const RobotModel m = model_with({"piston.preload=0"}, test::scenario_with(kConservative));
  const double g = m.scenario.environment.gravity, dt = m.scenario.simulation.dt;
  RobotSim sim(m);
  const Vec3 start = sim.sample().pos;
  const double z0 = start[2];
  const long steps = std::lround(0.9 * std::sqrt(2 * kDrop / g) / dt);  // touchdown at sqrt(2h/g) = 45 ms
  double worst_discrete = 0, worst_ratio = 0;
  for (long n = 1; n <= steps; ++n) {
    sim.step();
    const Sample s = sim.sample();
    const double t = n * dt;
    for (double x : s.penetration) ASSERT_EQ(x, 0.0);
    const double z_discrete = z0 - g * dt * dt * n * (n + 1) / 2.0, z_exact = z0 - g * t * t / 2;
    worst_discrete = std::max(worst_discrete, std::abs(s.pos[2] - z_discrete));
    worst_ratio = std::max(worst_ratio, std::abs(s.pos[2] - z_exact) / (g * t * dt / 2));
    ASSERT_NEAR(s.pos[2], z_discrete, 1e-12) << "t " << t;
    ASSERT_NEAR(s.vel[2], -g * t, 1e-12) << "t " << t;
    ASSERT_LE(std::abs(s.pos[2] - z_exact), g * t * dt / 2 * (1 + 1e-6) + 1e-12) << "t " << t;
    ASSERT_NEAR(s.pos[0], start[0], 1e-12);
    ASSERT_NEAR(s.pos[1], start[1], 1e-12);
  }
  std::printf(
      "[ measured ] free fall (no preload) %ld steps: |z - discrete| <= %.2e m, |z - continuous| <= %.4f "
      "x g t dt / 2\n",
      steps, worst_discrete, worst_ratio);
}

// The same fall with the Table 1 preload: the rods start at x = 0 and are pushed onto their
// retracted stops, where (undamped here) they ring between 0 and -2 F0 / k_stop. Momentum
// conservation moves the base by at most (6 m_rod / m_total) 2 F0 / k_stop opposite to them, on top
// of the integration error g t dt / 2.
TEST(Energy, FreeFallWithPreloadedRodsStaysWithinRingingBound) {
  const RobotModel m = model_with({}, test::scenario_with(kConservative));
  const double g = m.scenario.environment.gravity, dt = m.scenario.simulation.dt;
  const Piston& p = m.scenario.piston;
  const double ringing = kLegs * m.rod_mass / m.total_mass * 2 * p.preload / p.stop_stiffness;
  RobotSim sim(m);
  const double z0 = sim.sample().pos[2];
  const long steps = std::lround(0.9 * std::sqrt(2 * kDrop / g) / dt);
  double worst = 0;
  for (long n = 1; n <= steps; ++n) {
    sim.step();
    const double t = n * dt, err = std::abs(sim.sample().pos[2] - (z0 - g * t * t / 2));
    worst = std::max(worst, err - g * t * dt / 2);
    ASSERT_LE(err, g * t * dt / 2 + ringing) << "t " << t;
  }
  std::printf("[ measured ] free fall (preload): excess over g t dt / 2 at most %.2e m, ringing bound %.2e m\n", worst,
              ringing);
}

}  // namespace
}  // namespace sprawl
