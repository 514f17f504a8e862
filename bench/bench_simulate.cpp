// Benchmark: steps per second and simulated seconds per wall second of one run on one core,
// and peak memory. Reports rates and ratios; it never fails on timing.
//
//   sprawl_bench [DESIGN] [--duration S] [--repeat N] [--set PATH=VALUE]...
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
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
};

Timing time_run(const RobotModel& m, const SimOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const Trajectory tr = simulate(m, o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {wall, tr.steps, tr.end_time};
}

}  // namespace

int main(int argc, char** argv) {
  std::string design;
  double duration = 10.0;
  int repeat = 3;
  std::vector<std::pair<std::string, Json>> sets;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--duration") && i + 1 < argc) duration = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--set") && i + 1 < argc) sets.push_back(parse_set_argument(argv[++i]));
    else if (!std::strcmp(argv[i], "--help")) {
      std::puts("sprawl_bench [DESIGN] [--duration S] [--repeat N] [--set PATH=VALUE]...");
      return 0;
    } else design = argv[i];
  }
  try {
    Scenario s = design.empty() ? Scenario{} : load_scenario(design);
    sets.emplace_back("simulation.duration", duration);
    s = apply_overrides(s, sets, "bench");
    const RobotModel m = compile_model(s);
    std::vector<Timing> full, bare;
    for (int r = 0; r < repeat; ++r) {
      full.push_back(time_run(m, SimOptions{}));
      bare.push_back(time_run(m, SimOptions{true, false}));  // body fixed, no contact: the ABA floor
    }
    auto median = [](std::vector<Timing> v) {
      std::sort(v.begin(), v.end(), [](const Timing& a, const Timing& b) { return a.wall_s < b.wall_s; });
      return v[v.size() / 2];
    };
    const Timing f = median(full), b = median(bare);
    std::printf("design            %s\n", design.empty() ? "(built-in defaults)" : design.c_str());
    std::printf("dt                %.3g s, %.3g s simulated, median of %d runs, one core\n", s.simulation.dt, f.sim_s, repeat);
    std::printf("steps per second  %.0f\n", f.steps / f.wall_s);
    std::printf("real-time factor  %.1fx (simulated s per wall s)\n", f.sim_s / f.wall_s);
    std::printf("us per step       %.2f (fixed body, no contact: %.2f; contact + free base cost %.2f)\n",
                1e6 * f.wall_s / f.steps, 1e6 * b.wall_s / b.steps, 1e6 * (f.wall_s / f.steps - b.wall_s / b.steps));
    std::printf("peak memory       %.1f MB (whole process, incl. %zu recorded samples)\n", peak_rss_mb(),
                static_cast<std::size_t>(f.sim_s * s.simulation.record_rate));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sprawl_bench: %s\n", e.what());
    return 2;
  }
}
