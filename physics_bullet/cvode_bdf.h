// A thin owner of one SUNDIALS CVODE integrator (BDF, variable order 1-5, Newton iteration with a
// dense direct linear solver), for simulation.integrator = "cvode_bdf" (docs/timestep.md,
// "Integrators"). SUNDIALS 6 (Debian's libsundials-dev 6.4.1).
//
// The Jacobian is CVODE's own dense difference-quotient formula (cvLsDenseDQJac: increment
// max(sqrt(eps) |y_j|, 1000 |h| eps N ||f||_wrms / w_j)), evaluated only on the columns the
// right-hand side depends on: the quadrature states (impulses accumulated for the metrics) feed
// nothing back, so their columns are exactly zero and cost no evaluations.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace sprawl {

class CvodeBdf {
 public:
  // ydot = f(t, y). Returns false when f cannot be evaluated at y (a non-finite state): CVODE then
  // retries with a smaller step (a recoverable failure).
  using Rhs = std::function<bool(double t, const double* y, double* ydot)>;

  // n states, of which the first `coupled` are the ones f depends on (the rest are quadratures).
  // Error test: |local error_i| <= rtol |y_i| + atol[i] in the weighted RMS norm.
  CvodeBdf(int n, int coupled, Rhs rhs, double rtol, const std::vector<double>& atol);
  ~CvodeBdf();
  CvodeBdf(const CvodeBdf&) = delete;
  CvodeBdf& operator=(const CvodeBdf&) = delete;

  // Restart at (t0, y0) with no history (at t = 0, and after a discontinuity of f in time), and
  // never step beyond t_stop until the next restart.
  void restart(double t0, const double* y0, double t_stop);
  // Integrate to tout (<= t_stop; CV_NORMAL: CVODE's own steps, y interpolated at tout); y gets
  // the state. Returns true on success; false with error() set when CVODE gives up.
  bool advance(double tout, double* y);

  long steps() const;      // internal steps since construction (over every restart)
  long rhs_evals() const;  // evaluations of f, the Jacobian's included
  long jac_evals() const;
  long linear_setups() const;  // factorizations of the Newton matrix I - gamma J
  const std::string& error() const { return error_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string error_;
};

}  // namespace sprawl
