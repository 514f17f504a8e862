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
#include "apps/plot.h"
#include "core/measured.h"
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
doe::Evaluator with_misfit(doe::Evaluator inner, const Experiment& e) {
  return [inner, e](const doe::RunRequest& r) {
    doe::RunRecord rec = inner(r);
    const double m = misfit(rec.responses, e);
    rec.responses["misfit"] = std::isfinite(m) ? nlohmann::ordered_json(m) : nlohmann::ordered_json(nullptr);
    return rec;
  };
}

// Convergence figure: every feasible objective value and the best so far against evaluation.
void convergence_figure(const opt::Result& result, const opt::Spec& spec, const std::string& dir) {
  const std::string dat = dir + "/convergence.dat", gp = dir + "/convergence.gp";
  std::ofstream d(dat);
  d << "# evaluation objective feasible best_so_far (" << spec.objective << ")\n";
  bool have = false;
  double best = 0;
  int i = 0;
  for (const auto& row : result.history.value("rows", nlohmann::ordered_json::array())) {
    const bool feasible = row.value("feasible", false);
    const auto& obj = row.contains("objective") ? row["objective"] : nlohmann::ordered_json();
    if (feasible && obj.is_number()) {
      const double v = obj.get<double>();
      if (!have || (spec.maximize ? v > best : v < best)) best = v;
      have = true;
    }
    d << i++ << " " << (obj.is_number() ? obj.dump() : "NaN") << " " << (feasible ? 1 : 0) << " "
      << (have ? std::to_string(best) : "NaN") << "\n";
  }
  d.close();
  if (!have) {
    // Nothing to draw (gnuplot would fail on an all-NaN column): say so instead of "gnuplot failed".
    std::cerr << "sprawl optimize: no feasible point, so no convergence figure (the points are in " << dat << ")\n";
    return;
  }
  // SCREEN+<local>: a dashed line where the screen (rows of start -1) ends, and one where its
  // surrogate phase (rows of start -2, right after the screen's) ends.
  int screen_rows = 0, surrogate_rows = 0;
  for (const auto& row : result.history.value("rows", nlohmann::ordered_json::array())) {
    screen_rows += row.value("start", 0) == -1;
    surrogate_rows += row.value("start", 0) == -2;
  }
  std::ostringstream g;
  const auto divider = [&](int at, const std::string& label, double height, const char* justify) {
    g << "set arrow from " << at - 0.5 << ", graph 0 to " << at - 0.5 << ", graph 1 nohead dt 2 lc rgb 'gray40'\n"
      << "set label " << plot::gnuplot_string(label) << " at " << at - 0.5 << ", graph " << height << " " << justify
      << " front\n";
  };
  if (screen_rows > 0 && surrogate_rows > 0) {
    divider(screen_rows, "screen | surrogate", 0.97, "center");
    // Near the right edge (the local searches may have little or no budget) the label ends at its line.
    const bool near_end = screen_rows + surrogate_rows > 0.8 * i;
    divider(screen_rows + surrogate_rows, "surrogate | local searches", 0.92, near_end ? "right" : "center");
  } else if (screen_rows > 0) {
    divider(screen_rows, "screen | local searches", 0.97, "center");
  }
  g << plot::gnuplot_terminal("convergence.png", 900, 560) << "set title "
    << plot::gnuplot_string(spec.name + ": " + spec.algorithm + ", " + (spec.maximize ? "maximize " : "minimize ") +
                            spec.objective)
    << "\nset xlabel 'evaluation'\nset ylabel " << plot::gnuplot_string(spec.objective) << "\nset grid\n"
    << "set key bottom right\n"
    << "plot 'convergence.dat' using 1:($3==1?$2:1/0) with points pt 7 ps 0.6 lc rgb '#1f77b4' title 'feasible', \\\n"
    << "     'convergence.dat' using 1:($3==0?$2:1/0) with points pt 2 ps 0.6 lc rgb '#d62728' title 'infeasible', \\\n"
    << "     'convergence.dat' using 1:4 with steps lw 2 lc rgb 'black' title 'best feasible so far'\n";
  try {
    plot::run_gnuplot(gp, g.str(), dir + "/convergence.png");
  } catch (const std::runtime_error& e) {
    std::cerr << "sprawl optimize: no convergence figure (" << e.what() << "); " << gp << " is kept\n";
  }
}

}  // namespace
}  // namespace sprawl::cli

namespace sprawl::api {

nlohmann::ordered_json optimize(const std::string& spec_file, const OptimizeOptions& o) {
  using namespace cli;
  const opt::Spec spec = opt::load_spec(spec_file, scenario_path_validator());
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
    const MeasuredData data = load_measured(o.measured, {});
    const Experiment* e = o.experiment.empty() ? &data.experiments.front() : data.find(o.experiment);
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
              << " points, " << result.simulated << " simulated; "
              << (result.found ? "best " + spec.objective + " = " + std::to_string(result.best_objective) +
                                     ", design in " + o.out_dir + "/best_design.json"
                               : std::string("no feasible point"))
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
