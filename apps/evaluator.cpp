#include "apps/evaluator.h"

#include "apps/commands.h"
#include "core/metrics.h"
#include "core/scenario_io.h"
#include "apps/stability.h"
#include "physics_bullet/run.h"

namespace sprawl::cli {

void check_study_responses(const doe::Study& study, const std::string& file) {
  for (std::size_t i = 0; i < study.responses.size(); ++i) {
    const std::string& name = study.responses[i].name;
    // The evaluator reports these two as the run's status, not as responses.
    if (name == "status" || name == "failure_reason") continue;
    check_metric_name(name, file, "responses[" + std::to_string(i) + "]");
  }
}

doe::Evaluator make_simulation_evaluator(const std::string& base_design) {
  std::string source;
  const Scenario base = resolve_design(base_design, {}, &source);
  return [base, source](const doe::RunRequest& request) {
    std::vector<std::pair<std::string, Json>> sets;
    for (auto it = request.set.begin(); it != request.set.end(); ++it) sets.emplace_back(it.key(), *it);
    sets.emplace_back("simulation.seed", static_cast<int>(request.seed % 2147483647ULL));
    const Scenario s = apply_overrides(base, sets, source + " (run " + std::to_string(request.run_index) + ")");
    const RunResult r = run_scenario(s);
    doe::RunRecord rec;
    const nlohmann::ordered_json summary = run_summary(r, s);
    for (auto it = summary.begin(); it != summary.end(); ++it) {
      if (it.key() == "units" || it.key() == "status" || it.key() == "failure_reason") continue;
      if (it->is_number() || it->is_boolean() || it->is_null()) rec.responses[it.key()] = *it;
    }
    if (s.simulation.stability && r.metrics.status == "ok") {
      const nlohmann::ordered_json stab = stability_summary(s, 1);
      for (auto it = stab.begin(); it != stab.end(); ++it)
        if (it->is_number() || it->is_null()) rec.responses[it.key()] = *it;
    }
    const std::string& st = r.metrics.status;
    if (st == "ok") {
      rec.status = "ok";
    } else if (st == "nose_dive" || st == "flip" || st == "backward" || st == "stall") {
      rec.status = "unstable";
    } else if (st == "nonfinite") {
      rec.status = "nonfinite";
    } else if (st == "timeout") {
      rec.status = "timeout";
    } else {
      rec.status = "failed";
    }
    if (st != "ok") rec.failure_reason = st + ": " + r.metrics.failure_reason;
    return rec;
  };
}

doe::PathValidator scenario_path_validator() {
  return [](const std::string& path) { check_parameter_path(path, "study"); };
}

}  // namespace sprawl::cli
