#include "physics_bullet/run.h"

#include <chrono>

#include "core/robot_model.h"
#include "physics_bullet/robot_sim.h"

namespace sprawl {

MetricsOptions metrics_options(const Scenario& s) {
  MetricsOptions o;
  o.transient = s.simulation.transient;
  o.analysis_strides = s.simulation.analysis_strides;
  o.phase_bins = s.simulation.phase_bins;
  return o;
}

RunResult run_scenario(const Scenario& s) {
  RunResult r;
  const auto start = std::chrono::steady_clock::now();
  r.trajectory = simulate(compile_model(s));
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.metrics = compute_metrics(r.trajectory, metrics_options(s));
  return r;
}

nlohmann::ordered_json run_summary(const RunResult& r, const Scenario& s) {
  nlohmann::ordered_json j = metrics_to_json(r.metrics);
  nlohmann::ordered_json units = j.contains("units") ? j["units"] : nlohmann::ordered_json::object();
  j.erase("units");
  j["steps"] = r.trajectory.steps;
  j["dt"] = s.simulation.dt;
  j["duration"] = r.trajectory.end_time;
  j["wall_time_s"] = r.wall_time_s;
  for (const auto& [key, unit] : kRunSummaryUnits) units[key] = unit;
  j["units"] = units;
  return j;
}

}  // namespace sprawl
