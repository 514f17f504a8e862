// The robot as a Bullet btMultiBody (double precision), stepped without a dynamics world:
// our own penalty contact law (core/laws.h) acts on contacts found by Bullet's collision
// detection (a btCollisionWorld holding the ground shape and the ten contact spheres).
//
// Topology: base = body box (+ battery); links 0..5 = hip links (revolute about the hip bending
// axis, leg i as in core/trajectory.h); links 6..11 = piston rods (prismatic along the leg,
// parent = hip link i), each carrying a foot sphere at its COM. 12 links, 18 DOF. With the
// lateral hip flexure extension, a light carrier link per hip adds the lateral bending joint.
//
// One step of dt: valve clock and pressures (eq. 2, exact), kinematics, collision detection,
// contact/friction/tether/joint forces, then Bullet's articulated-body algorithm and
// semi-implicit Euler position update. Bullet's link damping, velocity clamp and sleeping are off.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/laws.h"
#include "core/robot_model.h"
#include "core/trajectory.h"

namespace sprawl {

// The complete dynamic state at a step boundary: everything the next step depends on.
struct SimState {
  long step = 0;                                        // time = step * dt
  Vec3 pos{};                                           // base COM, world [m]
  std::array<double, 4> quat{1, 0, 0, 0};               // body->world (w, x, y, z)
  Vec3 vel{}, omega{};                                  // world [m/s], [rad/s]
  std::array<double, 2 * kLegs> q{}, qd{};              // joints: hips 0..5 [rad], rods 6..11 [m]
  std::array<double, kLegs> pressure{};                 // [Pa]
  double tether_vx = 0, tether_vy = 0;                  // filtered velocity [m/s]
  double ext_tether_vx = 0, ext_tether_vy = 0;          // extensions.tether_drag's filter [m/s]
  std::array<double, kLegs> lateral_q{}, lateral_qd{};  // extensions.lateral_hip_flexure [rad], [rad/s]
  std::array<StickSlipState, kSpheres> stick{};         // stick-slip anchors (history of that law)
};

struct SimOptions {
  bool fixed_base = false;  // hold the body still (the leg step response, paper Fig. 2b)
  bool contacts = true;     // ground contact on the feet and body corners
};

// The Bullet settings that would corrupt this model if left at their defaults, as the
// simulator has set them (tests read them back from the btMultiBody itself).
struct BulletSettings {
  double linear_damping;
  double angular_damping;
  double max_coordinate_velocity;
  bool can_sleep;
};

class RobotSim;
// A whole run: simulate for scenario.simulation.duration (or until a flip / non-finite state),
// recording samples at simulation.record_rate and one strobe sample per stride start.
Trajectory simulate(const RobotModel& model, const SimOptions& options = {});

class RobotSim {
 public:
  explicit RobotSim(const RobotModel& model, const SimOptions& options = {});
  ~RobotSim();
  RobotSim(const RobotSim&) = delete;
  RobotSim& operator=(const RobotSim&) = delete;

  void step();          // advance by one dt
  double time() const;  // [s]
  long steps() const;
  Sample sample() const;  // the current state; valve, contact forces and penetration are those
                          // of the last force evaluation (at time() - dt after step()); its
                          // heading_cum_* sum every step's heading since construction or the
                          // last set_state (the other accumulators are simulate()'s)
  bool finite() const;    // every generalized position and velocity is finite

  // Kinetic + potential energy [J]: gravity, hip and piston springs, hard stops, contact springs.
  // Conserved when every damper, actuator, friction and the tether are off.
  double energy() const;

  SimState state() const;
  void set_state(const SimState& st);                       // the step count sets the valve clock
  void set_hip_angle(int leg, double q);                    // [rad]
  void set_base_velocity(double vx, double vy, double vz);  // world [m/s]
  BulletSettings bullet_settings() const;

 private:
  friend Trajectory simulate(const RobotModel& model, const SimOptions& options);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The leg step response of Fig. 2b: the body held fixed, valves shut, leg `leg` released at rest
// from hip deflection q0 [rad]; returns times [s] and hip angles [rad] sampled every `sample_dt`.
struct StepResponseRun {
  std::vector<double> t, q;
};
StepResponseRun leg_step_response(const RobotModel& model, int leg, double q0, double duration, double sample_dt);

}  // namespace sprawl
