// Determinism: a run is a pure function of its scenario. The same scenario simulated twice gives a
// bit-identical trajectory (every double of every sample and strobe sample compared with memcmp);
// simulation.seed only matters through simulation.perturbation (the initial forward velocity).
#include <gtest/gtest.h>

#include <cstdio>

#include "physics_bullet/robot_sim.h"
#include "test_util.h"

namespace sprawl {
namespace {

using test::bit_identical;

Trajectory run(std::initializer_list<std::string> sets) {
  // Default design, short run (0.5 s: four strides of the open-loop gait), pinned dt.
  return simulate(test::model_with(sets, test::scenario_with({"simulation.duration=0.5", "simulation.transient=0"})));
}

TEST(Determinism, SameScenarioGivesBitIdenticalTrajectory) {
  const Trajectory a = run({}), b = run({});
  ASSERT_EQ(a.status, "ok");
  ASSERT_GT(a.samples.size(), 400u);
  EXPECT_TRUE(bit_identical(a.samples, b.samples));
  EXPECT_TRUE(bit_identical(a.strobe, b.strobe));
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.end_time, b.end_time);
  // The default run is not trivial: the robot moves and its feet touch.
  EXPECT_GT(std::abs(a.samples.back().pos[0] - a.samples.front().pos[0]), 1e-3);
}

TEST(Determinism, SeedChangesTheRunOnlyThroughThePerturbation) {
  const Trajectory s1 = run({"simulation.perturbation=0.01", "simulation.seed=1"});
  const Trajectory s1_again = run({"simulation.perturbation=0.01", "simulation.seed=1"});
  const Trajectory s2 = run({"simulation.perturbation=0.01", "simulation.seed=2"});
  EXPECT_TRUE(bit_identical(s1.samples, s1_again.samples));
  EXPECT_FALSE(bit_identical(s1.samples, s2.samples));
  std::printf("[ measured ] perturbed initial forward velocity: seed 1 %.6g m/s, seed 2 %.6g m/s\n",
              s1.samples.front().vel[0], s2.samples.front().vel[0]);
  EXPECT_NE(s1.samples.front().vel[0], s2.samples.front().vel[0]);
  // Without a perturbation the seed is inert.
  EXPECT_TRUE(bit_identical(run({"simulation.seed=1"}).samples, run({"simulation.seed=2"}).samples));
}

}  // namespace
}  // namespace sprawl
