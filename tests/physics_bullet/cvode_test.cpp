// simulation.integrator = "cvode_bdf" (physics_bullet/cvode_bdf.h, docs/timestep.md "Integrators"):
// the CVODE wrapper on a closed-form stiff ODE, Bullet's articulated-body output read with dt = 0,
// the whole model in free fall against its closed form, bit-identical reruns, and the input checks.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include "core/error.h"
#include "core/robot_model.h"
#include "core/stability_limits.h"
#include "physics_bullet/cvode_bdf.h"
#include "physics_bullet/robot_sim.h"
#include "physics_bullet/run.h"
#include "test_util.h"
#include "common/errors.h"

namespace sprawl {
namespace {

using ::testing::HasSubstr;

using test::error_of;

// y' = lambda (y - cos t) - sin t, y(0) = 1: the solution is cos t whatever lambda; with
// lambda = -1e5 1/s the explicit Euler limit is 2e-5 s. A quadrature z' = y gives sin t. BDF with
// error control follows cos t in far fewer steps than an explicit method could take.
TEST(CvodeBdf, StiffLinearOdeAndQuadratureMatchTheirClosedForms) {
  const double lambda = -1e5;
  CvodeBdf ode(2, 1,
               [lambda](double t, const double* y, double* yd) {
                 yd[0] = lambda * (y[0] - std::cos(t)) - std::sin(t);
                 yd[1] = y[0];
                 return true;
               },
               1e-7, {1e-10, 1e-10});
  std::vector<double> y = {1.0, 0.0};
  ode.restart(0.0, y.data(), 10.0);
  for (int k = 1; k <= 20; ++k) {
    const double t = 0.1 * k;
    ASSERT_TRUE(ode.advance(t, y.data())) << ode.error();
    EXPECT_NEAR(y[0], std::cos(t), 1e-6) << "t " << t;
    EXPECT_NEAR(y[1], std::sin(t), 2e-5) << "t " << t;  // a global error: the local ones add up
  }
  EXPECT_LT(ode.steps(), 5000);  // explicit Euler would need 1e5 steps just to stay stable
  EXPECT_GT(ode.jac_evals(), 0);
}

// A failing right-hand side is reported, not thrown or looped on forever.
TEST(CvodeBdf, RightHandSideFailureIsAnError) {
  CvodeBdf ode(1, 1,
               [](double t, const double*, double* yd) {
                 yd[0] = 1.0;
                 return t < 0.5;
               },
               1e-6, {1e-8});
  std::vector<double> y = {0.0};
  ode.restart(0.0, y.data(), 2.0);
  EXPECT_FALSE(ode.advance(1.0, y.data()));
  EXPECT_FALSE(ode.error().empty());
}

// The right-hand side reads the ABA's accelerations from its scratch buffer with dt = 0 (Bullet
// 3.24's layout: after getNumDofs() entries, base angular and linear acceleration in the world
// frame, then the joint accelerations). Checked on a floating base with a revolute and a prismatic
// link, turning and loaded, against the velocity change of a step of dt = 1 (v += dt a).
TEST(CvodeBdf, BulletAccelerationsFromScratchMatchAVelocityStep) {
  btMultiBody mb(2, 0.3, btVector3(1e-3, 2e-3, 3e-3), false, false);
  mb.setupRevolute(0, 0.01, btVector3(1e-5, 1e-5, 1e-5), -1, btQuaternion(0.1, 0.2, 0.3, 0.9).normalized(),
                   btVector3(0, 1, 0), btVector3(0.05, 0.02, 0), btVector3(0, 0, -0.02), true);
  mb.setupPrismatic(1, 0.002, btVector3(1e-7, 1e-7, 1e-7), 0, btQuaternion::getIdentity(), btVector3(0, 0, -1),
                    btVector3(0, 0, -0.03), btVector3(0, 0, 0), true);
  mb.finalizeMultiDof();
  mb.setLinearDamping(0);
  mb.setAngularDamping(0);
  mb.setMaxCoordinateVelocity(1e12);
  mb.setWorldToBaseRot(btQuaternion(btVector3(1, 1, 0).normalized(), 0.4));
  mb.setBaseVel(btVector3(0.3, -0.1, 0.2));
  mb.setBaseOmega(btVector3(1.0, -2.0, 0.5));
  mb.setJointPos(0, 0.2);
  mb.setJointVel(0, 3.0);
  mb.setJointPos(1, 0.004);
  mb.setJointVel(1, -0.2);
  const auto load = [&mb] {
    mb.addBaseForce(btVector3(0.1, 0.2, -2.9));
    mb.addBaseTorque(btVector3(0.01, 0, -0.02));
    mb.addLinkForce(1, btVector3(0.5, 0, 1.0));
    mb.addJointTorque(0, 0.003);
    mb.addJointTorque(1, 0.7);
  };
  btAlignedObjectArray<btScalar> r;
  btAlignedObjectArray<btVector3> v;
  btAlignedObjectArray<btMatrix3x3> m;
  const int nv = 6 + mb.getNumDofs();
  std::vector<double> v0(mb.getVelocityVector(), mb.getVelocityVector() + nv);
  load();
  mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, r, v, m, false, false, false);
  std::vector<double> acc(&r[mb.getNumDofs()], &r[mb.getNumDofs()] + nv);
  for (int i = 0; i < nv; ++i) ASSERT_EQ(mb.getVelocityVector()[i], v0[i]);  // dt = 0: velocities untouched
  mb.clearForcesAndTorques();
  load();
  mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(1.0, r, v, m, false, false, false);
  double largest = 0;
  for (int i = 0; i < nv; ++i) {
    EXPECT_NEAR(mb.getVelocityVector()[i] - v0[i], acc[i], 1e-9 * (1 + std::abs(acc[i]))) << "entry " << i;
    largest = std::max(largest, std::abs(acc[i]));
  }
  EXPECT_GT(largest, 1.0);  // the check compares real accelerations, not zeros
}

// The whole model with contacts off, valves shut and the legs at rest on their stops: in free fall
// nothing moves relative to the body, so the base COM follows z0 - g t^2 / 2 (to the error test's
// tolerance: rtol |z| per step, z about 0.7 m here) and the body keeps its orientation.
TEST(CvodeBdf, FreeFallOfTheWholeModelMatchesItsClosedForm) {
  const Scenario s = test::scenario_with(
      {"simulation.integrator=cvode_bdf", "simulation.rtol=1e-9", "simulation.atol=1e-10", "pneumatics.p_max=0",
       "simulation.duration=0.4", "simulation.transient=0.1", "gait.stride_period=0.1", "tether.enabled=false"});
  const Trajectory tr = simulate(compile_model(s), SimOptions{false, /*contacts=*/false});
  ASSERT_EQ(tr.status, "ok");
  ASSERT_GT(tr.samples.size(), 300u);
  const double g = s.environment.gravity, z0 = tr.samples.front().pos[2];
  for (const Sample& smp : tr.samples) {
    EXPECT_NEAR(smp.pos[2], z0 - 0.5 * g * smp.t * smp.t, 1e-6) << "t " << smp.t;
    EXPECT_NEAR(smp.quat[0], 1.0, 1e-9) << "t " << smp.t;
    EXPECT_NEAR(smp.hip_q[0], 0.0, 1e-9) << "t " << smp.t;
    EXPECT_NEAR(smp.piston_x[0], tr.samples.front().piston_x[0], 1e-9) << "t " << smp.t;
    EXPECT_NEAR(smp.vel[0], 0.0, 1e-9) << "t " << smp.t;
    EXPECT_NEAR(smp.vel[2], -g * smp.t, 1e-6) << "t " << smp.t;
  }
  EXPECT_NEAR(tr.samples.back().t, 0.4, 1e-12);
  EXPECT_GT(tr.steps, 0);
  EXPECT_GT(tr.rhs_evals, tr.steps);
}

// A short run of the default design: ok, reruns bit-identical (every sample number, the strobe and
// the metrics), the impulses accumulate, and the speed is close to a fine explicit step's.
TEST(CvodeBdf, RerunsAreBitIdenticalAndTheGaitIsTheExplicitOne) {
  const Scenario s = test::scenario_with({"simulation.integrator=cvode_bdf", "simulation.rtol=1e-4",
                                          "simulation.duration=1.5", "simulation.transient=0.5"});
  const RunResult a = run_scenario(s), b = run_scenario(s);
  ASSERT_EQ(a.metrics.status, "ok") << a.metrics.failure_reason;
  EXPECT_TRUE(test::bit_identical(a.trajectory.samples, b.trajectory.samples));
  EXPECT_TRUE(test::bit_identical(a.trajectory.strobe, b.trajectory.strobe));
  EXPECT_EQ(a.metrics.speed, b.metrics.speed);
  EXPECT_EQ(a.trajectory.steps, b.trajectory.steps);
  ASSERT_EQ(a.trajectory.samples.size(), 1501u);
  EXPECT_EQ(a.trajectory.strobe.size(), static_cast<std::size_t>(std::floor(1.5 / s.gait.stride_period)) + 1);
  const Sample& last = a.trajectory.samples.back();
  EXPECT_NE(last.grf_cum_x[0], 0.0);
  EXPECT_GT(last.grf_cum_prop[4], 0.0);
  EXPECT_LT(last.grf_cum_brake[0], 0.0);
  const RunResult ref = run_scenario(
      test::scenario_with({"simulation.dt=2.5e-5", "simulation.duration=1.5", "simulation.transient=0.5"}));
  ASSERT_EQ(ref.metrics.status, "ok");
  EXPECT_NEAR(a.metrics.speed / ref.metrics.speed, 1.0, 0.03);
}

TEST(CvodeBdf, InputChecks) {
  const auto set = [](std::initializer_list<std::string> sets) { return error_of([&] { test::scenario_with(sets); }); };
  EXPECT_THAT(set({"simulation.integrator=cvode_bdf", "contact.friction.law=stick_slip"}),
              HasSubstr("contact.friction.law"));
  EXPECT_THAT(set({"simulation.integrator=cvode_bdf", "simulation.stability=true"}), HasSubstr("simulation.stability"));
  EXPECT_THAT(set({"simulation.rtol=0"}), HasSubstr("simulation.rtol"));
  EXPECT_THAT(set({"simulation.rtol=0.5"}), HasSubstr("simulation.rtol"));
  EXPECT_THAT(set({"simulation.atol=-1"}), HasSubstr("simulation.atol"));
  EXPECT_THAT(set({"simulation.atol=1"}), HasSubstr("simulation.atol"));
  // No explicit stability limit applies to BDF: a dt the explicit step refuses is accepted.
  EXPECT_THAT(set({"simulation.dt=5e-4"}), HasSubstr("simulation.dt"));
  EXPECT_EQ(set({"simulation.integrator=cvode_bdf", "simulation.dt=5e-4"}), "(no error)");
  EXPECT_TRUE(step_limits(test::scenario_with({"simulation.integrator=cvode_bdf"})).empty());
  // The fixed-step stepping (stroboscopic map, disturbance trials) refuses it plainly.
  RobotSim rs(test::model_with({"simulation.integrator=cvode_bdf"}));
  EXPECT_THAT(error_of([&] { rs.step(); }), HasSubstr("simulation.integrator"));
}

}  // namespace
}  // namespace sprawl
