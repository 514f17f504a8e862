// Measured data (docs/architecture.md "Measured dataset"): experiments, each with conditions (parameter
// paths set) and observations (metric name, value, sigma). Used as calibration targets
// (`sprawl score`) and by the explain workflow.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace sprawl::identify {

struct Observation {
  std::string name;  // a run-summary metric
  double value = 0;
  double sigma = 0;  // > 0
};

struct Experiment {
  std::string id;
  std::vector<std::pair<std::string, nlohmann::json>> conditions;  // path -> value, in file order
  std::vector<Observation> observations;
};

struct MeasuredData {
  std::string name, source;
  std::vector<Experiment> experiments;
  const Experiment* find(const std::string& id) const;
};

// Strict: unknown keys, a non-positive sigma, an unknown metric name (checked against
// `known_metrics` when it is not empty) or an unknown condition path are InputErrors.
MeasuredData load_measured(const std::string& path, const std::vector<std::string>& known_metrics);
// The same checks on JSON already read (`path` names it in messages).
MeasuredData parse_measured(const nlohmann::json& j, const std::string& path,
                            const std::vector<std::string>& known_metrics);

// An experiments file (docs/architecture.md "Experiments file"; `sprawl synth`): which
// experiments to simulate and which observables to record, read and checked in full before the
// first simulation (unknown keys, a non-string id, conditions that are not an object of parameter
// paths, an observable that is not a run-summary metric nor a trace name such as "trace_pitch",
// which stands for all its bins trace_pitch_<k> (core/metrics.h), a `simulation` that is not an object).
struct ExperimentPlan {
  struct Entry {
    std::string id;
    nlohmann::json conditions = nlohmann::json::object();  // parameter path -> value
  };
  std::string name = "synthetic";
  std::vector<std::string> observables;
  std::vector<std::pair<std::string, nlohmann::json>> simulation;  // "simulation.<key>" -> value
  std::vector<Entry> experiments;
};
ExperimentPlan parse_experiment_plan(const nlohmann::json& spec, const std::string& path);

// z-scores (simulated - value) / sigma of one experiment's observations against a run summary;
// a metric that is null or missing in the summary gives NaN.
std::vector<double> z_scores(const nlohmann::json& summary, const Experiment& e);
// Sum of squared z-scores; +inf if any is NaN (the run did not produce the metric).
double misfit(const nlohmann::json& summary, const Experiment& e);

}  // namespace sprawl::identify
