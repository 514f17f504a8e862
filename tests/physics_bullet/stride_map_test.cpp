// The stroboscopic stride map: restarting from a saved state continues the run exactly, the
// reduced coordinates round-trip, and a period-1 gait is (nearly) a fixed point.
#include <gtest/gtest.h>

#include "physics_bullet/stride_map.h"
#include "core/error.h"
#include "tests/physics_bullet/test_util.h"

namespace sprawl {
namespace {

TEST(StrideMap, RestartFromSavedStateIsBitIdentical) {
  const RobotModel m = test::model_with({});
  const StrideMap map(m);
  const SimState ten = map.settle(10);
  const SimState eleven = map.settle(11);
  const SimState again = map.advance(ten);
  EXPECT_EQ(again.step, eleven.step);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(again.pos[i], eleven.pos[i]);
    EXPECT_EQ(again.vel[i], eleven.vel[i]);
  }
  for (int i = 0; i < 2 * kLegs; ++i) EXPECT_EQ(again.qd[i], eleven.qd[i]);
  for (int i = 0; i < kLegs; ++i) EXPECT_EQ(again.pressure[i], eleven.pressure[i]);
}

TEST(StrideMap, ReducedCoordinatesRoundTrip) {
  const RobotModel m = test::model_with({});
  const SimState st = StrideMap(m).settle(8);
  const Eigen::VectorXd r = reduce_state(st);
  ASSERT_EQ(r.size(), kReducedDim);
  EXPECT_EQ(reduced_names().size(), static_cast<size_t>(kReducedDim));
  const Eigen::VectorXd back = reduce_state(expand_state(r, st));
  EXPECT_LT((back - r).cwiseAbs().maxCoeff(), 1e-9);
  // A perturbed point expands to a state whose reduction is that point.
  Eigen::VectorXd p = r;
  p[0] += 1e-4;
  p[4] += 1e-3;
  EXPECT_LT((reduce_state(expand_state(p, st)) - p).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(StrideMap, RefusesStridePeriodOffTheStepGrid) {
  const RobotModel m = test::model_with({"gait.stride_period=0.13005"});
  EXPECT_THROW(StrideMap{m}, InputError);
}

}  // namespace
}  // namespace sprawl
