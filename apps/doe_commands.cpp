// sprawl doe STUDY, sprawl analyze RESULTS.
#include <fstream>
#include <iostream>
#include <thread>

#include "apps/api.h"
#include "apps/commands.h"
#include "apps/evaluator.h"
#include "report/plot.h"
#include "core/json_io.h"
#include "doe/doe.h"
#ifdef SPRAWL_WITH_MPI
#include "mpi/distributed.h"
#endif

namespace sprawl::cli {
namespace {

struct DoeArgs {
  std::string study, out = "study_out";
  int jobs = 0;
  bool quiet = false;
} g_doe;

struct AnalyzeArgs {
  std::string results, out, speed = "speed";
} g_analyze;

struct PlotArgs {
  std::string results, figure, out;
} g_plot;

CLI::App* g_plot_cmd = nullptr;
CLI::App* g_doe_cmd = nullptr;
CLI::App* g_analyze_cmd = nullptr;

int run_doe() {
#ifdef SPRAWL_WITH_MPI
  if (mpi::size() > 1) {  // rank 0 journals and writes; the other ranks only compute
    const doe::Study study = doe::load_study(g_doe.study, scenario_path_validator());
    check_study_responses(study, g_doe.study);
    const doe::Evaluator evaluate = make_simulation_evaluator(study.base_design);
    doe::RunOptions options;
    options.jobs = g_doe.jobs;
    options.quiet = g_doe.quiet;
    options.out_dir = g_doe.out;
    if (!g_doe.quiet && !mpi::is_worker())
      std::cerr << "sprawl doe: " << study.name << ", " << study.runs() << " runs on " << mpi::size() << " ranks x "
                << mpi::threads_per_rank(g_doe.jobs)
                << (mpi::threads_per_rank(g_doe.jobs) == 1 ? " thread" : " threads") << " each, into " << g_doe.out
                << "/\n";
    if (mpi::run_study(study, evaluate, options) && !g_doe.quiet)
      std::cerr << "sprawl doe: wrote " << g_doe.out << "/results.json and results.csv\n";
    return 0;
  }
#endif
  api::run_study(g_doe.study, nullptr, g_doe.out, g_doe.jobs, g_doe.quiet);
  return 0;
}

int run_analyze() {
  const nlohmann::ordered_json a = api::analyze(g_analyze.results, g_analyze.speed);
  if (!g_analyze.out.empty()) write_output(g_analyze.out, a.dump(2) + "\n");
  std::cout << doe::analysis_text(a);
  return 0;
}

int run_plot() {
  const nlohmann::json results = load_json_file(g_plot.results, "results file");
  std::string out = g_plot.out;
  if (out.empty()) {
    const auto slash = g_plot.results.rfind('/');
    out = (slash == std::string::npos ? std::string(".") : g_plot.results.substr(0, slash)) + "/" + g_plot.figure +
          ".png";
  }
  plot::render(results, g_plot.figure, out, g_plot.results);
  std::cerr << "sprawl plot: wrote " << out << " (script " << out << ".gp, data " << out << ".dat)\n";
  return 0;
}

}  // namespace

void register_plot_command(CLI::App& app) {
  std::string names;
  for (const std::string& n : plot::figure_names()) names += (names.empty() ? "" : ", ") + n;
  g_plot_cmd = app.add_subcommand("plot", "the paper's figures from a study's results.json (PNG or SVG, gnuplot)");
  g_plot_cmd->add_option("RESULTS", g_plot.results, "a results.json written by sprawl doe")->required();
  g_plot_cmd->add_option("--figure", g_plot.figure, "one of: " + names)->required();
  g_plot_cmd->add_option("--out", g_plot.out, "output .png or .svg (default: FIGURE.png beside RESULTS)");
}

void register_doe_commands(CLI::App& app) {
  g_doe_cmd = app.add_subcommand("doe",
                                 "run a design-of-experiments study on every core; resumes from "
                                 "DIR/runs.jsonl; writes DIR/results.json and DIR/results.csv");
  g_doe_cmd->add_option("STUDY", g_doe.study, "study file (JSON, see docs/doe.md)")->required();
  g_doe_cmd->add_option("--out", g_doe.out, "output directory")->capture_default_str();
  g_doe_cmd->add_option("--jobs", g_doe.jobs, "parallel runs (0: one per hardware thread)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  g_doe_cmd->add_flag("--quiet", g_doe.quiet, "no progress on stderr");

  register_plot_command(app);
  g_analyze_cmd = app.add_subcommand("analyze",
                                     "main effects, interactions, ANOVA, stable fraction and the "
                                     "fastest stable point of a study's results.json");
  g_analyze_cmd->add_option("RESULTS", g_analyze.results, "a results.json written by sprawl doe")->required();
  g_analyze_cmd->add_option("--out", g_analyze.out, "also write the analysis as JSON here");
  g_analyze_cmd->add_option("--speed", g_analyze.speed, "the response to maximize for the fastest stable point")
      ->capture_default_str();
}

int run_doe_commands() {
  if (g_plot_cmd->parsed()) return run_plot();
  if (g_doe_cmd->parsed()) return run_doe();
  if (g_analyze_cmd->parsed()) return run_analyze();
  return -1;
}

}  // namespace sprawl::cli
