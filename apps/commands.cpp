#include "apps/commands.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>

#include "core/metrics.h"
#include "core/robot_model.h"
#include "core/trajectory_io.h"
#include "physics_bullet/robot_sim.h"
#include "physics_bullet/run.h"
#include "apps/api.h"
#include "apps/stability.h"

#ifndef SPRAWL_DATA_DIR
#define SPRAWL_DATA_DIR ""
#endif

namespace sprawl::cli {

void register_design_commands(CLI::App& app);

namespace {

struct SimulateArgs {
  std::string design, out, trajectory;
  std::vector<std::string> sets;
  double duration = 0;
  bool stability = false;
};

struct StepArgs {
  std::string design, out, series;
  std::vector<std::string> sets;
  int leg = 0;
  double deflection_deg = 20.0, duration = 0.4;
  bool gravity = false;
};

struct DesignArgs {
  std::string design, out;
  std::vector<std::string> sets;
};

// Owned by register_commands, read by run_selected (CLI11 binds options to addresses).
SimulateArgs g_sim;
StepArgs g_step;
CLI::App* g_sim_cmd = nullptr;
CLI::App* g_step_cmd = nullptr;
DesignArgs g_design;
CLI::App* g_design_cmd = nullptr;
CLI::App* g_params_cmd = nullptr;

void add_design_options(CLI::App* cmd, std::string& design, std::vector<std::string>& sets) {
  cmd->add_option("DESIGN", design,
                  "design file (JSON; omitted keys keep their defaults). Default: data/designs/sprawlita.json");
  cmd->add_option("--set", sets, "PATH=VALUE override, repeatable, e.g. --set hip.stiffness=0.094")
      ->type_name("PATH=VALUE");
}

int run_simulate() {
  std::string source;
  api::Overrides sets;
  for (const std::string& a : g_sim.sets) sets.push_back(parse_set_argument(a));
  const Scenario s =
      api::resolve_design(g_sim.design, api::simulate_overrides(sets, g_sim.duration, g_sim.stability), &source);
  RunResult r;
  const nlohmann::ordered_json summary = api::simulate_summary(s, source, &r);
  if (!g_sim.trajectory.empty()) {
    std::ofstream out(g_sim.trajectory);
    if (!out) throw InputError(g_sim.trajectory, "--trajectory", "cannot write the trajectory file");
    write_trajectory_csv(r.trajectory, out);
  }
  write_output(g_sim.out, summary.dump(2) + "\n");
  std::cerr << "sprawl simulate: " << r.metrics.status << ", speed " << r.metrics.speed << " m/s, "
            << (r.metrics.period1 ? "period-1" : "not period-1") << ", " << r.trajectory.steps << " steps in "
            << r.wall_time_s << " s\n";
  return 0;
}

int run_step_response() {
  std::string source;
  const Scenario s = resolve_design(g_step.design, g_step.sets, &source);
  api::StepOptions options;
  options.leg = g_step.leg;
  options.deflection_deg = g_step.deflection_deg;
  options.duration = g_step.duration;
  options.gravity = g_step.gravity;
  StepResponseRun run;
  const nlohmann::ordered_json j = api::step_response(s, source, options, &run);
  if (!g_step.series.empty()) {
    std::ofstream out(g_step.series);
    if (!out) throw InputError(g_step.series, "--series", "cannot write the series file");
    out << "t,q\n";
    for (std::size_t i = 0; i < run.t.size(); ++i) out << run.t[i] << "," << run.q[i] << "\n";
  }
  write_output(g_step.out, j.dump(2) + "\n");
  return 0;
}

int run_design() {
  std::string source;
  const Scenario s = resolve_design(g_design.design, g_design.sets, &source);
  write_output(g_design.out, scenario_to_json(s).dump(2) + "\n");
  return 0;
}

int run_params() {
  for (const ParamInfo& p : parameter_list()) {
    std::string what = p.kind;
    if (p.kind == "choice") {
      what = "one of";
      for (const auto& o : p.options) what += " " + o;
    }
    std::cout << p.path << "  [" << (p.unit.empty() ? "-" : p.unit) << "]  " << what << "\n";
  }
  return 0;
}

}  // namespace

std::string data_dir() {
  if (const char* env = std::getenv("SPRAWL_DATA_DIR")) return env;
  return SPRAWL_DATA_DIR;
}

Scenario resolve_design(const std::string& design, const std::vector<std::string>& sets, std::string* source) {
  api::Overrides parsed;
  for (const std::string& a : sets) parsed.push_back(parse_set_argument(a));
  return api::resolve_design(design, parsed, source);
}

void write_output(const std::string& path, const std::string& text) {
  if (path.empty() || path == "-") {
    std::cout << text;
    std::cout.flush();
    return;
  }
  std::ofstream out(path);
  if (!out) throw InputError(path, "--out", "cannot write the output file");
  out << text;
  if (!out) throw InputError(path, "--out", "writing failed");
}

void register_commands(CLI::App& app) {
  g_sim_cmd = app.add_subcommand("simulate", "simulate one run and print its summary metrics as JSON");
  add_design_options(g_sim_cmd, g_sim.design, g_sim.sets);
  g_sim_cmd->add_option("--duration", g_sim.duration, "simulated time [s] (overrides simulation.duration)")
      ->check(CLI::PositiveNumber);
  g_sim_cmd->add_option("--out", g_sim.out, "write the summary JSON here (default: stdout)");
  g_sim_cmd->add_flag("--stability", g_sim.stability,
                      "also compute the gait's Floquet multipliers and its disturbance rejection "
                      "(simulation.stability; about 20 stride-map runs' worth of time)");
  g_sim_cmd->add_option("--trajectory", g_sim.trajectory,
                        "write the recorded trajectory as CSV (columns and units: docs/trajectory.md)");

  g_step_cmd = app.add_subcommand("step-response",
                                  "the leg step response of the paper's Fig. 2b: body fixed, one leg released "
                                  "from a hip deflection; time of maximum overshoot and decay as JSON");
  add_design_options(g_step_cmd, g_step.design, g_step.sets);
  g_step_cmd->add_option("--leg", g_step.leg, "leg index 0..5 (L1 R1 L2 R2 L3 R3)")->capture_default_str();
  g_step_cmd->add_option("--deflection-deg", g_step.deflection_deg, "initial hip deflection [deg]")
      ->capture_default_str();
  g_step_cmd->add_option("--duration", g_step.duration, "simulated time [s]")->capture_default_str();
  g_step_cmd->add_flag("--gravity", g_step.gravity,
                       "keep gravity on (default off: the pure spring-damper-inertia "
                       "leg the paper modelled)");
  g_step_cmd->add_option("--out", g_step.out, "write the JSON here (default: stdout)");
  g_step_cmd->add_option("--series", g_step.series, "write the hip angle time series as CSV (t [s], q [rad])");
  register_design_commands(app);
  register_doe_commands(app);
  register_score_commands(app);
  register_optimize_commands(app);
  register_synth_commands(app);
  register_explain_commands(app);
  register_calibrate_commands(app);
  register_view_commands(app);
}

void register_design_commands(CLI::App& app) {
  g_design_cmd = app.add_subcommand("design", "write the complete design (every parameter) after --set overrides");
  add_design_options(g_design_cmd, g_design.design, g_design.sets);
  g_design_cmd->add_option("--out", g_design.out, "write the design JSON here (default: stdout)");
  g_params_cmd = app.add_subcommand("params", "list every parameter path with its unit (for --set, studies, specs)");
}

int run_selected(CLI::App& app) {
  // An output path given as "" is a mistake (it would write into the current folder or to stdout
  // unasked): refuse it for every subcommand.
  for (const CLI::App* sub : app.get_subcommands()) {
    for (const char* name : {"--out", "--trajectory", "--extended"}) {
      const CLI::Option* opt = sub->get_option_no_throw(name);
      if (!opt || opt->count() == 0) continue;
      for (const std::string& r : opt->results())
        if (r.empty()) throw InputError(name, name, "got an empty path, expected a file or folder name");
    }
  }
  if (const int rc = run_doe_commands(); rc >= 0) return rc;
  if (const int rc = run_score_commands(); rc >= 0) return rc;
  if (const int rc = run_optimize_commands(); rc >= 0) return rc;
  if (const int rc = run_synth_commands(); rc >= 0) return rc;
  if (const int rc = run_explain_commands(); rc >= 0) return rc;
  if (const int rc = run_calibrate_commands(); rc >= 0) return rc;
  if (const int rc = run_view_commands(); rc >= 0) return rc;
  if (g_design_cmd->parsed()) return run_design();
  if (g_params_cmd->parsed()) return run_params();
  if (g_sim_cmd->parsed()) return run_simulate();
  if (g_step_cmd->parsed()) return run_step_response();
  return 2;
}

}  // namespace sprawl::cli
