// Time-step convergence study (docs/timestep.md): steady speed and Table 2 metrics at several
// dt, as means over runs whose initial forward velocity is perturbed by a seeded 1e-3 m/s, so
// that an irregular (chaotic) gait measures step error and not chaos
// (docs/bullet_notes.md section 3). Prints a Markdown table.
//
//   sprawl_timestep_study [--runs N] [--duration S] [--set PATH=VALUE]... [--dt a,b,c]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/scenario_io.h"
#include "physics_bullet/run.h"

using namespace sprawl;

int main(int argc, char** argv) {
  int runs = 6;
  double duration = 5.0;
  std::vector<double> dts = {2.5e-5, 5e-5, 1e-4, 2e-4, 3e-4};
  std::vector<std::pair<std::string, Json>> sets;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc)
      runs = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--duration") && i + 1 < argc)
      duration = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--set") && i + 1 < argc)
      sets.push_back(parse_set_argument(argv[++i]));
    else if (!std::strcmp(argv[i], "--dt") && i + 1 < argc) {
      dts.clear();
      std::stringstream ss(argv[++i]);
      for (std::string tok; std::getline(ss, tok, ',');) dts.push_back(std::stod(tok));
    } else {
      std::fprintf(stderr,
                   "usage: sprawl_timestep_study [--runs N] [--duration S] [--dt a,b,c] [--set PATH=VALUE]...\n");
      return 2;
    }
  }
  try {
    sets.emplace_back("simulation.duration", duration);
    sets.emplace_back("simulation.transient", 2.0);
    sets.emplace_back("simulation.analysis_strides", 20);
    sets.emplace_back("simulation.perturbation", 1e-3);
    const Scenario base = apply_overrides(Scenario{}, sets, "study");
    std::printf(
        "| dt (s) | runs | speed mean (m/s) | speed sd | delta speed vs previous | period-1 runs | delta_com_z (mm) | "
        "delta_pitch (deg) | mean_pitch (deg) | front/mid/rear dtheta (deg) |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
    double prev = NAN;
    for (double dt : dts) {
      std::vector<Metrics> res(runs);
      std::vector<std::thread> pool;
      for (int r = 0; r < runs; ++r)
        pool.emplace_back([&, r] {
          Scenario s = apply_overrides(base, {{"simulation.dt", dt}, {"simulation.seed", r + 1}}, "study");
          res[r] = run_scenario(s).metrics;
        });
      for (auto& t : pool) t.join();
      double sum = 0, sum2 = 0, dz = 0, dp = 0, mp = 0, tf = 0, tm = 0, tr = 0;
      int p1 = 0, ok = 0;
      for (const Metrics& m : res) {
        if (m.status != "ok") continue;
        ++ok;
        sum += m.speed;
        sum2 += m.speed * m.speed;
        dz += m.delta_com_z;
        dp += m.delta_pitch;
        mp += m.mean_pitch;
        tf += m.delta_theta_front;
        tm += m.delta_theta_middle;
        tr += m.delta_theta_rear;
        p1 += m.period1;
      }
      const double mean = sum / ok, sd = std::sqrt(std::max(0.0, sum2 / ok - mean * mean));
      std::printf("| %.3g | %d ok of %d | %.4f | %.4f | %s | %d | %.2f | %.2f | %.2f | %.1f / %.1f / %.1f |\n", dt, ok,
                  runs, mean, sd,
                  std::isnan(prev) ? "-" : (std::to_string(100.0 * (mean - prev) / prev).substr(0, 5) + " %").c_str(),
                  p1, 1e3 * dz / ok, dp / ok, mp / ok, tf / ok, tm / ok, tr / ok);
      std::fflush(stdout);
      prev = mean;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sprawl_timestep_study: %s\n", e.what());
    return 2;
  }
}
