// Explicit time-step limits of the stiff modes (semi-implicit Euler, forces at (x_n, v_n)):
// a mode of mass m, stiffness k and damping b is stable when
//   h < (2/omega) (sqrt(1 + zeta^2) - zeta),  omega = sqrt(k/m), zeta = b / (2 sqrt(k m))
// (docs/bullet_notes.md section 2; for k = 0 it is h < 2 m / b).
#pragma once

#include <string>
#include <vector>

#include "core/scenario.h"

namespace sprawl {

double explicit_step_limit(double m, double k, double b);  // [s]

struct StepLimit {
  std::string mode;       // what binds
  std::string parameter;  // the scenario path that sets it
  double h_max;           // [s]
};

// The binding modes of this model with the effective masses they act on (lower bounds:
// the piston rod alone for the stop and the foot normal, rod + leg inertia / length^2 for
// the foot's tangential direction), smallest limit first. Empty when no mode limits the step
// (the linearly implicit integrator with regularized friction).
std::vector<StepLimit> step_limits(const Scenario& s);

}  // namespace sprawl
