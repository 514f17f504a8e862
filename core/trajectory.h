// Trajectory: what one run records, the input of every metric (core/metrics.h).
//
// Frames: world x forward (the initial heading), y left, z up. Legs are indexed
//   0 L1 (front left), 1 R1 (front right), 2 L2, 3 R2, 4 L3, 5 R3 (rear right);
//   pair(i) = i / 2 (0 front, 1 middle, 2 rear), side(i) = +1 left for even i, -1 right for odd i.
// Tripod A = {L1, R2, L3} = {0, 3, 4}; tripod B = {R1, L2, R3} = {1, 2, 5}.
// Contact spheres: 0..5 the feet (same index as the leg), 6..9 the body's lower corners
//   6 front-left, 7 front-right, 8 rear-left, 9 rear-right.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace sprawl {

constexpr int kLegs = 6;
constexpr int kCorners = 4;
constexpr int kSpheres = kLegs + kCorners;
// Contact spheres 0-5 are the feet (leg order), 6-9 the body corners (core/robot_model.h).
constexpr int kFrontCorners[2] = {6, 7};
constexpr int kRearCorners[2] = {8, 9};

inline int leg_pair(int leg) { return leg / 2; }
inline int leg_side(int leg) { return (leg % 2 == 0) ? +1 : -1; }
inline int leg_tripod(int leg) { return (leg == 0 || leg == 3 || leg == 4) ? 0 : 1; }

using Vec3 = std::array<double, 3>;

// The state and forces at one instant.
struct Sample {
  double t = 0;                                // [s]
  Vec3 pos{};                                  // body (base, incl. battery) COM, world [m]
  std::array<double, 4> quat{1, 0, 0, 0};      // body->world rotation (w, x, y, z)
  Vec3 vel{};                                  // body COM velocity, world [m/s]
  Vec3 omega{};                                // body angular velocity, world [rad/s]
  double roll = 0, pitch = 0, yaw = 0;         // [rad]; pitch > 0 nose up; yaw about world z
  std::array<double, kLegs> hip_q{};           // hip flexure deflection [rad], > 0 foot swings backward
  std::array<double, kLegs> hip_qd{};          // [rad/s]
  std::array<double, kLegs> piston_x{};        // piston extension from retracted [m]
  std::array<double, kLegs> piston_xd{};       // [m/s]
  std::array<double, kLegs> pressure{};        // piston gauge pressure [Pa]
  std::array<int, kLegs> valve{};              // 1 = valve open (pressurising), 0 = venting
  std::array<Vec3, kSpheres> contact_force{};  // total ground force on the robot at that sphere, world [N]
  std::array<Vec3, kSpheres> contact_point{};  // contact point on the ground, world [m] (0 if none)
  std::array<double, kSpheres> penetration{};  // [m], 0 if not in contact
  // Ground-reaction accumulators over every integration step (core/metrics.h, "Ground reaction
  // forces"), filled by simulate() when Trajectory::grf_per_step is set. With the step's forces
  // held over [t_n, t_n + dt) (semi-implicit Euler, docs/timestep.md), the impulse a foot applied
  // from t = 0 to this sample is sum over steps t_n < t of F_n * dt. fx is the fore-aft force
  // F_x cos(yaw) + F_y sin(yaw) at that step [N].
  std::array<double, kLegs> grf_cum_x{};      // sum fx * dt [N*s]
  std::array<double, kLegs> grf_cum_prop{};   // sum max(fx, 0) * dt [N*s]
  std::array<double, kLegs> grf_cum_brake{};  // sum min(fx, 0) * dt [N*s]
  std::array<double, kLegs> grf_cum_swing{};  // sum fx * dt over the steps whose valve is 0 [N*s]
  std::array<double, kLegs> grf_peak_z{};     // max foot F_z over the steps from the last stride
                                              // start (strobe) up to, not including, this sample [N]
  double front_corner_cum_z = 0;              // sum (|F_z| of sphere 6 + |F_z| of sphere 7) * dt: the front body
                                              // corners' normal impulse from t = 0 (the nose-dive test) [N*s]
  double heading_cum_cos = 0;                 // sum cos(yaw_n) * dt since RobotSim's construction or last set_state,
                                              // yaw_n the step's Sample::yaw at t_n [s]
  double heading_cum_sin = 0;                 // sum sin(yaw_n) * dt [s]: with heading_cum_cos, the stride's
                                              // mean heading (core/metrics.h accumulated_heading)
};

struct Trajectory {
  double dt = 0;                // integration step [s]
  double stride_period = 0;     // valve clock period [s]; tripod A opens at t = k * stride_period
  double duty = 0.5;            // valve on-fraction [-]
  double body_weight = 0;       // total robot weight m*g [N], to normalise forces
  std::vector<Sample> samples;  // at the record rate, t increasing, first at t = 0
  std::vector<Sample> strobe;   // one sample at each stride start t = k * stride_period, k = 0, 1, ...
  std::string status = "ok";    // "ok", or why the run ended early: "flip", "nonfinite", "timeout",
                                // "integrator_failure" (cvode_bdf gave up)
  double end_time = 0;          // time the run ended [s]
  long steps = 0;               // integration steps taken
  long rhs_evals = 0;           // right-hand sides evaluated (cvode_bdf), 0 otherwise
  long jac_evals = 0;           // Jacobians (cvode_bdf; each costs one right-hand side per coupled state)
  long linear_setups = 0;       // factorizations of the Newton matrix (cvode_bdf)
  bool grf_per_step = false;    // the samples' grf_*, front_corner_cum_z and heading_cum_* accumulators
                                // hold every step's forces and heading; if not (measured or synthetic
                                // data), the GRF and body-contact impulses and the stride's mean
                                // heading integrate the recorded samples
};

}  // namespace sprawl
