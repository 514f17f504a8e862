// The foot/ground contact law (paper eq. 3, Fn = k x^n + b xdot) in the running simulator, at rest:
// the robot is dropped with its valves shut (pneumatics.p_max = 0) and left to settle. Then the
// rate term vanishes, so every contact must carry exactly Fn = k x^n, the contacts together the
// weight, and (six-foot stance) in the proportions a rigid body on six k x^n springs takes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "physics_bullet/robot_sim.h"
#include "test_util.h"

namespace sprawl {
namespace {

using test::model_with;

// Settled stance: hips stiff (5 N*m/rad instead of 0.05) so the legs stay at their design angles,
// stick-slip friction so the feet do not creep (the regularized law has no static friction and the
// stance keeps creeping at ~1e-5 m/s for seconds), 1.5 s of settling. Recorded with simulate(), whose
// samples hold the forces of the state they record (RobotSim::sample() after step() pairs the new
// state with the forces of the previous one).
const std::initializer_list<std::string> kStance = {"pneumatics.p_max=0", "hip.stiffness=5",
                                                    "contact.friction.law=stick_slip", "simulation.duration=1.5",
                                                    "simulation.transient=0"};

Sample settled(const RobotModel& model) {
  const Trajectory tr = simulate(model);
  EXPECT_EQ(tr.status, "ok");
  return tr.samples.back();
}

// Foot sphere centre from the recorded joint state, independently of Bullet: the leg rotates about its
// hip axis by hip_q (right-handed; > 0 swings the foot backward) and the rod slides out along the leg
// by piston_x from the leg's length (legs.length + its pair's offset). World = base COM + R (p_body - base_com).
Eigen::Vector3d foot_centre(const RobotModel& m, const Sample& s, int leg) {
  const LegModel& L = m.legs[leg];
  const Eigen::Vector3d p_body =
      L.hip + Eigen::AngleAxisd(s.hip_q[leg], L.axis) * (L.dir * (L.length + s.piston_x[leg]));
  const Eigen::Quaterniond R(s.quat[0], s.quat[1], s.quat[2], s.quat[3]);
  return Eigen::Vector3d(s.pos[0], s.pos[1], s.pos[2]) + R * (p_body - m.base_com);
}

// Robot COM from the sample, legs at their undeflected retracted pose (the hip deflections and stop
// penetrations at rest, ~1e-4 rad and ~1e-4 m, move it by ~1e-5 m).
Eigen::Vector3d robot_com(const RobotModel& m, const Sample& s) {
  const Eigen::Quaterniond R(s.quat[0], s.quat[1], s.quat[2], s.quat[3]);
  return Eigen::Vector3d(s.pos[0], s.pos[1], s.pos[2]) + R * (m.robot_com - m.base_com);
}

// Checks common to every settled stance; returns the number of loaded feet.
int check_static_contacts(const RobotModel& m, const Sample& s) {
  const Contact& c = m.scenario.contact;
  const double W = m.total_mass * m.scenario.environment.gravity;
  double sum_fz = 0, sum_law = 0;
  int feet = 0;
  for (int k = 0; k < kSpheres; ++k) {
    const double x = s.penetration[k], fz = s.contact_force[k][2];
    sum_fz += fz;
    if (x <= 0) {
      EXPECT_EQ(fz, 0.0) << "sphere " << k << " carries force without penetrating";
      continue;
    }
    feet += k < kLegs;
    const double law = c.k * std::pow(x, c.n);  // eq. 3 without the rate term
    sum_law += law;
    std::printf("[ measured ] sphere %d: x = %.6e m, Fz = %.6f N, k x^n = %.6f N (%+.2e)\n", k, x, fz, law,
                fz / law - 1);
    EXPECT_NEAR(fz, law, 0.01 * law) << "sphere " << k;
    if (k < kLegs) {
      // Bullet's sphere/plane depth against the depth of the independently computed foot centre.
      const double depth = c.foot_radius - foot_centre(m, s, k).z();
      EXPECT_NEAR(x, depth, 1e-9) << "foot " << k;
    }
  }
  std::printf("[ measured ] sum Fz / W = %.7f, sum k x^n / W = %.7f, W = %.5f N, %d feet\n", sum_fz / W, sum_law / W, W,
              feet);
  EXPECT_NEAR(sum_fz, W, 0.005 * W);
  EXPECT_NEAR(sum_law, W, 0.005 * W);
  return feet;
}

// Default leg geometry (the common intersection point): the rear legs (43.5 deg) are shorter in
// height than the front (-8.5 deg) and middle (21.8 deg) ones, so the robot pitches nose-up onto
// four feet, with the COM (1.2 cm behind the middle hips) ahead of the middle feet.
TEST(ContactAtRest, DefaultStanceCarriesWeightWithStaticLaw) {
  const RobotModel m = model_with(kStance);
  const Sample s = settled(m);
  const int feet = check_static_contacts(m, s);
  EXPECT_GE(feet, 3);
  for (int k = kLegs; k < kSpheres; ++k) EXPECT_EQ(s.penetration[k], 0.0) << "body corner " << k << " touches";
}

// Six-foot stance: every leg vertical in the sagittal plane (geometry "angles", all 0 deg), so all six
// feet reach the ground. With rigid legs the body is a rigid plane on six springs Fn = k x^n: the
// penetrations are x_i = a + b X_i (heave a, pitch b, X_i the contact's fore-aft position), and
// statics fixes a, b by
//   sum_i k (a + b X_i)^n = W                     (vertical force)
//   sum_i k (a + b X_i)^n X_i = W X_com           (pitch moment: centre of pressure under the COM)
// The legs are not quite rigid: the rod sits on its retracted stop (2e4 N/m) under preload + axial foot
// load, which changes x_i by ~1e-5 m of ~2.6e-3 m between front and rear (< 1 % on the forces).
TEST(ContactAtRest, SixFootStanceWeightSplitMatchesRigidBodyOnPenaltySprings) {
  const RobotModel m = model_with(
      {"legs.geometry=angles", "legs.angles.front_deg=0", "legs.angles.middle_deg=0", "legs.angles.rear_deg=0"},
      test::scenario_with(kStance));
  const Sample s = settled(m);
  ASSERT_EQ(check_static_contacts(m, s), kLegs);
  const Contact& c = m.scenario.contact;
  const double W = m.total_mass * m.scenario.environment.gravity;

  // Centre of pressure = COM (horizontal), from the moment balance of the static body.
  double fz = 0, mx = 0, my = 0;
  for (int k = 0; k < kSpheres; ++k) {
    fz += s.contact_force[k][2];
    mx += s.contact_force[k][2] * s.contact_point[k][0];
    my += s.contact_force[k][2] * s.contact_point[k][1];
  }
  const Eigen::Vector3d com = robot_com(m, s);
  std::printf("[ measured ] centre of pressure (%.6f, %.6f) m, COM (%.6f, %.6f) m\n", mx / fz, my / fz, com.x(),
              com.y());
  EXPECT_NEAR(mx / fz, com.x(), 5e-5);
  EXPECT_NEAR(my / fz, com.y(), 5e-5);

  // Left/right symmetry of the design: mirror feet carry the same load.
  for (int pair = 0; pair < 3; ++pair)
    EXPECT_NEAR(s.contact_force[2 * pair][2], s.contact_force[2 * pair + 1][2], 1e-9) << "pair " << pair;

  // Solve the two statics equations for (a, b) by Newton, with the measured X_i.
  std::array<double, kLegs> X{};
  for (int k = 0; k < kLegs; ++k) X[k] = s.contact_point[k][0];
  double a = std::pow(W / (kLegs * c.k), 1.0 / c.n), b = 0;
  for (int it = 0; it < 50; ++it) {
    double f = -W, g = -W * com.x(), fa = 0, fb = 0, gb = 0;
    for (int k = 0; k < kLegs; ++k) {
      const double x = a + b * X[k], F = c.k * std::pow(x, c.n), dF = c.n * c.k * std::pow(x, c.n - 1);
      f += F;
      g += F * X[k];
      fa += dF;
      fb += dF * X[k];
      gb += dF * X[k] * X[k];
    }
    const double det = fa * gb - fb * fb;  // d(f,g)/d(a,b) = [[fa, fb], [fb, gb]]
    const double da = (gb * f - fb * g) / det, db = (fa * g - fb * f) / det;
    a -= da;
    b -= db;
    if (std::abs(da) < 1e-15 && std::abs(db) < 1e-13) break;
  }
  for (int k = 0; k < kLegs; ++k) {
    const double predicted = c.k * std::pow(a + b * X[k], c.n);
    std::printf("[ measured ] foot %d at X = %+.5f m: Fz = %.5f N, rigid-body split %.5f N (%+.3f %%)\n", k, X[k],
                s.contact_force[k][2], predicted, 100 * (s.contact_force[k][2] / predicted - 1));
    EXPECT_NEAR(s.contact_force[k][2], predicted, 0.01 * predicted) << "foot " << k;
  }
}

}  // namespace
}  // namespace sprawl
