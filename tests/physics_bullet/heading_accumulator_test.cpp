// The stride heading a simulated run's speed is projected on (core/metrics.h heading_speed) comes
// from the per-step accumulators Sample::heading_cum_cos / heading_cum_sin (accumulated_heading of
// a stride's two strobe samples). A wrong heading changes the speed only at second order, so the
// speed tests cannot see it: this test checks the heading itself, for both step paths (the fixed
// step of simulate() and the CVODE quadrature of simulation.integrator = "cvode_bdf"), against
// quadratures of the samples' yaw recorded at every step (10 kHz at dt = 1e-4 s). The CVODE
// quadrature integrates the continuous yaw: the trapezoid rule. The fixed step holds step n's yaw
// over [t_n, t_n + dt) (the rectangle rule, like the GRF impulses), which differs from the
// trapezoid by dt/2 (f(end) - f(start)) per component, ~ dt / (2 T) * the stride's yaw change
// (measured: up to 2.3e-5 rad): it is checked against the rectangle rule over the samples, and the
// trapezoid gap is only bounded by that.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/metrics.h"
#include "physics_bullet/run.h"
#include "test_util.h"

namespace sprawl {
namespace {

// Largest |accumulated - quadrature| heading [rad] over the strides starting at or after the
// transient (the trapezoid rule over the samples, or with `rectangle` each sample's yaw held to the
// next); `strides` counts them.
double worst_heading_gap(const Trajectory& tr, double transient, bool rectangle, int* strides) {
  double worst = 0;
  *strides = 0;
  for (std::size_t k = 0; k + 1 < tr.strobe.size(); ++k) {
    const Sample& a = tr.strobe[k];
    const Sample& b = tr.strobe[k + 1];
    if (a.t < transient - 1e-9) continue;
    double cx = 0, cy = 0;
    const Sample* prev = nullptr;
    for (const Sample& s : tr.samples) {
      if (s.t < a.t - 1e-9 || s.t > b.t + 1e-9) continue;
      if (prev) {
        const double h = s.t - prev->t;
        const double w = rectangle ? 1.0 : 0.5;  // weight of the earlier sample
        cx += (w * std::cos(prev->yaw) + (1 - w) * std::cos(s.yaw)) * h;
        cy += (w * std::sin(prev->yaw) + (1 - w) * std::sin(s.yaw)) * h;
      }
      prev = &s;
    }
    const double quad = std::atan2(cy, cx);
    const double acc = accumulated_heading(a, b);
    worst = std::max(worst, std::abs(std::remainder(acc - quad, 2 * test::kPi)));
    ++*strides;
  }
  return worst;
}

// `tol` [rad] for the rule the integrator's accumulators follow (rectangle for the fixed step).
void check(const std::string& integrator, double tol) {
  const bool fixed_step = integrator != "cvode_bdf";
  const Scenario s = test::scenario_with({"simulation.integrator=" + integrator, "simulation.duration=1.5",
                                          "simulation.transient=0.5", "simulation.record_rate=10000"});
  const RunResult r = run_scenario(s);
  ASSERT_EQ(r.trajectory.status, "ok") << integrator;
  ASSERT_TRUE(r.trajectory.grf_per_step) << integrator;
  int strides = 0;
  const double gap = worst_heading_gap(r.trajectory, s.simulation.transient, fixed_step, &strides);
  const double trapezoid_gap = worst_heading_gap(r.trajectory, s.simulation.transient, false, &strides);
  // The heading does change over a stride (else any constant would pass): report it.
  double yaw_lo = HUGE_VAL, yaw_hi = -HUGE_VAL;
  for (const Sample& x : r.trajectory.samples) {
    if (x.t < s.simulation.transient) continue;
    yaw_lo = std::min(yaw_lo, x.yaw);
    yaw_hi = std::max(yaw_hi, x.yaw);
  }
  std::printf("%s: %d strides, worst heading gap to the %s rule %.3g rad (trapezoid %.3g), yaw range %.3g rad\n",
              integrator.c_str(), strides, fixed_step ? "rectangle" : "trapezoid", gap, trapezoid_gap, yaw_hi - yaw_lo);
  ASSERT_GE(strides, 5);
  // The shipped design yaws by about 0.12 rad after the transient (measured, both integrators): a
  // tenth of that is required, so that a heading held constant, or taken from the strobe samples'
  // yaw alone, would miss the quadrature by far more than tol.
  EXPECT_GT(yaw_hi - yaw_lo, 0.01) << "the yaw must move for the comparison to mean anything";
  EXPECT_LT(gap, tol) << integrator;
  // The rules differ by dt / (2 T) * the stride's yaw change at most (a factor 2 for the heading's
  // nonlinearity).
  const double dt = s.simulation.dt, T = s.gait.stride_period;
  EXPECT_LT(trapezoid_gap, 2 * dt / (2 * T) * (yaw_hi - yaw_lo) + tol) << integrator;
}

// Measured: 9.2e-16 rad (rectangle rule) and 8.0e-8 rad (CVODE vs trapezoid, at its default tolerances).
TEST(HeadingAccumulator, ExplicitMatchesRectangleRule) { check("explicit", 1e-12); }
TEST(HeadingAccumulator, CvodeMatchesTrapezoid) { check("cvode_bdf", 1e-6); }

}  // namespace
}  // namespace sprawl
