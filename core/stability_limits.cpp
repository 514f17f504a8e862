#include "core/stability_limits.h"

#include <algorithm>
#include <cmath>

namespace sprawl {

double explicit_step_limit(double m, double k, double b) {
  if (k <= 0.0) return b > 0.0 ? 2.0 * m / b : 1e300;
  const double omega = std::sqrt(k / m), zeta = b / (2.0 * std::sqrt(k * m));
  return (2.0 / omega) * (std::sqrt(1.0 + zeta * zeta) - zeta);
}

std::vector<StepLimit> step_limits(const Scenario& s) {
  const double rod = s.piston.moving_mass;
  // The foot's tangential mass: the rod plus the leg's inertia about the hip (pair_hip_inertia,
  // core/scenario.h) over its length squared, the lightest of the three pairs.
  double tangential = 1e300;
  for (int pair = 0; pair < 3; ++pair) {
    const double Lp = pair_leg_length(s.legs, pair);
    tangential = std::min(tangential, rod + pair_hip_inertia(s.legs, rod, pair) / (Lp * Lp));
  }
  std::vector<StepLimit> out;
  // CVODE's BDF (simulation.integrator = "cvode_bdf") chooses its own steps by its error test, and
  // BDF is stable on the stiff modes at any step: no explicit limit applies, dt is not its step.
  if (s.simulation.integrator == "cvode_bdf") return out;
  // The linearly implicit integrator (simulation.integrator, docs/timestep.md) treats the stop,
  // the foot normal and the regularized friction implicitly: none of the three limits it.
  // "linearly_implicit_pistons" only the stop.
  const bool implicit = s.simulation.integrator == "linearly_implicit";
  const bool implicit_stop = implicit || s.simulation.integrator == "linearly_implicit_pistons";
  if (!implicit_stop)
    out.push_back({"piston hard stop on the moving rod", "piston.stop_stiffness",
                   explicit_step_limit(rod, s.piston.stop_stiffness, s.piston.stop_damping)});
  // Foot normal: damping-dominated (eq. 3's b on the rod), the spring linearised at the whole
  // robot's weight on one foot, a generous peak.
  const double weight = 9.81 * 0.4;
  const Contact& c = s.contact;
  const double x_peak = std::pow(weight / c.k, 1.0 / c.n);
  const double k_lin = c.n * c.k * std::pow(x_peak, c.n - 1.0);
  if (!implicit)
    out.push_back({"foot contact normal (eq. 3) on the moving rod", "contact.b", explicit_step_limit(rod, k_lin, c.b)});
  const Friction& f = c.friction;
  if (f.law == "regularized") {
    if (implicit) return out;
    // Below v_s the law is a viscous damper of slope ~ mu_s Fn / v_s at most 1.5 mu_s Fn / v_s (cubic step).
    const double b_eq = 1.5 * f.mu_s * weight / f.v_s;
    out.push_back({"regularized friction below v_s on the foot", "contact.friction.v_s",
                   explicit_step_limit(tangential, 0.0, b_eq)});
  } else {
    out.push_back({"stick-slip anchor spring on the foot", "contact.friction.anchor_stiffness",
                   explicit_step_limit(tangential, f.anchor_stiffness, f.anchor_damping)});
  }
  std::sort(out.begin(), out.end(), [](const StepLimit& a, const StepLimit& b) { return a.h_max < b.h_max; });
  return out;
}

}  // namespace sprawl
