// The pressure ODE (paper eq. 2) and the piston's static force balance (paper Table 1) in the
// running simulator: body held fixed, no contacts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/laws.h"
#include "physics_bullet/robot_sim.h"
#include "test_util.h"

namespace sprawl {
namespace {

using test::model_with;

// Paper eq. 2, tau dp/dt + p = p0 with the square-wave valve of the gait: during an on-phase that
// starts at t_on from p = 0, p(t) = p_max (1 - exp(-(t - t_on)/tau)); after the valve shuts at
// t_off, p(t) = p(t_off) exp(-(t - t_off)/tau). The simulator integrates eq. 2 exactly over each
// step with the valve state of the step's start, so the valve edges fall on the step grid: the
// first step whose start time is >= the switch time of the schedule. Rounding only: 1e-9.
TEST(PressureOde, MatchesExponentialOverFirstOnPhaseAndVent) {
  const RobotModel model = model_with({});
  const Scenario& s = model.scenario;
  const double dt = s.simulation.dt, tau = s.pneumatics.tau, p_max = s.pneumatics.p_max;
  const double T = s.gait.stride_period, duty = s.gait.duty;
  RobotSim sim(model, SimOptions{true, false});
  // Tripod A (legs 0, 3, 4) opens at 0 and shuts at duty T; tripod B (1, 2, 5) opens at T/2 and
  // shuts at T/2 + duty T. Grid edges: first n with n dt >= edge.
  auto grid = [dt](double edge) { return std::ceil(edge / dt - 1e-9) * dt; };
  const double on[2] = {0.0, grid(0.5 * T)}, off[2] = {grid(duty * T), grid(0.5 * T + duty * T)};
  // Through tripod B's vent, up to its second opening at 1.5 T; tripod A is checked up to T.
  const long steps = std::lround(1.5 * T / dt);
  const double next_on[2] = {grid(T), grid(1.5 * T)};
  double worst = 0;
  for (long n = 1; n <= steps; ++n) {
    sim.step();
    const Sample smp = sim.sample();
    const double t = n * dt;
    ASSERT_EQ(smp.t, sim.time());
    for (int leg = 0; leg < kLegs; ++leg) {
      const int tr = leg_tripod(leg);
      if (t > next_on[tr] + 1e-12) continue;
      double expected;
      if (tr == 1 && t <= on[1] + 1e-12) {
        expected = 0.0;
      } else if (t <= off[tr] + 1e-12) {
        expected = -p_max * std::expm1(-(t - on[tr]) / tau);
      } else {
        const double p_off = -p_max * std::expm1(-(off[tr] - on[tr]) / tau);
        expected = p_off * std::exp(-(t - off[tr]) / tau);
      }
      if (expected == 0.0) {
        ASSERT_EQ(smp.pressure[leg], 0.0) << "leg " << leg << " t " << t;
        continue;
      }
      const double rel = std::abs(smp.pressure[leg] / expected - 1);
      worst = std::max(worst, rel);
      ASSERT_LE(rel, 1e-9) << "leg " << leg << " t " << t << ": " << smp.pressure[leg] << " vs " << expected;
    }
  }
  std::printf("[ measured ] pressure vs closed form: worst relative error %.3g over %ld steps\n", worst, steps);
}

// Piston statics along its axis (body fixed, no gravity, no contacts, so nothing else loads it):
// force p A - (preload + k x) - c xdot + stop(x) = 0 at rest, A = pi bore^2 / 4.
//   inside the stroke:        x = (p A - preload) / k
//   retracted stop (pA < F0): x = (p A - preload) / (k + k_stop)   (|x| <= preload / k_stop)
//   extended stop:            x = stroke + (p A - preload - k stroke) / (k + k_stop)
// The brief's form stroke + (pA - preload - k stroke)/k_stop neglects the return spring inside the
// stop; the two differ by k/k_stop = 0.3 % of the stop penetration, the exact one is used.
// The gait is slowed (10 s stride) so tripod A's valve stays open and its pressure settles at p_max
// (error exp(-t/tau)); tripod B's valve stays shut (p = 0) for the first 5 s. piston.damping is raised
// to 0.3 N*s/m (zeta ~ 0.45) so the 166 rad/s piston mode settles within the run; at the Table 1
// value 0.002 N*s/m the decay time 2m/c is 2 s.
struct PistonCase {
  double pA;  // p_max * area [N]
  const char* what;
};

double settled_extension(const RobotModel& model, int leg, double duration) {
  RobotSim sim(model, SimOptions{true, false});
  const long steps = std::lround(duration / model.scenario.simulation.dt);
  for (long n = 0; n < steps; ++n) sim.step();
  return sim.sample().piston_x[leg];
}

TEST(PistonStatics, RestsWhereSpringPressureAndStopsBalance) {
  const Scenario base =
      test::scenario_with({"environment.gravity=0", "gait.stride_period=10", "gait.duty=0.5", "simulation.transient=0",
                           "simulation.duration=20", "piston.damping=0.3", "pneumatics.tau=0.01"});
  const Piston& pp = base.piston;
  const double A = piston_area(pp), k = pp.spring_k, F0 = pp.preload, ks = pp.stop_stiffness;
  ASSERT_NEAR(A, 3.14159265358979 * 0.25 * pp.bore * pp.bore, 1e-18);
  for (const PistonCase c : {PistonCase{F0 + 0.5 * k * pp.stroke, "mid-stroke"}, PistonCase{F0 + 0.1, "near retracted"},
                             PistonCase{0.6 * F0, "below preload"}, PistonCase{3.77, "extended stop"}}) {
    const double p = c.pA / A;
    const RobotModel model = model_with({"pneumatics.p_max=" + std::to_string(p)}, base);
    const double pA = model.scenario.pneumatics.p_max * A;  // exact value after the text round trip
    double expected;
    if (pA < F0) {
      expected = (pA - F0) / (k + ks);
    } else if (pA - F0 <= k * pp.stroke) {
      expected = (pA - F0) / k;
    } else {
      expected = pp.stroke + (pA - F0 - k * pp.stroke) / (k + ks);
    }
    const double x = settled_extension(model, 0, 0.5);
    std::printf("[ measured ] piston %-14s pA = %.4f N: x = %.9g m vs %.9g m (rel %.2g)\n", c.what, pA, x, expected,
                x / expected - 1);
    EXPECT_NEAR(x, expected, 1e-4 * std::abs(expected)) << c.what;
    if (pA < F0) {
      EXPECT_LE(std::abs(x), F0 / ks) << "deeper in the retracted stop than the preload alone can push";
    }
    // Tripod B (valve shut): the preload alone holds it on the retracted stop.
    RobotSim sim(model, SimOptions{true, false});
    for (int n = 0; n < 2000; ++n) sim.step();
    EXPECT_NEAR(sim.sample().piston_x[1], -F0 / (k + ks), 1e-4 * F0 / ks);
  }
}

}  // namespace
}  // namespace sprawl
