// The model's physics laws as free functions (no Bullet): each one is a formula from the paper
// or a documented modelling choice, testable against its closed form.
#pragma once

#include <Eigen/Core>

#include "core/scenario.h"

namespace sprawl {

// ADAMS-style cubic STEP: h0 for x <= x0, h1 for x >= x1, C1-smooth in between.
double smooth_step(double x, double x0, double h0, double x1, double h1);

// Ramp-in factor of contact damping and friction over the first `ramp_depth` of penetration
// (paper, "Foot/Ground Model": both ramp up from zero during a brief initial contact).
double contact_ramp(double depth, const Contact& c);

// Paper eq. 3: Fn = k x^n + b(x) xdot for x > 0, with b ramped in; never pulls (Fn >= 0) [N].
// depth x [m] (> 0 in contact), depth_rate xdot [m/s] (> 0 while penetrating further).
double contact_normal_force(double depth, double depth_rate, const Contact& c);

// Velocity-regularized Coulomb coefficient as ADAMS computes contact friction: 0 at zero slip,
// rising smoothly to mu_s at the stiction transition speed v_s, then to mu_d at the friction
// transition speed v_t and beyond (ADAMS' STICTION_ and FRICTION_TRANSITION_VELOCITY).
double regularized_mu(double slip_speed, const Friction& f);

// Regularized friction force on the robot [N]: -mu(|v_t|) * ramp * Fn * v_t / |v_t|.
Eigen::Vector3d regularized_friction(const Eigen::Vector3d& slip_velocity, double normal_force, double ramp,
                                     const Friction& f);

// Stick-slip friction: a tangential anchor spring-damper while sticking (|F| <= mu_s Fn), Coulomb
// mu_d Fn while slipping; the anchor follows the contact so the spring carries mu_d Fn while
// slipping, and sticking resumes when the trial force falls below mu_d Fn.
struct StickSlipState {
  bool active = false;  // in contact at the previous evaluation
  bool sliding = false;
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();  // world [m]
};
Eigen::Vector3d stick_slip_friction(StickSlipState& state, const Eigen::Vector3d& contact_point,
                                    const Eigen::Vector3d& slip_velocity, const Eigen::Vector3d& normal,
                                    double normal_force, double ramp, const Friction& f);

// Paper eq. 2, tau dp/dt + p = p0, integrated exactly over dt with p0 constant [Pa].
double pressure_step(double p, double p0, double dt, double tau);

// Square-wave valve command: tripod 0 is open for t mod T in [0, duty T), tripod 1 half a period later.
bool valve_open(double t, int tripod, const Gait& g);

// One-sided spring-damper at each end of the stroke [N along the extension]; zero inside.
double hard_stop_force(double x, double xdot, const Piston& p);

// Piston axial force [N], > 0 extends: p A - (preload + k x) - c xdot + hard stops (paper Table 1).
double piston_force(double x, double xdot, double pressure, const Piston& p);
double piston_area(const Piston& p);  // bore area [m^2]

// Hip flexure torque [N*m]: -K q - c qdot about the servo's equilibrium angle (paper eq. 1 and text).
double hip_torque(double q, double qdot, const Hip& h);

// First-order low-pass filter, exact for a constant input over dt.
double low_pass_step(double filtered, double input, double dt, double tau);

}  // namespace sprawl

namespace sprawl {

// Ground-compliance extension (core/extensions.h): eq. 3's contact in series with a massless belt
// spring k_belt [N/m] and damper b_belt [N*s/m]. The total penetration `depth` splits into the
// contact's x_c and the belt's x_belt with k x_c^n = k_belt x_belt; the dampers combine in series,
// b_eff = b b_belt / (b + b_belt), ramped in over x_c as eq. 3's. Never pulls [N].
double belt_contact_depth(double depth, const Contact& c, double k_belt);  // x_c [m]
double belt_contact_normal_force(double depth, double depth_rate, const Contact& c, double k_belt, double b_belt);

}  // namespace sprawl
