// sprawl optimize SPEC: NLopt over the simulator (optimize/optimizer.h), with an optional misfit
// response against measured data so that calibration is an optimization too.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "apps/api.h"
#include "apps/commands.h"
#include "apps/evaluator.h"
#include "report/figures.h"
#include "identify/measured.h"
#include "core/metrics.h"
#include "optimize/optimizer.h"
#ifdef SPRAWL_WITH_MPI
#include "mpi/distributed.h"
#endif

namespace sprawl::cli {
namespace {

struct OptimizeArgs {
  std::string spec, out = "optimize_out", measured, experiment;
  int jobs = 0;
  bool quiet = false;
} g_opt;
CLI::App* g_opt_cmd = nullptr;

// Adds "misfit" (sum of squared z-scores against one measured experiment) to every record.
doe::Evaluator with_misfit(doe::Evaluator inner, const identify::Experiment& e) {
  return [inner, e](const doe::RunRequest& r) {
    doe::RunRecord rec = inner(r);
    const double m = identify::misfit(rec.responses, e);
    rec.responses["misfit"] = std::isfinite(m) ? nlohmann::ordered_json(m) : nlohmann::ordered_json(nullptr);
    return rec;
  };
}

// The convergence figure (report/figures.h); a gnuplot that is missing or fails costs the figure only.
void convergence_figure(const opt::Result& result, const opt::Spec& spec, const std::string& dir) {
  const std::string gp = dir + "/convergence.gp";
  try {
    if (!plot::convergence_figure(result.history.value("rows", nlohmann::ordered_json::array()),
                                  {spec.name, spec.algorithm, spec.objective, spec.maximize}, dir))
      std::cerr << "sprawl optimize: " << (result.found ? "no feasible point" : opt::not_found_text(result))
                << ", so no convergence figure (the points are in " << dir << "/convergence.dat)\n";
  } catch (const std::runtime_error& e) {
    std::cerr << "sprawl optimize: no convergence figure (" << e.what() << "); " << gp << " is kept\n";
  }
}

}  // namespace
}  // namespace sprawl::cli

