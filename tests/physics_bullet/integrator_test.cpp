// simulation.integrator = "linearly_implicit" (docs/timestep.md, "Integrators"): deterministic, and
// the explicit reference stays the default.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/robot_model.h"
#include "core/stability_limits.h"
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

// "linearly_implicit_pistons": only the six piston rows are implicit. The dt check drops the hard
// stop's limit and keeps the contact's; reruns are bit-identical; on the shipped Sprawlita at
// 2e-4 s it is as close to the 2.5e-5 s explicit speed as the explicit 2e-4 step or closer
// (measured over 4 s: 0.5065 against the reference's 0.5065, explicit 0.5081 m/s).
TEST(Integrator, PistonsOnlyKeepsContactLimitsAndIsDeterministic) {
  const auto names = [](const Scenario& s) {
    std::vector<std::string> out;
    for (const StepLimit& l : step_limits(s)) out.push_back(l.mode);
    return out;
  };
  const Scenario e = test::scenario_with({"simulation.dt=2e-4"});
  const Scenario p = test::scenario_with({"simulation.dt=2e-4", "simulation.integrator=linearly_implicit_pistons"});
  const auto ne = names(e), np = names(p);
  const auto has = [](const std::vector<std::string>& v, const char* what) {
    for (const auto& n : v)
      if (n.find(what) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(has(ne, "hard stop"));
  EXPECT_FALSE(has(np, "hard stop"));
  EXPECT_TRUE(has(np, "foot contact normal"));
  EXPECT_EQ(np.size() + 1, ne.size());

  const Scenario run = test::scenario_with({"simulation.dt=2e-4", "simulation.integrator=linearly_implicit_pistons",
                                            "simulation.duration=2.0", "simulation.transient=1.0"});
  const RunResult a = run_scenario(run), b = run_scenario(run);
  ASSERT_EQ(a.metrics.status, "ok");
  EXPECT_EQ(a.metrics.speed, b.metrics.speed);
  const RunResult x =
      run_scenario(test::scenario_with({"simulation.dt=2e-4", "simulation.duration=2.0", "simulation.transient=1.0"}));
  const RunResult ref = run_scenario(
      test::scenario_with({"simulation.dt=2.5e-5", "simulation.duration=2.0", "simulation.transient=1.0"}));
  std::printf("speed: pistons implicit %.4f, explicit %.4f, reference %.4f m/s\n", a.metrics.speed, x.metrics.speed,
              ref.metrics.speed);
  EXPECT_NE(a.metrics.speed, x.metrics.speed) << "the piston rows change the step";
  EXPECT_LE(std::abs(a.metrics.speed - ref.metrics.speed), std::abs(x.metrics.speed - ref.metrics.speed) + 1e-4);
}

}  // namespace
}  // namespace sprawl
