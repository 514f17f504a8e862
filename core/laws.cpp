#include "core/laws.h"

#include <algorithm>
#include <cmath>

namespace sprawl {

double smooth_step(double x, double x0, double h0, double x1, double h1) {
  if (x <= x0) return h0;
  if (x >= x1) return h1;
  const double u = (x - x0) / (x1 - x0);
  return h0 + (h1 - h0) * u * u * (3.0 - 2.0 * u);
}

double contact_ramp(double depth, const Contact& c) {
  if (c.ramp_depth <= 0.0) return depth > 0.0 ? 1.0 : 0.0;
  return smooth_step(depth, 0.0, 0.0, c.ramp_depth, 1.0);
}

double contact_normal_force(double depth, double depth_rate, const Contact& c) {
  if (depth <= 0.0) return 0.0;
  const double f = c.k * std::pow(depth, c.n) + contact_ramp(depth, c) * c.b * depth_rate;
  return std::max(f, 0.0);
}

double regularized_mu(double slip_speed, const Friction& f) {
  const double v = std::abs(slip_speed);
  if (v <= f.v_s) return smooth_step(v, 0.0, 0.0, f.v_s, f.mu_s);
  return smooth_step(v, f.v_s, f.mu_s, f.v_t, f.mu_d);
}

Eigen::Vector3d regularized_friction(const Eigen::Vector3d& slip_velocity, double normal_force, double ramp,
                                     const Friction& f) {
  const double v = slip_velocity.norm();
  if (v <= 0.0 || normal_force <= 0.0) return Eigen::Vector3d::Zero();
  return -(regularized_mu(v, f) * ramp * normal_force / v) * slip_velocity;
}

Eigen::Vector3d stick_slip_friction(StickSlipState& s, const Eigen::Vector3d& contact_point,
                                    const Eigen::Vector3d& slip_velocity, const Eigen::Vector3d& normal,
                                    double normal_force, double ramp, const Friction& f) {
  if (!s.active) {
    s.active = true;
    s.sliding = false;
    s.anchor = contact_point;
  }
  Eigen::Vector3d stretch = contact_point - s.anchor;
  stretch -= stretch.dot(normal) * normal;  // the anchor spring acts in the tangent plane
  const Eigen::Vector3d trial = -f.anchor_stiffness * stretch - f.anchor_damping * slip_velocity;
  const double magnitude = trial.norm();
  const double stick_limit = f.mu_s * ramp * normal_force;
  const double slide_limit = f.mu_d * ramp * normal_force;
  if (!s.sliding && magnitude <= stick_limit) return trial;
  if (s.sliding && magnitude <= slide_limit) {
    s.sliding = false;
    return trial;
  }
  s.sliding = true;
  if (magnitude <= 0.0) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d dir = trial / magnitude;
  // Move the anchor so that the spring alone carries the sliding force.
  s.anchor = contact_point + (slide_limit / f.anchor_stiffness) * dir;
  return slide_limit * dir;
}

double pressure_step(double p, double p0, double dt, double tau) { return p0 + (p - p0) * std::exp(-dt / tau); }

bool valve_open(double t, int tripod, const Gait& g) {
  // Phase in cycles. A time that is a whole number of cycles (t = k T, up to rounding of
  // t = n dt) must land on the same side of every switching instant in every stride, or the
  // valve timing jitters by one step from stride to stride: snap within 1e-9 cycles.
  constexpr double kSnap = 1e-9;
  const double cycles = t / g.stride_period - (tripod == 0 ? 0.0 : 0.5);
  const double phase = cycles - std::floor(cycles + kSnap);
  return phase < g.duty - kSnap;
}

double hard_stop_force(double x, double xdot, const Piston& p) {
  if (x < 0.0) return std::max(0.0, -p.stop_stiffness * x - p.stop_damping * xdot);
  if (x > p.stroke) return std::min(0.0, -p.stop_stiffness * (x - p.stroke) - p.stop_damping * xdot);
  return 0.0;
}

double piston_area(const Piston& p) { return M_PI * 0.25 * p.bore * p.bore; }

double piston_force(double x, double xdot, double pressure, const Piston& p) {
  return pressure * piston_area(p) - (p.preload + p.spring_k * x) - p.damping * xdot + hard_stop_force(x, xdot, p);
}

double hip_torque(double q, double qdot, const Hip& h) { return -h.stiffness * q - h.damping * qdot; }

double low_pass_step(double filtered, double input, double dt, double tau) {
  return input + (filtered - input) * std::exp(-dt / tau);
}

}  // namespace sprawl

namespace sprawl {

double belt_contact_depth(double depth, const Contact& c, double k_belt) {
  if (depth <= 0.0) return 0.0;
  if (c.n == 2.0) {  // k x^2 + k_belt x - k_belt d = 0, the root in its cancellation-free form
    return 2.0 * k_belt * depth / (k_belt + std::sqrt(k_belt * k_belt + 4.0 * c.k * k_belt * depth));
  }
  // g(x) = k x^n + k_belt x - k_belt d is increasing and convex on [0, d]: Newton from x = d
  // decreases monotonically onto the root.
  double x = depth;
  for (int i = 0; i < 60; ++i) {
    const double g = c.k * std::pow(x, c.n) + k_belt * (x - depth);
    const double dg = c.n * c.k * std::pow(x, c.n - 1.0) + k_belt;
    const double step = g / dg;
    x -= step;
    if (std::abs(step) <= 1e-15 * depth) break;
  }
  return std::clamp(x, 0.0, depth);
}

double belt_contact_normal_force(double depth, double depth_rate, const Contact& c, double k_belt, double b_belt) {
  if (depth <= 0.0) return 0.0;
  const double xc = belt_contact_depth(depth, c, k_belt);
  const double b_eff = (c.b > 0.0 && b_belt > 0.0) ? c.b * b_belt / (c.b + b_belt) : 0.0;
  const double f = c.k * std::pow(xc, c.n) + contact_ramp(xc, c) * b_eff * depth_rate;
  return std::max(f, 0.0);
}

}  // namespace sprawl
