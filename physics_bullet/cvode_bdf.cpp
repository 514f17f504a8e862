#include "physics_bullet/cvode_bdf.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <stdexcept>

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

namespace sprawl {

struct CvodeBdf::Impl {
  int n = 0, coupled = 0;
  Rhs rhs;
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, ewt = nullptr, atol = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver ls = nullptr;
  void* mem = nullptr;
  std::vector<double> ytmp, ftmp;
  // CVodeReInit zeroes CVODE's counters: the totals of the segments before the last restart.
  long steps0 = 0, nfe0 = 0, nje0 = 0, nsetups0 = 0;
  long count(int (*get)(void*, long*)) const {
    long v = 0;
    get(mem, &v);
    return v;
  }

  static int f(double t, N_Vector y, N_Vector ydot, void* data) {
    Impl& m = *static_cast<Impl*>(data);
    return m.rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot)) ? 0 : 1;
  }

  // CVODE's dense difference-quotient Jacobian (cvLsDenseDQJac in cvode_ls.c), on the coupled
  // columns only; the quadratures' columns are exactly zero.
  static int jac(double t, N_Vector y, N_Vector fy, SUNMatrix J, void* data, N_Vector, N_Vector, N_Vector) {
    Impl& m = *static_cast<Impl*>(data);
    double h = 0;
    CVodeGetCurrentStep(m.mem, &h);
    CVodeGetErrWeights(m.mem, m.ewt);
    const double uround = DBL_EPSILON, srur = std::sqrt(uround);
    const double fnorm = N_VWrmsNorm(fy, m.ewt);
    const double min_inc = fnorm != 0.0 ? 1000.0 * std::abs(h) * uround * m.n * fnorm : 1.0;
    const double* yd = N_VGetArrayPointer(y);
    const double* fd = N_VGetArrayPointer(fy);
    const double* w = N_VGetArrayPointer(m.ewt);
    std::copy(yd, yd + m.n, m.ytmp.begin());
    for (int j = 0; j < m.n; ++j) {
      double* col = SUNDenseMatrix_Column(J, j);
      if (j >= m.coupled) {
        std::fill(col, col + m.n, 0.0);
        continue;
      }
      const double saved = m.ytmp[j];
      const double inc = std::max(srur * std::abs(saved), min_inc / w[j]);
      m.ytmp[j] = saved + inc;
      const bool ok = m.rhs(t, m.ytmp.data(), m.ftmp.data());
      m.ytmp[j] = saved;
      if (!ok) return 1;
      const double inv = 1.0 / inc;
      for (int i = 0; i < m.n; ++i) col[i] = inv * (m.ftmp[i] - fd[i]);
    }
    return 0;
  }

  static void on_error(int code, const char* module, const char* function, char* msg, void* data) {
    if (code >= 0) return;  // warnings are not errors
    std::string* e = static_cast<std::string*>(data);
    *e = std::string(module) + " " + function + ": " + msg;
  }

  void check(int flag, const char* what) const {
    if (flag < 0)
      throw std::runtime_error(std::string("CVODE set-up failed in ") + what + " (flag " + std::to_string(flag) + ")");
  }
};

