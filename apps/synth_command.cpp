// sprawl synth DESIGN [--set ...] --experiments FILE [--noise REL] [--seed N] --out FILE:
// measured data simulated from a "truth" design (docs/architecture.md "Experiments file" -> "Measured
// dataset"), each observation with seeded Gaussian noise of standard deviation REL x |value|,
// its sigma set to that standard deviation (or, with --noise 0, to 1e-9 x max(|value|, 1)).
// The explain workflow's tests hide an effect in such data.
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <random>

#include "apps/commands.h"
#include "physics_bullet/run.h"
#include "core/json_io.h"
#include "core/metrics.h"

namespace sprawl::cli {
namespace {

struct SynthArgs {
  std::string design, experiments, out;
  std::vector<std::string> sets;
  double noise = 0.02;
  int seed = 1;
} g_synth;
CLI::App* g_synth_cmd = nullptr;

double normal_deviate(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0;
  const double u2 = (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

int run_synth() {
  const nlohmann::json spec = load_json_file(g_synth.experiments, "experiments file");
  const std::string& f = g_synth.experiments;
  if (!spec.is_object()) throw InputError(f, "(top level)", "got " + excerpt(spec) + ", expected a JSON object");
  for (auto it = spec.begin(); it != spec.end(); ++it)
    if (it.key() != "experiments" && it.key() != "observables" && it.key() != "simulation" && it.key() != "name")
      throw InputError(f, excerpt_text(it.key(), kMaxKeyShown), "unknown key (expected experiments, observables, simulation, name)");
  if (!spec.contains("experiments") || !spec["experiments"].is_array() || spec["experiments"].empty())
    throw InputError(f, "experiments", "expected a non-empty list of {\"id\", \"conditions\"}");
  if (!spec.contains("observables") || !spec["observables"].is_array() || spec["observables"].empty())
    throw InputError(f, "observables", "expected a non-empty list of run-summary metric names");
  // Every name checked before the first simulation.
  for (std::size_t i = 0; i < spec["observables"].size(); ++i) {
    const nlohmann::json& o = spec["observables"][i];
    const std::string key = "observables[" + std::to_string(i) + "]";
    if (!o.is_string()) throw InputError(f, key, "got " + excerpt(o) + ", expected a run-summary metric name");
    check_metric_name(o.get<std::string>(), f, key);
  }
  if (spec.contains("name") && !spec["name"].is_string())
    throw InputError(f, "name", "got " + excerpt(spec["name"]) + ", expected a string");
  for (std::size_t i = 0; i < spec["experiments"].size(); ++i) {
    const nlohmann::json& e = spec["experiments"][i];
    const std::string where = "experiments[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("id") || !e["id"].is_string())
      throw InputError(f, where + ".id", "got " + excerpt(e) + ", expected an object with a string id");
    if (e.contains("conditions") && !e["conditions"].is_object())
      throw InputError(f, where + ".conditions", "got " + excerpt(e["conditions"]) + ", expected an object of path: value");
    for (auto it = e.begin(); it != e.end(); ++it)
      if (it.key() != "id" && it.key() != "conditions" && it.key() != "note")
        throw InputError(f, where + "." + excerpt_text(it.key(), kMaxKeyShown), "unknown key (expected id, conditions, note)");
  }
  if (!(g_synth.noise >= 0)) throw InputError("--noise", "--noise", "expected a relative noise >= 0");

  std::string source;
  const Scenario truth = resolve_design(g_synth.design, g_synth.sets, &source);
  std::vector<std::pair<std::string, Json>> sim_sets;
  if (spec.contains("simulation")) {
    if (!spec["simulation"].is_object()) throw InputError(f, "simulation", "expected an object");
    for (auto it = spec["simulation"].begin(); it != spec["simulation"].end(); ++it)
      sim_sets.emplace_back("simulation." + it.key(), *it);
  }
  std::mt19937_64 rng(static_cast<std::uint64_t>(g_synth.seed) * 0x9E3779B97F4A7C15ULL + 11);
  nlohmann::ordered_json out;
  out["name"] = spec.value("name", std::string("synthetic"));
  out["source"] = "sprawl synth: simulated from " + source + " with relative noise " + std::to_string(g_synth.noise) +
                  ", seed " + std::to_string(g_synth.seed);
  out["experiments"] = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < spec["experiments"].size(); ++i) {
    const nlohmann::json& e = spec["experiments"][i];
    const std::string where = "experiments[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("id") || !e["id"].is_string())
      throw InputError(f, where + ".id", "expected an object with a string id");
    std::vector<std::pair<std::string, Json>> sets = sim_sets;
    const nlohmann::json conditions = e.value("conditions", nlohmann::json::object());
    for (auto it = conditions.begin(); it != conditions.end(); ++it) sets.emplace_back(it.key(), *it);
    const Scenario s = apply_overrides(truth, sets, f + " " + where);
    const nlohmann::ordered_json summary = run_summary(run_scenario(s), s);
    nlohmann::ordered_json obs;
    for (const auto& name_json : spec["observables"]) {
      const std::string name = name_json.get<std::string>();
      if (!summary.contains(name)) throw InputError(f, "observables", "'" + excerpt_text(name) + "' is not in this run's summary");
      if (!summary[name].is_number())
        throw InputError(f, where, "the truth run gave no value for '" + name + "' (status " +
                                       summary.value("status", std::string("?")) + ")");
      const double v = summary[name].get<double>();
      const double sigma = g_synth.noise > 0 ? g_synth.noise * std::abs(v) : 1e-9 * std::max(std::abs(v), 1.0);
      obs[name] = {{"value", v + (g_synth.noise > 0 ? sigma * normal_deviate(rng) : 0.0)},
                   {"sigma", sigma > 0 ? sigma : 1e-12}};
    }
    out["experiments"].push_back({{"id", e["id"]}, {"conditions", conditions}, {"observations", obs}});
  }
  write_output(g_synth.out, out.dump(2) + "\n");
  return 0;
}

}  // namespace

void register_synth_commands(CLI::App& app) {
  g_synth_cmd = app.add_subcommand("synth", "measured data simulated from a truth design, with seeded Gaussian noise");
  g_synth_cmd->add_option("DESIGN", g_synth.design, "the truth design (default: the shipped Sprawlita)");
  g_synth_cmd->add_option("--set", g_synth.sets, "PATH=VALUE override of the truth, repeatable");
  g_synth_cmd->add_option("--experiments", g_synth.experiments,
                          "experiments file {experiments: [{id, conditions}], observables: [...], simulation}")
      ->required();
  g_synth_cmd->add_option("--noise", g_synth.noise, "relative noise (standard deviation / |value|)")
      ->capture_default_str();
  g_synth_cmd->add_option("--seed", g_synth.seed, "noise seed")->capture_default_str();
  g_synth_cmd->add_option("--out", g_synth.out, "write the measured dataset here (default: stdout)");
}

int run_synth_commands() { return g_synth_cmd->parsed() ? run_synth() : -1; }

}  // namespace sprawl::cli
