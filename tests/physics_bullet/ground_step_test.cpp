// A step in the ground (environment.ground.step_*): the robot runs over it, and its body ends
// up higher (or lower) by the step's height.
#include <gtest/gtest.h>

#include "core/error.h"
#include "physics_bullet/robot_sim.h"
#include "tests/physics_bullet/test_util.h"

namespace sprawl {
namespace {

// Mean body height over the samples whose time lies in [t0, t1].
double mean_z(const Trajectory& tr, double t0, double t1) {
  double sum = 0;
  int n = 0;
  for (const Sample& s : tr.samples)
    if (s.t >= t0 && s.t <= t1) {
      sum += s.pos[2];
      ++n;
    }
  return sum / n;
}

TEST(GroundStep, BodyClimbsAndDescendsByTheStepHeight) {
  for (double h : {0.008, -0.008}) {
    const Trajectory flat = simulate(test::model_with({"simulation.duration=3"}));
    const Trajectory step = simulate(test::model_with({"simulation.duration=3", "environment.ground.step_x=0.3",
                                                       "environment.ground.step_height=" + std::to_string(h)}));
    ASSERT_EQ(step.status, "ok");
    ASSERT_GT(step.samples.back().pos[0], 0.6) << "the robot did not get past the step";
    // Before the step both runs are the same run; after it, the step's height separates them.
    EXPECT_NEAR(mean_z(step, 0.3, 0.5) - mean_z(flat, 0.3, 0.5), 0.0, 1e-9);
    EXPECT_NEAR(mean_z(step, 2.2, 3.0) - mean_z(flat, 2.2, 3.0), h, 0.3 * std::abs(h)) << "step " << h;
  }
}

TEST(GroundStep, StepMustBeAheadOfTheStartOnFlatGround) {
  EXPECT_THROW(test::model_with({"environment.ground.step_x=0.05", "environment.ground.step_height=0.01"}), InputError);
  EXPECT_THROW(test::model_with({"environment.ground.step_x=0.5", "environment.ground.step_height=0.01",
                                 "environment.ground.incline_deg=5"}),
               InputError);
}

}  // namespace
}  // namespace sprawl
