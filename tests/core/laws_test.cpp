// The physics laws against their formulas (paper eqs. 2 and 3, Table 1).
#include <cmath>

#include <gtest/gtest.h>

#include "core/laws.h"
#include "core/robot_model.h"

namespace sprawl {
namespace {

TEST(ContactLaw, MatchesEquation3BeyondTheRamp) {
  Contact c;  // k = 62600 N/m^2, n = 2, b = 10 N*s/m
  for (double x : {0.001, 0.004, 0.008}) {
    for (double xd : {-0.05, 0.0, 0.1}) {
      const double expected = std::max(0.0, c.k * x * x + c.b * xd);
      EXPECT_NEAR(contact_normal_force(x, xd, c), expected, 1e-12 * std::max(1.0, expected)) << x << " " << xd;
    }
  }
}

TEST(ContactLaw, NoForceOutOfContactAndNeverPulls) {
  Contact c;
  EXPECT_EQ(contact_normal_force(0.0, 1.0, c), 0.0);
  EXPECT_EQ(contact_normal_force(-0.001, 1.0, c), 0.0);
  EXPECT_EQ(contact_normal_force(0.001, -10.0, c), 0.0);  // fast separation: clamp, no suction
}

TEST(ContactLaw, DampingRampsInOverTheFirstContact) {
  Contact c;
  c.ramp_depth = 2e-4;
  const double x = 0.5 * c.ramp_depth;  // halfway through the cubic step: ramp 0.5
  EXPECT_NEAR(contact_ramp(x, c), 0.5, 1e-12);
  EXPECT_NEAR(contact_normal_force(x, 0.1, c), c.k * x * x + 0.5 * c.b * 0.1, 1e-12);
  EXPECT_EQ(contact_ramp(0.0, c), 0.0);
  EXPECT_EQ(contact_ramp(2 * c.ramp_depth, c), 1.0);
}

TEST(RegularizedFriction, RisesFromZeroToStaticThenDynamic) {
  Friction f;
  f.v_s = 0.3;
  f.v_t = 0.6;
  EXPECT_EQ(regularized_mu(0.0, f), 0.0);
  EXPECT_NEAR(regularized_mu(f.v_s, f), f.mu_s, 1e-12);
  EXPECT_NEAR(regularized_mu(2 * f.v_s, f), f.mu_d, 1e-12);
  EXPECT_NEAR(regularized_mu(5 * f.v_s, f), f.mu_d, 1e-12);
  EXPECT_LT(regularized_mu(0.1 * f.v_s, f), 0.05 * f.mu_s);  // cubic start: ~3 (v/v_s)^2
  const Eigen::Vector3d F = regularized_friction(Eigen::Vector3d(0.6, 0, 0), 2.0, 1.0, f);
  EXPECT_NEAR(F.x(), -f.mu_d * 2.0, 1e-12);  // opposes the slip
  EXPECT_EQ(F.y(), 0.0);
}

TEST(StickSlipFriction, SticksBelowStaticLimitAndSlidesAtDynamic) {
  Friction f;
  StickSlipState st;
  const Eigen::Vector3d n(0, 0, 1);
  // First contact: anchored, no stretch, no force.
  Eigen::Vector3d F = stick_slip_friction(st, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), n, 1.0, 1.0, f);
  EXPECT_EQ(F.norm(), 0.0);
  // Stretched 0.5 mm: spring force 1 N < mu_s * 1 N = 1.2 N, sticks.
  F = stick_slip_friction(st, Eigen::Vector3d(5e-4, 0, 0), Eigen::Vector3d::Zero(), n, 1.0, 1.0, f);
  EXPECT_NEAR(F.x(), -f.anchor_stiffness * 5e-4, 1e-12);
  EXPECT_FALSE(st.sliding);
  // Stretched 1 mm: 2 N > 1.2 N, slides at mu_d Fn and the anchor follows.
  F = stick_slip_friction(st, Eigen::Vector3d(1e-3, 0, 0), Eigen::Vector3d(0.01, 0, 0), n, 1.0, 1.0, f);
  EXPECT_TRUE(st.sliding);
  EXPECT_NEAR(F.norm(), f.mu_d * 1.0, 1e-12);
  EXPECT_LT(F.x(), 0.0);
  // Stops moving: the anchor spring alone carries mu_d Fn <= limit, sticks again.
  F = stick_slip_friction(st, Eigen::Vector3d(1e-3, 0, 0), Eigen::Vector3d::Zero(), n, 1.0, 1.0, f);
  EXPECT_FALSE(st.sliding);
  EXPECT_NEAR(F.norm(), f.mu_d, 1e-9);
}

TEST(PressureModel, ExactExponentialOfEquation2) {
  const double tau = 0.02, p_max = 3e5, dt = 1e-4;
  double p = 0;
  for (int n = 1; n <= 1000; ++n) {
    p = pressure_step(p, p_max, dt, tau);
    EXPECT_NEAR(p, p_max * (1 - std::exp(-n * dt / tau)), 1e-9 * p_max);
  }
  const double p_on = p;
  for (int n = 1; n <= 500; ++n) p = pressure_step(p, 0.0, dt, tau);
  EXPECT_NEAR(p, p_on * std::exp(-500 * dt / tau), 1e-9 * p_max);
}

TEST(Valves, AlternatingTripodsWithDuty) {
  Gait g;
  g.stride_period = 0.1;
  g.duty = 0.4;
  EXPECT_TRUE(valve_open(0.0, 0, g));
  EXPECT_TRUE(valve_open(0.039, 0, g));
  EXPECT_FALSE(valve_open(0.041, 0, g));
  EXPECT_FALSE(valve_open(0.049, 1, g));
  EXPECT_TRUE(valve_open(0.051, 1, g));
  EXPECT_FALSE(valve_open(0.091, 1, g));
  EXPECT_TRUE(valve_open(0.1001, 0, g));  // periodic
  EXPECT_EQ(leg_tripod(0), 0);            // L1, R2, L3 together
  EXPECT_EQ(leg_tripod(3), 0);
  EXPECT_EQ(leg_tripod(4), 0);
  EXPECT_EQ(leg_tripod(1), 1);
}

TEST(Piston, ForceOfTable1AndHardStops) {
  Piston p;
  const double A = M_PI * 0.002 * 0.002;
  EXPECT_NEAR(piston_area(p), A, 1e-15);
  EXPECT_NEAR(piston_force(0.01, 0.1, 2e5, p), 2e5 * A - (1.5 + 55 * 0.01) - 0.002 * 0.1, 1e-12);
  EXPECT_EQ(hard_stop_force(0.01, 0.0, p), 0.0);
  EXPECT_NEAR(hard_stop_force(-1e-4, 0.0, p), p.stop_stiffness * 1e-4, 1e-12);
  EXPECT_NEAR(hard_stop_force(p.stroke + 1e-4, 0.0, p), -p.stop_stiffness * 1e-4, 1e-12);
  EXPECT_EQ(hard_stop_force(-1e-4, 10.0, p), 0.0);  // a stop pushes, never pulls
}

TEST(Hip, SpringDamper) {
  Hip h;
  EXPECT_NEAR(hip_torque(0.2, -1.0, h), -0.05 * 0.2 + 2.3e-4, 1e-15);
}

TEST(LowPass, ExactForConstantInput) {
  double y = 0;
  for (int n = 1; n <= 100; ++n) y = low_pass_step(y, 1.0, 1e-3, 0.13);
  EXPECT_NEAR(y, 1 - std::exp(-0.1 / 0.13), 1e-12);
}

TEST(LegGeometry, IntersectionPointGivesAngles) {
  Scenario s;
  s.legs.intersection = {0.04, 0.10};
  const auto th = leg_angles_from_intersection(s);
  EXPECT_NEAR(th[0], std::atan2(0.04 - 0.055, 0.10), 1e-15);  // front: foot slightly ahead
  EXPECT_NEAR(th[1], std::atan2(0.04, 0.10), 1e-15);
  EXPECT_NEAR(th[2], std::atan2(0.04 + 0.055, 0.10), 1e-15);  // rear: most inclined
  const RobotModel m = compile_model(s);
  for (int i = 0; i < kLegs; ++i) {
    EXPECT_NEAR(m.legs[i].dir.norm(), 1.0, 1e-12);
    EXPECT_NEAR(m.legs[i].axis.dot(m.legs[i].dir), 0.0, 1e-12);
    EXPECT_EQ(m.legs[i].hip.y() > 0, leg_side(i) > 0);
    EXPECT_EQ(m.legs[i].dir.y() > 0, leg_side(i) > 0);  // splayed outward
  }
  EXPECT_NEAR(m.total_mass, 0.27, 1e-9);  // RHex01 Table I: Sprawlita 0.27 kg
  EXPECT_LT(m.robot_com.x(), 0.0);        // paper: COM slightly behind the middle legs
}

}  // namespace
}  // namespace sprawl
