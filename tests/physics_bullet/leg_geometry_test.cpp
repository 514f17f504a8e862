// Leg geometry "intersection" (paper, "Leg Orientation", Figs. 7-8): the legs' lines of action,
// projected into the sagittal (x-z) plane, all pass through the common point
// (legs.intersection.x, legs.intersection.z) of the body frame. For a leg with hip h and unit direction
// d, the distance of P from the projected line is |(P - h) x d|_y / |d_xz| = 0.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/robot_model.h"
#include "test_util.h"

namespace sprawl {
namespace {

TEST(LegGeometry, IntersectionLinesOfActionMeetAtTheCommonPoint) {
  struct Case {
    double x, z, splay, hips_z, front_dz = 0, rear_dz = 0;  // per-pair hip heights (hips.<pair>_z_offset)
  };
  double worst = 0;
  for (const Case c :
       {Case{0.04, 0.10, 20, 0.0}, Case{-0.03, 0.05, 0, 0.0}, Case{0.12, 0.30, 45, 0.004}, Case{0.0, 0.02, 70, -0.003},
        Case{0.088, 0.181, 14, 0.0, 0.006, 0.002}, Case{0.04, 0.10, 20, 0.01, -0.004, 0.0}}) {
    const RobotModel m =
        test::model_with({"legs.geometry=intersection", "legs.intersection.x=" + std::to_string(c.x),
                          "legs.intersection.z=" + std::to_string(c.z), "legs.splay_deg=" + std::to_string(c.splay),
                          "hips.z=" + std::to_string(c.hips_z), "hips.front_z_offset=" + std::to_string(c.front_dz),
                          "hips.rear_z_offset=" + std::to_string(c.rear_dz)});
    const double Px = m.scenario.legs.intersection.x, Pz = m.scenario.legs.intersection.z;
    for (int i = 0; i < kLegs; ++i) {
      const LegModel& L = m.legs[i];
      const double dx = L.dir.x(), dz = L.dir.z();
      const double dist = ((Px - L.hip.x()) * dz - (Pz - L.hip.z()) * dx) / std::hypot(dx, dz);
      worst = std::max(worst, std::abs(dist));
      EXPECT_NEAR(dist, 0.0, 1e-12) << "leg " << i << " intersection (" << Px << ", " << Pz << ")";
      EXPECT_NEAR(L.dir.norm(), 1.0, 1e-15);
      EXPECT_LT(L.dir.z(), 0.0) << "leg " << i << " does not point down";
      // P lies above the hip on the line's upward extension (the foot is on the other side).
      EXPECT_LT((Px - L.hip.x()) * dx + (Pz - L.hip.z()) * dz, 0.0) << "leg " << i;
      // Splay: the lateral component is side * sin(splay), outward.
      EXPECT_NEAR(L.dir.y(), leg_side(i) * std::sin(c.splay * test::kDegToRad), 1e-15) << "leg " << i;
    }
  }
  std::printf("[ measured ] worst distance of the common point from a projected line of action: %.2e m\n", worst);
}

}  // namespace
}  // namespace sprawl