namespace sprawl::api {

nlohmann::ordered_json optimize(const std::string& spec_file, const OptimizeOptions& o) {
  using namespace cli;
  // The uncertainty's nominal values come from the design the runs start from, as the CLI resolves it.
  const opt::Spec spec = opt::load_spec(spec_file, scenario_path_validator(), [](const std::string& design) {
    return api::resolve_design(design, {}, nullptr);
  });
  // An explicit uncertain interval that misses the design's own value: said even with --quiet, once
  // (by rank 0 under MPI, as the rest of the output).
  bool root = true;
#ifdef SPRAWL_WITH_MPI
  root = !mpi::is_worker();
#endif
  if (root)
    for (const std::string& w : spec.uncertainty.warnings) std::cerr << "sprawl optimize: warning: " << w << "\n";
  // Every response name checked before the first run ("misfit" is added with --measured).
  const auto check_name = [&](const std::string& name, const std::string& key) {
    if (name == "misfit" && !o.measured.empty()) return;
    if (name == opt::kStableFraction && spec.uncertainty.enabled)
      return;  // the robust record's (optimize/uncertainty.h)
    check_metric_name(name, spec_file, key);
  };
  check_name(spec.response, "objective");  // a statistic's response (speed of speed_mean) is the run's
  for (std::size_t i = 0; i < spec.constraints.size(); ++i)
    check_name(spec.constraints[i].response, "constraints[" + std::to_string(i) + "].response");
  doe::Evaluator evaluate = make_simulation_evaluator(spec.base_design);
  if (!o.measured.empty()) {
    // The evaluator keeps its own copy of the experiment.
    const identify::MeasuredData data = identify::load_measured(o.measured, {});
    const identify::Experiment* e = o.experiment.empty() ? &data.experiments.front() : data.find(o.experiment);
    if (!e) throw InputError(o.measured, "--experiment", "no experiment '" + o.experiment + "'");
    evaluate = with_misfit(evaluate, *e);
  }
  opt::Options options;
  options.jobs = o.jobs;
  options.quiet = o.quiet;
  options.out_dir = o.out_dir;
#ifdef SPRAWL_WITH_MPI
  // Rank 0 searches and writes; the other ranks only evaluate the points it sends them.
  const std::optional<opt::Result> distributed =
      mpi::size() > 1 ? mpi::optimize(spec, evaluate, options) : std::nullopt;
  if (mpi::is_worker()) return nlohmann::ordered_json();  // null: a worker rank reports nothing
  const opt::Result result = distributed ? *distributed : opt::optimize(spec, evaluate, options);
#else
  const opt::Result result = opt::optimize(spec, evaluate, options);
#endif
  nlohmann::ordered_json summary = opt::to_json(result);
  if (spec.uncertainty.enabled) {
    summary["warnings"] = spec.uncertainty.warnings;
    // Robust design: the optimum and the nominal optimum on fresh samples, not used in the search.
    if (!o.quiet)
      std::cerr << "sprawl optimize: re-evaluating on " << spec.uncertainty.fresh_samples << " fresh samples\n";
    const nlohmann::ordered_json report = opt::robust_report(spec, result, evaluate, o.jobs);
    for (auto it = report.begin(); it != report.end(); ++it) summary["robust"][it.key()] = *it;
  }
  if (result.found) {
    std::string source;
    std::vector<std::string> sets;
    // The design as the best point was run: its overrides, the spec's simulation settings and
    // the run's seed (which matters when simulation.perturbation > 0), so simulate reproduces it.
    for (auto it = result.best_set.begin(); it != result.best_set.end(); ++it)
      sets.push_back(it.key() + "=" + it->dump());
    for (auto it = spec.simulation.begin(); it != spec.simulation.end(); ++it)
      sets.push_back("simulation." + it.key() + "=" + it->dump());
    const auto& rows = result.history["rows"];
    if (result.best_index >= 0 && static_cast<std::size_t>(result.best_index) < rows.size())
      sets.push_back("simulation.seed=" +
                     std::to_string(rows[result.best_index]["seed"].get<std::uint64_t>() % 2147483647ULL));
    const Scenario best = cli::resolve_design(spec.base_design, sets, &source);
    write_output(o.out_dir + "/best_design.json", scenario_to_json(best).dump(2) + "\n");
    summary["best_design"] = o.out_dir + "/best_design.json";
  }
  write_output(o.out_dir + "/result.json", summary.dump(2) + "\n");
  convergence_figure(result, spec, o.out_dir);
  if (!o.quiet)
    std::cerr << "sprawl optimize: " << result.nlopt_code << " (" << result.stop_reason << "), " << result.points
              << " points, " << result.simulated << " simulated"
              << (result.validation.is_null() ? std::string()
                                              : ", " + std::to_string(result.validation_runs) + " validation runs")
              << "; "
              << (result.found ? "best " + spec.objective + " = " + std::to_string(result.best_objective) +
                                     ", design in " + o.out_dir + "/best_design.json"
                               : opt::not_found_text(result))
              << "\n";
  return summary;
}

}  // namespace sprawl::api

namespace sprawl::cli {
namespace {

int run_optimize() {
  api::OptimizeOptions options;
  options.out_dir = g_opt.out;
  options.jobs = g_opt.jobs;
  options.quiet = g_opt.quiet;
  options.measured = g_opt.measured;
  options.experiment = g_opt.experiment;
  const nlohmann::ordered_json summary = api::optimize(g_opt.spec, options);
  if (!summary.is_null()) std::cout << summary.dump(2) << "\n";  // null on MPI worker ranks
  return 0;
}

}  // namespace

void register_optimize_commands(CLI::App& app) {
  g_opt_cmd = app.add_subcommand("optimize",
                                 "NLopt search of a design space over the simulator: history, best "
                                 "design file, convergence figure; resumes from DIR/evaluations.jsonl");
  g_opt_cmd->add_option("SPEC", g_opt.spec, "optimize spec (JSON, docs/optimize.md)")->required();
  g_opt_cmd->add_option("--out", g_opt.out, "output directory")->capture_default_str();
  g_opt_cmd->add_option("--jobs", g_opt.jobs, "parallel searches for MULTISTART (0: one per hardware thread)")
      ->check(CLI::NonNegativeNumber);
  g_opt_cmd->add_flag("--quiet", g_opt.quiet, "no progress on stderr");
  g_opt_cmd->add_option("--measured", g_opt.measured,
                        "measured data: adds the response 'misfit' (sum of squared z-scores) to every evaluation");
  g_opt_cmd->add_option("--experiment", g_opt.experiment, "experiment id in --measured (default: the first)");
}

int run_optimize_commands() { return g_opt_cmd->parsed() ? run_optimize() : -1; }

}  // namespace sprawl::cli
