// The stroboscopic return map of the clock-driven gait: the state at one stride start mapped to
// the state one stride period later (the valves are periodic in time, so this is the Poincare
// map of the periodic orbit). Its Jacobian's eigenvalues are the gait's Floquet multipliers.
//
// Reduced coordinates leave out the neutral directions (forward and lateral position, heading):
//   z, roll, pitch (Z-Y-X angles about the current heading) [m, rad, rad];
//   body COM velocity in the heading frame (forward, lateral, vertical) [m/s];
//   angular velocity in the body frame [rad/s];
//   joint positions (6 hips [rad], 6 rods [m]) and velocities; 6 pressures [Pa];
//   the tether's filtered velocity in the heading frame [m/s].
// 41 components. A point is expanded at the reference state's x, y and heading.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/robot_model.h"
#include "physics_bullet/robot_sim.h"

namespace sprawl {

constexpr int kReducedDim = 41;

Eigen::VectorXd reduce_state(const SimState& st);
SimState expand_state(const Eigen::VectorXd& r, const SimState& reference);
std::vector<std::string> reduced_names();
// Finite-difference steps per component, about 1 % of each quantity's range over a stride
// (0.1 mm, 1 mrad, 1 mm/s, 0.01 rad/s, 10 um for rods, 100 Pa): large against the
// quantisation of contact events on the step grid, small against the orbit (stride_map.cpp).
Eigen::VectorXd reduced_steps();

class StrideMap {
 public:
  // Throws InputError if the stride period is not a whole number of steps (the map must start
  // every stride at the same valve phase).
  explicit StrideMap(const RobotModel& model);
  long steps_per_stride() const { return steps_; }
  // Runs `strides` strides from the design's initial state; returns the state at the last stride start.
  SimState settle(int strides) const;
  // One stride from `start` (any stride-start state).
  SimState advance(const SimState& start) const;
  // The map in reduced coordinates around `reference` (a stride-start state).
  Eigen::VectorXd operator()(const Eigen::VectorXd& r, const SimState& reference) const;

 private:
  RobotModel model_;
  long steps_ = 0;
};

}  // namespace sprawl