CvodeBdf::CvodeBdf(int n, int coupled, Rhs rhs, double rtol, const std::vector<double>& atol)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.n = n;
  m.coupled = coupled;
  m.rhs = std::move(rhs);
  m.ytmp.assign(n, 0.0);
  m.ftmp.assign(n, 0.0);
  m.check(SUNContext_Create(nullptr, &m.ctx), "SUNContext_Create");
  m.y = N_VNew_Serial(n, m.ctx);
  m.ewt = N_VNew_Serial(n, m.ctx);
  m.atol = N_VNew_Serial(n, m.ctx);
  if (m.y == nullptr || m.ewt == nullptr || m.atol == nullptr) throw std::runtime_error("CVODE: no vectors");
  std::copy(atol.begin(), atol.end(), N_VGetArrayPointer(m.atol));
  std::fill(N_VGetArrayPointer(m.y), N_VGetArrayPointer(m.y) + n, 0.0);
  m.mem = CVodeCreate(CV_BDF, m.ctx);
  if (m.mem == nullptr) throw std::runtime_error("CVODE: CVodeCreate failed");
  m.check(CVodeSetErrHandlerFn(m.mem, &Impl::on_error, &error_), "CVodeSetErrHandlerFn");
  m.check(CVodeInit(m.mem, &Impl::f, 0.0, m.y), "CVodeInit");
  m.check(CVodeSetUserData(m.mem, &m), "CVodeSetUserData");
  m.check(CVodeSVtolerances(m.mem, rtol, m.atol), "CVodeSVtolerances");
  m.A = SUNDenseMatrix(n, n, m.ctx);
  m.ls = SUNLinSol_Dense(m.y, m.A, m.ctx);
  if (m.A == nullptr || m.ls == nullptr) throw std::runtime_error("CVODE: no dense matrix or solver");
  m.check(CVodeSetLinearSolver(m.mem, m.ls, m.A), "CVodeSetLinearSolver");
  m.check(CVodeSetJacFn(m.mem, &Impl::jac), "CVodeSetJacFn");
  // Between two outputs (1 ms at the default record rate) CVODE may need many steps through a
  // touchdown; 500 (its default) is a guard against a runaway, not a limit that should bind.
  m.check(CVodeSetMaxNumSteps(m.mem, 100000), "CVodeSetMaxNumSteps");
}

CvodeBdf::~CvodeBdf() {
  Impl& m = *impl_;
  if (m.mem != nullptr) CVodeFree(&m.mem);
  if (m.ls != nullptr) SUNLinSolFree(m.ls);
  if (m.A != nullptr) SUNMatDestroy(m.A);
  for (N_Vector v : {m.y, m.ewt, m.atol})
    if (v != nullptr) N_VDestroy(v);
  if (m.ctx != nullptr) SUNContext_Free(&m.ctx);
}

void CvodeBdf::restart(double t0, const double* y0, double t_stop) {
  Impl& m = *impl_;
  std::copy(y0, y0 + m.n, N_VGetArrayPointer(m.y));
  m.steps0 += m.count(CVodeGetNumSteps);
  m.nfe0 += m.count(CVodeGetNumRhsEvals);
  m.nje0 += m.count(CVodeGetNumJacEvals);
  m.nsetups0 += m.count(CVodeGetNumLinSolvSetups);
  m.check(CVodeReInit(m.mem, t0, m.y), "CVodeReInit");
  m.check(CVodeSetStopTime(m.mem, t_stop), "CVodeSetStopTime");
}

bool CvodeBdf::advance(double tout, double* y) {
  Impl& m = *impl_;
  double t = 0;
  const int flag = CVode(m.mem, tout, m.y, &t, CV_NORMAL);
  std::copy(N_VGetArrayPointer(m.y), N_VGetArrayPointer(m.y) + m.n, y);
  if (flag < 0) {
    if (error_.empty()) error_ = "CVode returned flag " + std::to_string(flag);
    return false;
  }
  return true;
}

long CvodeBdf::steps() const { return impl_->steps0 + impl_->count(CVodeGetNumSteps); }
long CvodeBdf::rhs_evals() const {
  // CVODE counts only its own calls; the Jacobian's difference quotients call f directly here.
  const Impl& m = *impl_;
  return m.nfe0 + m.count(CVodeGetNumRhsEvals) + jac_evals() * m.coupled;
}
long CvodeBdf::jac_evals() const { return impl_->nje0 + impl_->count(CVodeGetNumJacEvals); }
long CvodeBdf::linear_setups() const { return impl_->nsetups0 + impl_->count(CVodeGetNumLinSolvSetups); }

}  // namespace sprawl
