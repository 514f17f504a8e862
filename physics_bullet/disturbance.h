// Disturbance rejection: how a gait copes with seeded knocks. From a stride-start state of the
// settled gait, each trial applies one disturbance and runs on for `strides_after` strides:
//   push_forward / push_back / push_left / push_right: the body's velocity changes by
//       +-push_speed [m/s] along the heading or across it (a shove);
//   push_down: the body's vertical velocity changes by -push_speed (a drop);
//   step_up / step_down: a step of +-step_height [m] in the ground across the path, 0.12 m ahead
//       of the body COM (just ahead of the front feet);
//   state: every reduced state component (physics_bullet/stride_map.h) perturbed by a seeded
//       N(0, 1) times `state_scale` times 10 finite-difference steps (about 1 mm, 0.6 deg,
//       1 cm/s, 0.1 rad/s, 0.1 mm, 1 kPa);
// cycled in that order over the trials, with random signs and magnitudes U(0.5, 1) x nominal
// drawn from the seed. A trial survives when the run neither flips nor goes non-finite and, over
// the second half of its strides, no front body corner hits the ground harder than the metrics'
// nose-dive threshold and the mean speed neither runs backward (<= -stall_speed) nor stalls
// (|speed| < stall_speed): the run summary's criteria (core/metrics.h "Status"). The undisturbed
// reference run gets the same status. A trial has recovered at the first stride after which every
// stride's speed stays within `recovery_tol` x |undisturbed mean stride speed| of that speed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/robot_model.h"
#include "physics_bullet/robot_sim.h"

namespace sprawl {

struct DisturbanceOptions {
  int trials = 6;
  std::uint64_t seed = 1;
  double push_speed = 0.15;    // [m/s]
  double state_scale = 1.0;    // [-]
  double step_height = 0.005;  // [m], about a tenth of the hip height
  int settle_strides = 15;     // strides run before the first disturbance
  int strides_after = 12;      // strides run after it
  double recovery_tol = 0.05;  // [-] relative to |undisturbed mean stride speed|
};

struct DisturbanceTrial {
  std::string kind;
  double magnitude = 0;  // [m/s] for pushes, [-] scale for state, [m] for steps
  bool survived = false;
  std::string status;         // "ok" or the failure ("flip", "nonfinite", "nose_dive", "backward", "stall")
  int recovery_strides = -1;  // strides after the disturbance until recovered; -1: never
};

struct DisturbanceResult {
  int trials = 0, survived = 0, recovered = 0;
  double survived_fraction = 0;      // [-]
  double mean_recovery_strides = 0;  // over recovered trials; NaN if none
  double reference_speed = 0;        // undisturbed mean stride speed [m/s]
  std::string reference_status;      // the undisturbed continuation's status, as a trial's ("ok" or
                                     // "flip", "nonfinite", "nose_dive", "backward", "stall")
  std::vector<DisturbanceTrial> detail;
};

DisturbanceResult disturbance_rejection(const RobotModel& model, const DisturbanceOptions& options);

}  // namespace sprawl
