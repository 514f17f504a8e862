// Benchmark: steps per second and simulated seconds per wall second of one run on one core,
// and peak memory. Reports rates and ratios; it never fails on timing.
//
//   sprawl_bench [DESIGN] [--duration S] [--repeat N] [--set PATH=VALUE]... [--variant "PATH=VALUE ..."]...
//
// Each --variant (space-separated overrides on top of the --set ones) is timed in the same
// process, its runs interleaved with the base's, and reported as steps/s, real-time factor and
// the ratio of its real-time factor to the base's (machines here vary 2x from day to day, so
// compare ratios measured in one run).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "core/robot_model.h"
#include "core/scenario_io.h"
#include "physics_bullet/robot_sim.h"

using namespace sprawl;

namespace {

double peak_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;  // Linux: kilobytes
}

struct Timing {
  double wall_s;
  long steps;
  double sim_s;
  long rhs_evals;  // cvode_bdf: right-hand-side evaluations (0 for the fixed-step integrators)
  long jac_evals, linear_setups;
};

Timing time_run(const RobotModel& m, const SimOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const Trajectory tr = simulate(m, o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {wall, tr.steps, tr.end_time, tr.rhs_evals, tr.jac_evals, tr.linear_setups};
}

}  // namespace

int main(int argc, char** argv) {
  std::string design;
  double duration = 10.0;
  int repeat = 3;
  std::vector<std::pair<std::string, Json>> sets;
  std::vector<std::string> variants;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--duration") && i + 1 < argc)
      duration = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
      repeat = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--set") && i + 1 < argc)
      sets.push_back(parse_set_argument(argv[++i]));
    else if (!std::strcmp(argv[i], "--variant") && i + 1 < argc)
      variants.push_back(argv[++i]);
    else if (!std::strcmp(argv[i], "--help")) {
      std::puts(
          "sprawl_bench [DESIGN] [--duration S] [--repeat N] [--set PATH=VALUE]... [--variant \"PATH=VALUE ...\"]...");
      return 0;
    } else
      design = argv[i];
  }
  try {
    Scenario s = design.empty() ? Scenario{} : load_scenario(design);
    sets.emplace_back("simulation.duration", duration);
    s = apply_overrides(s, sets, "bench");
    const RobotModel m = compile_model(s);
    std::vector<Scenario> vs;
    std::vector<RobotModel> vm;
    for (const std::string& v : variants) {
      std::vector<std::pair<std::string, Json>> vsets;
      std::stringstream ss(v);
      for (std::string tok; ss >> tok;) vsets.push_back(parse_set_argument(tok));
      vs.push_back(apply_overrides(s, vsets, "bench --variant"));
      vm.push_back(compile_model(vs.back()));
    }
    std::vector<Timing> full, bare;
    std::vector<std::vector<Timing>> vfull(variants.size());
    for (int r = 0; r < repeat; ++r) {
      full.push_back(time_run(m, SimOptions{}));
      bare.push_back(time_run(m, SimOptions{true, false}));  // body fixed, no contact: the ABA floor
      for (std::size_t k = 0; k < vm.size(); ++k) vfull[k].push_back(time_run(vm[k], SimOptions{}));
    }
    auto median = [](std::vector<Timing> v) {
      std::sort(v.begin(), v.end(), [](const Timing& a, const Timing& b) { return a.wall_s < b.wall_s; });
      return v[v.size() / 2];
    };
    const Timing f = median(full), b = median(bare);
    std::printf("design            %s\n", design.empty() ? "(built-in defaults)" : design.c_str());
    std::printf("dt                %.3g s, %.3g s simulated, median of %d runs, one core\n", s.simulation.dt, f.sim_s,
                repeat);
    std::printf("steps per second  %.0f\n", f.steps / f.wall_s);
    std::printf("real-time factor  %.1fx (simulated s per wall s)\n", f.sim_s / f.wall_s);
    std::printf("us per step       %.2f (fixed body, no contact: %.2f; contact + free base cost %.2f)\n",
                1e6 * f.wall_s / f.steps, 1e6 * b.wall_s / b.steps, 1e6 * (f.wall_s / f.steps - b.wall_s / b.steps));
    std::printf("peak memory       %.1f MB (whole process, incl. %zu recorded samples)\n", peak_rss_mb(),
                static_cast<std::size_t>(f.sim_s * s.simulation.record_rate));
    for (std::size_t k = 0; k < vm.size(); ++k) {
      const Timing g = median(vfull[k]);
      std::printf("variant           %s (dt %.3g s, integrator %s)\n", variants[k].c_str(), vs[k].simulation.dt,
                  vs[k].simulation.integrator.c_str());
      std::printf("  steps/s %.0f (x%.2f of the base), real-time factor %.1fx (x%.2f of the base), us/step %.2f\n",
                  g.steps / g.wall_s, (g.steps / g.wall_s) / (f.steps / f.wall_s), g.sim_s / g.wall_s,
                  (g.sim_s / g.wall_s) / (f.sim_s / f.wall_s), 1e6 * g.wall_s / g.steps);
      if (g.rhs_evals > 0)
        std::printf("  right-hand-side evaluations %ld (%.1f per step, %.2f us each, %.0f per simulated s)\n",
                    g.rhs_evals, static_cast<double>(g.rhs_evals) / g.steps, 1e6 * g.wall_s / g.rhs_evals,
                    g.rhs_evals / g.sim_s);
      if (g.rhs_evals > 0)
        std::printf(
            "  Jacobians %ld (difference quotients, counted in the evaluations above), Newton matrix "
            "factorizations %ld\n",
            g.jac_evals, g.linear_setups);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sprawl_bench: %s\n", e.what());
    return 2;
  }
}
