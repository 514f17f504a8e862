// The hip flexure as a damped linear oscillator (paper, "Legs - passive rotational elements" and
// "Leg stiffness", Fig. 2b): body held fixed, no gravity, one leg released from q0 at rest.
// The leg is then the linear oscillator below with I = legs.inertia (the whole leg about the hip), up
// to: the rod resting 7.5e-5 m into its retracted stop under the 1.5 N preload (I lower by 0.07 %);
// the centrifugal force on the rod, m_rod L qdot^2 < 0.01 N << preload, so the rod stays put; and the
// integrator (semi-implicit Euler at omega dt = 0.004-0.006). Measured: t_peak 0.12-0.16 % early
// (about one step), peak ratios 0.02-0.03 % low; the tolerance is the brief's 1 %.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/metrics.h"
#include "physics_bullet/robot_sim.h"
#include "test_util.h"

namespace sprawl {
namespace {

using test::kPi;
using test::scenario_with;

// Linear oscillator I q'' + c q' + K q = 0, q(0) = q0, q'(0) = 0:
//   omega_n = sqrt(K / I), zeta = c / (2 sqrt(K I)), omega_d = omega_n sqrt(1 - zeta^2),
//   first extremum after release (first minimum for q0 > 0) at t_peak = pi / omega_d,
//   ratio of successive half-period peaks |q_{k+1} / q_k| = exp(-zeta pi / sqrt(1 - zeta^2)).
struct Oscillator {
  double wn, zeta, wd, t_peak, ratio;
};
Oscillator oscillator(double K, double c, double I) {
  Oscillator o;
  o.wn = std::sqrt(K / I);
  o.zeta = c / (2 * std::sqrt(K * I));
  o.wd = o.wn * std::sqrt(1 - o.zeta * o.zeta);
  o.t_peak = kPi / o.wd;
  o.ratio = std::exp(-o.zeta * kPi / std::sqrt(1 - o.zeta * o.zeta));
  return o;
}

void check_free_vibration(const Scenario& s, int leg, double tol) {
  const RobotModel model = compile_model(s);
  const Oscillator o = oscillator(s.hip.stiffness, s.hip.damping, s.legs.inertia);
  const double q0 = 0.2;
  const StepResponseRun run = leg_step_response(model, leg, q0, 3.2 * o.t_peak, 1e-4);
  const StepResponse r = analyze_step_response(run.t, run.q);
  ASSERT_GE(r.peaks, 2);
  // Independently of core/metrics: the raw sample minimum over the first period (1e-4 s sampling,
  // so its time is within 0.07 % of the true extremum's).
  std::size_t i_min = 0;
  for (std::size_t i = 0; i < run.t.size() && run.t[i] < 1.5 * o.t_peak; ++i)
    if (run.q[i] < run.q[i_min]) i_min = i;
  EXPECT_NEAR(run.t[i_min], o.t_peak, tol * o.t_peak) << "raw first minimum";
  EXPECT_NEAR(-run.q[i_min] / q0, o.ratio, tol * o.ratio) << "raw first minimum";
  // log_decrement is per full period = 2 ln(ratio^-1); successive half-period ratio = exp(-ld/2)
  const double ratio_sim = std::exp(-0.5 * r.log_decrement);
  std::printf(
      "[ measured ] K=%.4g leg %d: t_peak sim %.6f s vs %.6f s (%+.3f %%); first overshoot %.5f vs %.5f "
      "(%+.3f %%); successive-peak ratio %.5f vs %.5f (%+.3f %%); %d peaks\n",
      s.hip.stiffness, leg, r.t_max_overshoot, o.t_peak, 100 * (r.t_max_overshoot / o.t_peak - 1), r.overshoot_ratio,
      o.ratio, 100 * (r.overshoot_ratio / o.ratio - 1), ratio_sim, o.ratio, 100 * (ratio_sim / o.ratio - 1), r.peaks);
  EXPECT_NEAR(r.t_max_overshoot, o.t_peak, tol * o.t_peak);
  EXPECT_NEAR(r.overshoot_ratio, o.ratio, tol * o.ratio);
  EXPECT_NEAR(ratio_sim, o.ratio, tol * o.ratio);
}

// The Table 1 design as is (only gravity off): leg_step_response must shut the valves itself, or the
// tripods' pistons extend under p_max and the leg's inertia grows by ~20 %.
TEST(HipFreeVibration, DefaultScenarioK005) {
  for (int leg = 0; leg < kLegs; ++leg) check_free_vibration(scenario_with({"environment.gravity=0"}), leg, 0.01);
}

TEST(HipFreeVibration, ValvesClosedK005) {
  for (int leg = 0; leg < kLegs; ++leg)
    check_free_vibration(scenario_with({"environment.gravity=0", "pneumatics.p_max=0"}), leg, 0.01);
}

// The paper's tuned leg, K = 0.094 N*m/rad, damping scaled with K (2.3e-4 K / 0.05): t_peak = 54.7 ms,
// the "maximum overshoot at 55 ms" of the paper's "Leg stiffness" section.
TEST(HipFreeVibration, ValvesClosedK0094) {
  const double K = 0.094, c = 2.3e-4 * K / 0.05;
  for (int leg = 0; leg < kLegs; ++leg)
    check_free_vibration(scenario_with({"environment.gravity=0", "pneumatics.p_max=0",
                                        "hip.stiffness=" + std::to_string(K), "hip.damping=" + std::to_string(c)}),
                         leg, 0.01);
}

}  // namespace
}  // namespace sprawl
