// Friction on an inclined plane (environment.ground.incline_deg; ground rising toward +x, so
// "down the slope" is -x): a block on a slope of angle a sticks while tan a < mu_s and, once
// sliding, accelerates down the slope at g (sin a - mu_d cos a), the normal force totalling
// m g cos a (no acceleration along the normal) and every foot slipping in the same direction.
//
// Posture: the robot must neither tip nor fold. Legs vertical in the sagittal plane ("angles", all
// 0 deg) and splayed 70 deg sideways put the hips 22 mm above the ground; hips stiff (5 N*m/rad, 100x
// the paper's) so the legs keep their angles. Valves shut (p_max = 0), tether off (it would add drag
// on a sliding body), dropped from 0.5 mm. On 56 deg the uphill (front) feet unload and the robot
// slides on four feet with a constant ~1.7 deg of extra nose-up pitch: it does not tip.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>

#include "physics_bullet/robot_sim.h"
#include "test_util.h"

namespace sprawl {
namespace {

using test::kDegToRad;

RobotModel slope_model(double incline_deg, const std::string& law) {
  return test::model_with({"pneumatics.p_max=0", "hip.stiffness=5", "legs.splay_deg=70", "legs.geometry=angles",
                           "legs.angles.front_deg=0", "legs.angles.middle_deg=0", "legs.angles.rear_deg=0",
                           "tether.enabled=false", "simulation.drop_height=0.0005", "contact.friction.law=" + law,
                           "environment.ground.incline_deg=" + std::to_string(incline_deg)});
}

// Body COM velocity and position along the slope, positive uphill: e = (cos a, 0, sin a).
struct SlopeTrack {
  std::vector<double> t, s, v;
  double max_pitch_rel = 0;  // |pitch - a| [rad]
  int min_contacts = kSpheres, max_corner_contacts = 0;
};

SlopeTrack track(const RobotModel& m, double t_start, double t_end) {
  const double a = m.scenario.environment.ground.incline_deg * kDegToRad, dt = m.scenario.simulation.dt;
  const Eigen::Vector3d e(std::cos(a), 0, std::sin(a));
  RobotSim sim(m);
  SlopeTrack out;
  const long n0 = std::lround(t_start / dt), n1 = std::lround(t_end / dt);
  for (long n = 1; n <= n1; ++n) {
    sim.step();
    if (n < n0) continue;
    const Sample s = sim.sample();
    out.t.push_back(s.t);
    out.s.push_back(Eigen::Vector3d(s.pos[0], s.pos[1], s.pos[2]).dot(e));
    out.v.push_back(Eigen::Vector3d(s.vel[0], s.vel[1], s.vel[2]).dot(e));
    out.max_pitch_rel = std::max(out.max_pitch_rel, std::abs(s.pitch - a));
    int feet = 0, corners = 0;
    for (int k = 0; k < kSpheres; ++k) (k < kLegs ? feet : corners) += s.penetration[k] > 0;
    out.min_contacts = std::min(out.min_contacts, feet);
    out.max_corner_contacts = std::max(out.max_corner_contacts, corners);
  }
  EXPECT_TRUE(sim.finite());
  return out;
}

void expect_upright(const SlopeTrack& tr) {
  EXPECT_GE(tr.min_contacts, 4);
  EXPECT_EQ(tr.max_corner_contacts, 0) << "the body touches the slope";
  EXPECT_LT(tr.max_pitch_rel, 5 * kDegToRad) << "tipping";
}

// tan 40 deg = 0.84 < mu_s = 1.2: after 0.5 s of landing and settling the robot stays put over the
// next 0.5 s: speed < 1 mm/s, displacement < 1 mm (the anchor springs hold it elastically).
TEST(FrictionIncline, StickSlipHoldsOn40Degrees) {
  const SlopeTrack tr = track(slope_model(40, "stick_slip"), 0.5, 1.0);
  double vmax = 0;
  for (double v : tr.v) vmax = std::max(vmax, std::abs(v));
  const double moved = tr.s.back() - tr.s.front();
  std::printf(
      "[ measured ] stick-slip 40 deg, t in [0.5, 1] s: max |v| %.3e m/s, displacement %.3e m, "
      "max |pitch - a| %.2f deg, >= %d feet\n",
      vmax, moved, tr.max_pitch_rel / kDegToRad, tr.min_contacts);
  EXPECT_LT(vmax, 1e-3);
  EXPECT_LT(std::abs(moved), 1e-3);
  expect_upright(tr);
}

// tan 56 deg = 1.48 > mu_s: the robot slides from touchdown; over t in [0.2, 0.5] s (after landing
// transients) the fitted acceleration down the slope is g (sin a - mu_d cos a) = 2.208 m/s^2, 5 %.
TEST(FrictionIncline, StickSlipSlidesOn56DegreesWithDynamicFriction) {
  const RobotModel m = slope_model(56, "stick_slip");
  const SlopeTrack tr = track(m, 0.2, 0.5);
  const double a = 56 * kDegToRad, g = m.scenario.environment.gravity, mu_d = m.scenario.contact.friction.mu_d;
  const double expected = -g * (std::sin(a) - mu_d * std::cos(a));  // along +e (uphill): negative
  const double measured = test::fitted_slope(tr.t, tr.v);
  std::printf(
      "[ measured ] stick-slip 56 deg: acceleration along the slope %.4f m/s^2 vs %.4f (%+.2f %%), "
      "v(0.5 s) = %.3f m/s, max |pitch - a| %.2f deg, >= %d feet\n",
      measured, expected, 100 * (measured / expected - 1), tr.v.back(), tr.max_pitch_rel / kDegToRad, tr.min_contacts);
  EXPECT_NEAR(measured, expected, 0.05 * std::abs(expected));
  expect_upright(tr);
}

// The regularized (ADAMS-style) law has no static friction: mu(v) = mu_s u^2 (3 - 2u), u = v / v_s,
// for v <= v_s. On 40 deg the robot creeps down at the speed where friction balances gravity:
//   mu(v*) = tan a  ->  3 u^2 - 2 u^3 = tan a / mu_s = 0.699  ->  u* = 0.636, v* = 0.191 m/s < v_s.
// The approach to v* has a time constant 1 / (g cos a mu'(v*)) ~ 25 ms; measured over [0.3, 0.5] s.
TEST(FrictionIncline, RegularizedCreepsOn40DegreesBelowTransitionSpeed) {
  const RobotModel m = slope_model(40, "regularized");
  const Friction& f = m.scenario.contact.friction;
  const double a = 40 * kDegToRad, target = std::tan(a) / f.mu_s;
  double lo = 0, hi = 1;  // bisection of 3u^2 - 2u^3 = target (monotone on [0, 1])
  for (int i = 0; i < 100; ++i) {
    const double u = 0.5 * (lo + hi);
    (u * u * (3 - 2 * u) < target ? lo : hi) = u;
  }
  const double v_star = 0.5 * (lo + hi) * f.v_s;
  const SlopeTrack tr = track(m, 0.3, 0.5);
  const double creep = -test::fitted_slope(tr.t, tr.s);  // mean speed down the slope
  std::printf("[ measured ] regularized 40 deg: creep %.5f m/s vs v* %.5f m/s (%+.3f %%), v_s = %.2f m/s\n", creep,
              v_star, 100 * (creep / v_star - 1), f.v_s);
  EXPECT_GT(creep, 0);
  EXPECT_LT(creep, f.v_s);
  EXPECT_NEAR(creep, v_star, 0.01 * v_star);
  EXPECT_NEAR(tr.v.front(), tr.v.back(), 1e-3 * v_star) << "not yet steady";
  expect_upright(tr);
}

// A robot resting upright on a slope has not flipped. simulate() ends a run as "flip" when |roll| or
// |pitch| exceeds simulation.flip_deg; on a slope both must be measured from the ground, not from the
// horizontal. Here: 40 deg slope, robot held by stick-slip friction (pitch ~41.4 deg from the horizontal,
// ~1.4 deg from the slope), flip_deg = 30.
TEST(FrictionIncline, RestingOnASlopeSteeperThanFlipThresholdIsNotAFlip) {
  const Scenario s =
      test::scenario_with({"simulation.flip_deg=30", "simulation.duration=0.5", "simulation.transient=0"},
                          slope_model(40, "stick_slip").scenario);
  const Trajectory tr = simulate(compile_model(s));
  std::printf("[ measured ] 40 deg slope, flip_deg 30: status %s at t = %.4f s, pitch %.2f deg\n", tr.status.c_str(),
              tr.end_time, tr.samples.back().pitch / kDegToRad);
  EXPECT_EQ(tr.status, "ok");
  EXPECT_NEAR(tr.end_time, 0.5, 1e-9);
}

}  // namespace
}  // namespace sprawl
