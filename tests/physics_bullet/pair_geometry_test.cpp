// Per-pair geometry (hips.<pair>_z_offset, legs.<pair>.length_offset, legs.<pair>.splay_offset_deg;
// docs/model.md, "Per-pair geometry"): a pair's value is the common one plus its offset, and every
// part of the model (the compiled legs, Bullet's links, the initial placement, the step limit)
// uses the pair's value. Offsets of 0 leave every design as it was before they existed.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "core/robot_model.h"
#include "physics_bullet/robot_sim.h"
#include "physics_bullet/run.h"
#include "test_util.h"

namespace sprawl {
namespace {

using test::model_with;

// The tubing-drag design's speed (data/designs/sprawlita_tubing_drag.json, then the default design
// sprawlita.json, which has no per-pair offsets), recorded with the build before per-pair geometry
// existed (commit 0f9609b): offsets left at 0 must leave it unchanged. Recorded there as
// 0.5080703672354647 m/s with the unsigned speed (the per-stride horizontal displacement); since
// speed is the displacement along the heading (2026-12-24, core/metrics.h) the same run reads
// 0.50807022347196829 (its sideways drift, 1.4e-7 m/s, no longer counts).
TEST(PairGeometry, DesignWithoutOffsetsRunsAsBeforeTheOffsetsExisted) {
  const Scenario s = load_scenario(std::string(SPRAWL_SOURCE_DIR) + "/data/designs/sprawlita_tubing_drag.json");
  const RunResult r = run_scenario(s);
  std::printf("[ measured ] tubing-drag design speed %.17g m/s\n", r.metrics.speed);
  EXPECT_NEAR(r.metrics.speed, 0.50807022347196829, 1e-12);
  EXPECT_TRUE(r.metrics.period1);
}

// Common value + offset, in numbers whose sums are exact, against the common value alone: the
// runs must be bit-identical, which fails if any part of the model still read the common
// legs.splay_deg or hips.z for a pair. (Lengths cannot be compared this way: legs.inertia is the
// whole leg's at legs.length, so a common length and offsets is a different leg from the same
// length as the common value; BulletFeetSitAtThePairLength checks the lengths.)
TEST(PairGeometry, OffsetsOnEveryPairEqualTheCommonValueBitForBit) {
  const std::initializer_list<std::string> run = {"simulation.duration=0.5", "simulation.transient=0"};
  const RobotModel common = model_with({"legs.splay_deg=20", "hips.z=0.00390625"}, test::scenario_with(run));
  const RobotModel pairs =
      model_with({"legs.splay_deg=16", "legs.front.splay_offset_deg=4", "legs.middle.splay_offset_deg=4",
                  "legs.rear.splay_offset_deg=4", "hips.front_z_offset=0.00390625", "hips.middle_z_offset=0.00390625",
                  "hips.rear_z_offset=0.00390625"},
                 test::scenario_with(run));
  const Trajectory a = simulate(common), b = simulate(pairs);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  EXPECT_TRUE(test::bit_identical(a.samples, b.samples));
  // The comparison can fail: one pair's offset alone changes the run.
  const Trajectory c = simulate(model_with({"legs.splay_deg=20", "hips.z=0.00390625", "legs.front.length_offset=0.001"},
                                           test::scenario_with(run)));
  EXPECT_FALSE(test::bit_identical(a.samples, c.samples));
}

// A front length offset moves the front feet by the offset along the leg and nothing else; a hip
// height offset moves that pair's hips by the offset in the body frame.
TEST(PairGeometry, OffsetsMoveTheirPairsFeetAndHips) {
  const RobotModel base = model_with({});
  const RobotModel longer = model_with({"legs.front.length_offset=0.006"});
  const RobotModel raised = model_with({"legs.geometry=angles", "hips.rear_z_offset=0.005"});
  const RobotModel level = model_with({"legs.geometry=angles"});
  for (int i = 0; i < kLegs; ++i) {
    const LegModel &a = base.legs[i], &b = longer.legs[i];
    const Eigen::Vector3d foot_a = a.hip + a.length * a.dir, foot_b = b.hip + b.length * b.dir;
    const double moved = leg_pair(i) == 0 ? 0.006 : 0.0;
    EXPECT_NEAR((foot_b - foot_a).dot(a.dir), moved, 1e-15) << "leg " << i;
    EXPECT_NEAR((foot_b - foot_a - moved * a.dir).norm(), 0.0, 1e-15) << "leg " << i;
    EXPECT_EQ(b.dir, a.dir) << "leg " << i;
    const Eigen::Vector3d dh = raised.legs[i].hip - level.legs[i].hip;
    EXPECT_NEAR(dh.z(), leg_pair(i) == 2 ? 0.005 : 0.0, 1e-15) << "leg " << i;
    EXPECT_EQ(dh.x(), 0.0);
    EXPECT_EQ(dh.y(), 0.0);
    EXPECT_EQ(raised.legs[i].dir, level.legs[i].dir) << "geometry angles: the hip height leaves the angle";
  }
  // The rod and foot moved out: the robot's COM moves forward-down with the front feet.
  EXPECT_LT(longer.robot_com.z(), base.robot_com.z());
}

// Bullet's foot spheres sit at each pair's own length: in a settled stance on the ground, every
// contact's depth (Bullet's sphere/plane test) matches the foot centre computed from the model at
// the pair's length (a sphere at the common length would be millimetres off).
TEST(PairGeometry, BulletFeetSitAtThePairLength) {
  const RobotModel m =
      model_with({"pneumatics.p_max=0", "hip.stiffness=5", "contact.friction.law=stick_slip", "simulation.duration=1.0",
                  "simulation.transient=0", "legs.geometry=angles", "legs.angles.front_deg=0",
                  "legs.angles.middle_deg=0", "legs.angles.rear_deg=0", "legs.front.length_offset=0.004",
                  "hips.rear_z_offset=0.003", "legs.middle.splay_offset_deg=-8"});
  const Trajectory tr = simulate(m);
  ASSERT_EQ(tr.status, "ok");
  const Sample& s = tr.samples.back();
  const Eigen::Quaterniond R(s.quat[0], s.quat[1], s.quat[2], s.quat[3]);
  int feet = 0;
  for (int k = 0; k < kLegs; ++k) {
    if (s.penetration[k] <= 0) continue;
    ++feet;
    const LegModel& L = m.legs[k];
    const Eigen::Vector3d body = L.hip + Eigen::AngleAxisd(s.hip_q[k], L.axis) * (L.dir * (L.length + s.piston_x[k]));
    const Eigen::Vector3d world = Eigen::Vector3d(s.pos[0], s.pos[1], s.pos[2]) + R * (body - m.base_com);
    EXPECT_NEAR(s.penetration[k], m.scenario.contact.foot_radius - world.z(), 1e-9) << "foot " << k;
  }
  EXPECT_GE(feet, 3);
  // The longer front legs carry the front of the body (at the common length the robot sits back on
  // its middle and rear feet, front feet in the air).
  EXPECT_GT(s.penetration[0], 0.0);
  EXPECT_GT(s.penetration[1], 0.0);
}

}  // namespace
}  // namespace sprawl
