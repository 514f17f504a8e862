// Floquet multipliers of a periodic orbit from its stroboscopic (return) map: a dynamic-stability
// measure for a gait, where the paper (Discussion) asks for better tools than "did it fall".
//
// P maps the state at one stride start to the state one stride later; a periodic gait is a fixed
// point x* = P(x*) (up to neutral directions, below). Linearized, a perturbation d grows as
// d -> J d with J = dP/dx at x*; the eigenvalues mu_i of J are the Floquet multipliers, and
// the gait is (locally, asymptotically) stable when every |mu_i| < 1. For a linear ODE x' = A x
// integrated over one period T, mu_i = exp(lambda_i(A) T).
//
// Neutral directions: a running robot's forward and lateral position and its heading do not
// change its dynamics (translation and yaw invariance), so P leaves perturbations of them
// unchanged or drifting: they contribute multipliers of exactly 1 that say nothing about
// stability. The caller lists them in `drop`; J is computed on the kept components only (rows
// and columns), which removes those multipliers when, as for such invariances, the kept
// components do not depend on the dropped ones.
//
// J is estimated by central differences, column j from 2 map evaluations:
//   J(:, j) = (P(x0 + h_j e_j) - P(x0 - h_j e_j)) / (2 h_j),   restricted to kept rows,
// exact for affine maps and O(h^2) otherwise. Every evaluation of P is independent (the map is
// called with a fresh state each time), so `jobs` threads may run them at once; P must then be
// thread-safe. Results do not depend on `jobs`.
//
// No fixed-point refinement is done here: the caller passes a converged x0, and the result
// reports how far it is from a fixed point, per kept component in units of its step:
// residual = || ((P(x0) - x0)_j / h_j)_j kept ||_2. A residual well below 1 means x0 is on the
// orbit to within the finite-difference steps; above 1, the Jacobian is that of some other point.
#pragma once

#include <complex>
#include <functional>
#include <vector>

#include <Eigen/Dense>

namespace sprawl::opt {

using StroboscopicMap = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

struct FloquetResult {
  std::vector<int> kept;                          // state components kept, ascending
  Eigen::MatrixXd jacobian;                       // dP/dx on the kept components  (kept x kept)
  std::vector<std::complex<double>> multipliers;  // eigenvalues of `jacobian`, largest |mu| first
  double max_magnitude = 0;                       // |multipliers[0]|; < 1: stable
  double fixed_point_residual = 0;                // || (P(x0) - x0)_j / h_j || over kept j
  Eigen::VectorXd image;                          // P(x0)                           (n)
  int map_evaluations = 0;                        // 2 * kept + 1
};

// Multipliers of the map P at x0 with finite-difference steps h (one per component, > 0 for the
// kept ones; dropped ones are ignored), dropping the components in `drop`.
// Ties in magnitude are ordered by real part, then imaginary part, descending.
// @throws InputError if sizes disagree, a kept step is not finite and > 0, a drop index is out of
//         range or repeated, every component is dropped, or jobs < 0 (0: one per hardware thread).
// @throws std::runtime_error if P returns a vector of the wrong size or a non-finite value
//         (naming the perturbation), or rethrows what P threw.
FloquetResult floquet_multipliers(const StroboscopicMap& map, const Eigen::VectorXd& x0, const Eigen::VectorXd& h,
                                  const std::vector<int>& drop = {}, int jobs = 1);

}  // namespace sprawl::opt
