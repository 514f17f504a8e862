// simulation.integrator = "linearly_implicit" (docs/timestep.md, "Integrators"): deterministic, and
// the explicit reference stays the default.
#include <gtest/gtest.h>

#include <cstring>

#include "core/robot_model.h"
#include "physics_bullet/robot_sim.h"
#include "physics_bullet/run.h"
#include "test_util.h"

namespace sprawl {
namespace {

TEST(Integrator, ExplicitIsTheDefault) { EXPECT_EQ(Scenario{}.simulation.integrator, "explicit"); }

TEST(Integrator, LinearlyImplicitRerunsAreBitIdentical) {
  const Scenario s = test::scenario_with({"simulation.integrator=linearly_implicit", "simulation.dt=2e-4",
                                          "simulation.duration=1.5", "simulation.transient=0.5"});
  const RunResult a = run_scenario(s), b = run_scenario(s);
  ASSERT_EQ(a.trajectory.samples.size(), b.trajectory.samples.size());
  ASSERT_GT(a.trajectory.samples.size(), 1000u);
  for (std::size_t i = 0; i < a.trajectory.samples.size(); ++i) {
    const Sample &x = a.trajectory.samples[i], &y = b.trajectory.samples[i];
    ASSERT_EQ(std::memcmp(x.pos.data(), y.pos.data(), sizeof x.pos), 0) << "sample " << i;
    ASSERT_EQ(std::memcmp(x.piston_x.data(), y.piston_x.data(), sizeof x.piston_x), 0) << "sample " << i;
    ASSERT_EQ(std::memcmp(x.contact_force.data(), y.contact_force.data(), sizeof x.contact_force), 0) << "sample " << i;
  }
  EXPECT_EQ(a.metrics.speed, b.metrics.speed);
}

// The unactuated leg with the body fixed and no contact (paper Fig. 2b): only the piston rows are
// implicit (the rod rests on its retracted stop), and the soft hip swing after a 0.2 rad release
// matches the explicit step's.
TEST(Integrator, SoftHipModeMatchesExplicit) {
  const Scenario e = test::scenario_with({"simulation.dt=1e-4"});
  const Scenario i = test::scenario_with({"simulation.dt=1e-4", "simulation.integrator=linearly_implicit"});
  const StepResponseRun a = leg_step_response(compile_model(e), 0, 0.2, 0.3, 1e-3);
  const StepResponseRun b = leg_step_response(compile_model(i), 0, 0.2, 0.3, 1e-3);
  ASSERT_EQ(a.q.size(), b.q.size());
  for (std::size_t k = 0; k < a.q.size(); ++k) EXPECT_NEAR(a.q[k], b.q[k], 2e-3) << "t " << a.t[k];
}

}  // namespace
}  // namespace sprawl
