#include "identify/measured.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "core/error.h"
#include "core/json_io.h"
#include "core/metrics.h"
#include "core/scenario_io.h"

namespace sprawl::identify {
namespace {

void only_keys(const nlohmann::json& j, const std::string& file, const std::string& where,
               std::initializer_list<const char*> keys) {
  if (!j.is_object()) throw InputError(file, where.empty() ? "(top level)" : where, "expected a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; }))
      throw InputError(file, excerpt_text(where.empty() ? it.key() : where + "." + it.key(), kMaxKeyShown),
                       "unknown key");
}

double number(const nlohmann::json& j, const std::string& file, const std::string& key) {
  if (!j.is_number() || !std::isfinite(j.get<double>()))
    throw InputError(file, key, "got " + excerpt(j) + ", expected a finite number");
  return j.get<double>();
}

std::string optional_string(const nlohmann::json& j, const char* key, const std::string& file,
                            const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end()) return "";
  if (!it->is_string())
    throw InputError(file, where.empty() ? key : where + "." + key, "got " + excerpt(*it) + ", expected a string");
  return it->get<std::string>();
}

}  // namespace

const Experiment* MeasuredData::find(const std::string& id) const {
  for (const Experiment& e : experiments)
    if (e.id == id) return &e;
  return nullptr;
}

MeasuredData load_measured(const std::string& path, const std::vector<std::string>& known_metrics) {
  return parse_measured(load_json_file(path, "measured-data file"), path, known_metrics);
}

MeasuredData parse_measured(const nlohmann::json& j, const std::string& path,
                            const std::vector<std::string>& known_metrics) {
  only_keys(j, path, "", {"name", "source", "sigma_note", "experiments"});
  MeasuredData d;
  d.name = optional_string(j, "name", path, "");
  d.source = optional_string(j, "source", path, "");
  optional_string(j, "sigma_note", path, "");
  if (!j.contains("experiments") || !j["experiments"].is_array() || j["experiments"].empty())
    throw InputError(path, "experiments", "expected a non-empty list of experiments");
  const nlohmann::json& list = j["experiments"];
  for (std::size_t i = 0; i < list.size(); ++i) {
    const nlohmann::json& ej = list[i];
    const std::string where = "experiments[" + std::to_string(i) + "]";
    only_keys(ej, path, where, {"id", "conditions", "observations", "series", "note"});
    Experiment e;
    if (!ej.contains("id") || !ej["id"].is_string()) throw InputError(path, where + ".id", "expected a string id");
    e.id = ej["id"].get<std::string>();
    if (d.find(e.id)) throw InputError(path, where + ".id", "duplicate experiment id '" + e.id + "'");
    if (ej.contains("conditions") && !ej["conditions"].is_object())
      throw InputError(path, where + ".conditions", "expected an object of path: value");
    const nlohmann::json conditions = ej.value("conditions", nlohmann::json::object());
    for (auto it = conditions.begin(); it != conditions.end(); ++it) {
      check_parameter_path(it.key(), path + " " + where + ".conditions");
      e.conditions.emplace_back(it.key(), *it);
    }
    optional_string(ej, "note", path, where);
    if (!ej.contains("observations") || !ej["observations"].is_object() || ej["observations"].empty())
      throw InputError(path, where + ".observations", "expected an object of observations");
    const nlohmann::json& observations = ej["observations"];
    for (auto it = observations.begin(); it != observations.end(); ++it) {
      const std::string key = where + ".observations." + it.key();
      // Checked here, before any simulation: an unknown name would count as a failed metric
      // (z = 100) in every cost. Empty `known_metrics`: the run-summary metrics.
      if (known_metrics.empty())
        check_metric_name(it.key(), path, where + ".observations");
      else if (std::find(known_metrics.begin(), known_metrics.end(), it.key()) == known_metrics.end())
        throw InputError(path, key, "unknown metric (see the keys of `sprawl simulate`'s summary)");
      only_keys(*it, path, key, {"value", "sigma", "note"});
      optional_string(*it, "note", path, key);
      Observation o;
      o.name = it.key();
      o.value = number(it->value("value", nlohmann::json()), path, key + ".value");
      o.sigma = number(it->value("sigma", nlohmann::json()), path, key + ".sigma");
      if (!(o.sigma > 0)) throw InputError(path, key + ".sigma", "expected a positive number");
      e.observations.push_back(o);
    }
    d.experiments.push_back(std::move(e));
  }
  return d;
}

std::vector<double> z_scores(const nlohmann::json& summary, const Experiment& e) {
  std::vector<double> z;
  for (const Observation& o : e.observations) {
    const auto it = summary.find(o.name);
    if (it == summary.end() || !it->is_number()) {
      z.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    z.push_back((it->get<double>() - o.value) / o.sigma);
  }
  return z;
}

double misfit(const nlohmann::json& summary, const Experiment& e) {
  double sum = 0;
  for (double z : z_scores(summary, e)) {
    if (!std::isfinite(z)) return std::numeric_limits<double>::infinity();
    sum += z * z;
  }
  return sum;
}

ExperimentPlan parse_experiment_plan(const nlohmann::json& spec, const std::string& f) {
  if (!spec.is_object()) throw InputError(f, "(top level)", "got " + excerpt(spec) + ", expected a JSON object");
  for (auto it = spec.begin(); it != spec.end(); ++it)
    if (it.key() != "experiments" && it.key() != "observables" && it.key() != "simulation" && it.key() != "name")
      throw InputError(f, excerpt_text(it.key(), kMaxKeyShown),
                       "unknown key (expected experiments, observables, simulation, name)");
  if (!spec.contains("experiments") || !spec["experiments"].is_array() || spec["experiments"].empty())
    throw InputError(f, "experiments", "expected a non-empty list of {\"id\", \"conditions\"}");
  if (!spec.contains("observables") || !spec["observables"].is_array() || spec["observables"].empty())
    throw InputError(f, "observables", "expected a non-empty list of run-summary metric names");
  ExperimentPlan plan;
  for (std::size_t i = 0; i < spec["observables"].size(); ++i) {
    const nlohmann::json& o = spec["observables"][i];
    const std::string key = "observables[" + std::to_string(i) + "]";
    if (!o.is_string()) throw InputError(f, key, "got " + excerpt(o) + ", expected a run-summary metric name");
    // A trace name without its bin ("trace_pitch") stands for all its bins (`sprawl synth`).
    int trace = 0, bin = 0;
    if (!parse_trace_metric(o.get<std::string>(), &trace, &bin)) check_metric_name(o.get<std::string>(), f, key);
    plan.observables.push_back(o.get<std::string>());
  }
  if (spec.contains("name")) {
    if (!spec["name"].is_string()) throw InputError(f, "name", "got " + excerpt(spec["name"]) + ", expected a string");
    plan.name = spec["name"].get<std::string>();
  }
  if (spec.contains("simulation")) {
    const nlohmann::json& sim = spec["simulation"];
    if (!sim.is_object()) throw InputError(f, "simulation", "got " + excerpt(sim) + ", expected an object");
    for (auto it = sim.begin(); it != sim.end(); ++it) {
      check_parameter_path("simulation." + it.key(), f + " simulation");
      plan.simulation.emplace_back("simulation." + it.key(), *it);
    }
  }
  for (std::size_t i = 0; i < spec["experiments"].size(); ++i) {
    const nlohmann::json& e = spec["experiments"][i];
    const std::string where = "experiments[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("id") || !e["id"].is_string())
      throw InputError(f, where + ".id", "got " + excerpt(e) + ", expected an object with a string id");
    for (auto it = e.begin(); it != e.end(); ++it)
      if (it.key() != "id" && it.key() != "conditions" && it.key() != "note")
        throw InputError(f, where + "." + excerpt_text(it.key(), kMaxKeyShown),
                         "unknown key (expected id, conditions, note)");
    ExperimentPlan::Entry entry;
    entry.id = e["id"].get<std::string>();
    if (e.contains("conditions")) {
      if (!e["conditions"].is_object())
        throw InputError(f, where + ".conditions",
                         "got " + excerpt(e["conditions"]) + ", expected an object of path: value");
      for (auto it = e["conditions"].begin(); it != e["conditions"].end(); ++it)
        check_parameter_path(it.key(), f + " " + where + ".conditions");
      entry.conditions = e["conditions"];
    }
    plan.experiments.push_back(entry);
  }
  return plan;
}

}  // namespace sprawl::identify
