// sprawl synth DESIGN [--set ...] --experiments FILE [--noise REL] [--seed N] --out FILE:
// measured data simulated from a "truth" design (docs/architecture.md "Experiments file" -> "Measured
// dataset"), each observation with seeded Gaussian noise of standard deviation REL x |value|,
// its sigma set to that standard deviation (or, with --noise 0, to 1e-9 x max(|value|, 1)).
// An observable "trace_<name>" (a phase-averaged trace, core/metrics.h; the run needs
// simulation.phase_bins > 0) records its N bins trace_<name>_<k>, each with the standard deviation
// REL x max(max - min of the trace over its bins, the trace's range_floor): a trace crosses zero,
// so REL x |value| would be no noise where it does. The experiment's conditions then carry
// simulation.phase_bins, so that `sprawl explain` and `sprawl score` simulate the same bins.
// The explain workflow's tests hide an effect in such data.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <random>

#include "apps/api.h"
#include "apps/commands.h"
#include "physics_bullet/run.h"
#include "core/json_io.h"
#include "identify/measured.h"
#include "core/metrics.h"

namespace sprawl::cli {
namespace {

api::SynthOptions g_synth;  // the command line
std::string g_synth_out;
CLI::App* g_synth_cmd = nullptr;

double normal_deviate(std::mt19937_64& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0;
  const double u2 = (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace
}  // namespace sprawl::cli

namespace sprawl::api {

nlohmann::ordered_json synth(const SynthOptions& o) {
  using namespace cli;
  const std::string& f = o.experiments;
  const identify::ExperimentPlan plan = identify::parse_experiment_plan(load_json_file(f, "experiments file"), f);
  if (!(o.noise >= 0)) throw InputError("--noise", "--noise", "expected a relative noise >= 0");

  std::string source;
  const Scenario truth = cli::resolve_design(o.design, o.sets, &source);
  std::vector<std::pair<std::string, Json>> sim_sets;
  for (const auto& [path, value] : plan.simulation) sim_sets.emplace_back(path, Json::parse(value.dump()));
  std::mt19937_64 rng(static_cast<std::uint64_t>(o.seed) * 0x9E3779B97F4A7C15ULL + 11);
  nlohmann::ordered_json out;
  out["name"] = plan.name;
  out["source"] = "sprawl synth: simulated from " + source + " with relative noise " + std::to_string(o.noise) +
                  ", seed " + std::to_string(o.seed);
  out["experiments"] = nlohmann::ordered_json::array();
  // Every experiment's scenario, checked before the first simulation.
  std::vector<Scenario> scenarios;
  for (std::size_t i = 0; i < plan.experiments.size(); ++i) {
    const std::string where = "experiments[" + std::to_string(i) + "]";
    std::vector<std::pair<std::string, Json>> sets = sim_sets;
    const nlohmann::json& conditions = plan.experiments[i].conditions;
    for (auto it = conditions.begin(); it != conditions.end(); ++it)
      sets.emplace_back(it.key(), Json::parse(it->dump()));
    scenarios.push_back(apply_overrides(truth, sets, f + " " + where));
    for (const std::string& name : plan.observables) {
      int trace = 0, bin = 0;
      if (parse_trace_metric(name, &trace, &bin) && scenarios.back().simulation.phase_bins == 0)
        throw InputError(f, "simulation.phase_bins",
                         "'" + name + "' is a phase-averaged trace: set simulation.phase_bins (" +
                             std::to_string(kMinPhaseBins) + " to " + std::to_string(kMaxPhaseBins) +
                             ") in the experiments file's simulation (" + where + " has 0)");
    }
  }
  for (std::size_t i = 0; i < plan.experiments.size(); ++i) {
    const identify::ExperimentPlan::Entry& e = plan.experiments[i];
    const std::string where = "experiments[" + std::to_string(i) + "]";
    const nlohmann::json& conditions = e.conditions;
    const Scenario& s = scenarios[i];
    const nlohmann::ordered_json summary = run_summary(run_scenario(s), s);
    nlohmann::ordered_json obs;
    nlohmann::json recorded_conditions = conditions;
    for (const std::string& name : plan.observables) {
      int trace = 0, bin = 0;
      if (parse_trace_metric(name, &trace, &bin) && bin < 0) {
        std::vector<double> v;
        for (int k = 0; k < s.simulation.phase_bins; ++k) {
          const std::string key = name + "_" + std::to_string(k);
          if (!summary.contains(key) || !summary[key].is_number())
            throw InputError(f, where,
                             "the truth run gave no value for '" + key + "' (status " +
                                 summary.value("status", std::string("?")) + ")");
          v.push_back(summary[key].get<double>());
        }
        const double range = *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
        const double scale = std::max(range, kTraces[trace].range_floor);
        const double sigma = o.noise > 0 ? o.noise * scale : 1e-9 * std::max(scale, 1.0);
        for (int k = 0; k < s.simulation.phase_bins; ++k) {
          const double x = v[static_cast<std::size_t>(k)];
          obs[name + "_" + std::to_string(k)] = {{"value", x + (o.noise > 0 ? sigma * normal_deviate(rng) : 0.0)},
                                                 {"sigma", sigma}};
        }
        recorded_conditions["simulation.phase_bins"] = s.simulation.phase_bins;
        continue;
      }
      if (!summary.contains(name))
        throw InputError(f, "observables", "'" + excerpt_text(name) + "' is not in this run's summary");
      if (!summary[name].is_number())
        throw InputError(f, where,
                         "the truth run gave no value for '" + name + "' (status " +
                             summary.value("status", std::string("?")) + ")");
      const double v = summary[name].get<double>();
      const double sigma = o.noise > 0 ? o.noise * std::abs(v) : 1e-9 * std::max(std::abs(v), 1.0);
      obs[name] = {{"value", v + (o.noise > 0 ? sigma * normal_deviate(rng) : 0.0)},
                   {"sigma", sigma > 0 ? sigma : 1e-12}};
    }
    out["experiments"].push_back({{"id", e.id}, {"conditions", recorded_conditions}, {"observations", obs}});
  }
  return out;
}

}  // namespace sprawl::api

namespace sprawl::cli {
namespace {

int run_synth() {
  write_output(g_synth_out, api::synth(g_synth).dump(2) + "\n");
  return 0;
}

}  // namespace

void register_synth_commands(CLI::App& app) {
  g_synth_cmd = app.add_subcommand("synth", "measured data simulated from a truth design, with seeded Gaussian noise");
  g_synth_cmd->add_option("DESIGN", g_synth.design, "the truth design (default: the shipped Sprawlita)");
  g_synth_cmd->add_option("--set", g_synth.sets, "PATH=VALUE override of the truth, repeatable");
  g_synth_cmd
      ->add_option("--experiments", g_synth.experiments,
                   "experiments file {experiments: [{id, conditions}], observables: [...], simulation}")
      ->required();
  g_synth_cmd->add_option("--noise", g_synth.noise, "relative noise (standard deviation / |value|)")
      ->capture_default_str();
  g_synth_cmd->add_option("--seed", g_synth.seed, "noise seed")->capture_default_str();
  g_synth_cmd->add_option("--out", g_synth_out, "write the measured dataset here (default: stdout)");
}

int run_synth_commands() { return g_synth_cmd->parsed() ? run_synth() : -1; }

}  // namespace sprawl::cli
