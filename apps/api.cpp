#include "apps/api.h"

#include <cmath>
#include <iostream>
#include <thread>
#include <sys/stat.h>

#include "apps/commands.h"
#include "apps/evaluator.h"
#include "apps/stability.h"
#include "identify/measured.h"
#include "core/metrics.h"
#include "core/robot_model.h"
#include "core/scenario_io.h"
#include "doe/doe.h"

namespace sprawl::api {
namespace {

bool file_exists(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0;
}

}  // namespace

Scenario resolve_design(const std::string& design, const Overrides& sets, std::string* source) {
  Scenario s;
  std::string name = design;
  if (name.empty()) {
    const std::string dir = cli::data_dir();
    const std::string shipped = dir + "/designs/sprawlita.json";
    if (!dir.empty() && file_exists(shipped)) name = shipped;
  }
  if (!name.empty()) s = load_scenario(name);
  s = apply_overrides(s, sets, name.empty() ? "--set" : name + " --set");
  if (source) *source = name.empty() ? "(built-in defaults)" : name;
  return s;
}

Scenario resolve_design_json(const Json& design, const std::string& name, const Overrides& sets, std::string* source) {
  if (!design.is_object()) throw InputError(name, "", "expected a JSON object (a design's keys)");
  Scenario s = scenario_from_json(design, name);
  s = apply_overrides(s, sets, name + " --set");
  if (source) *source = name;
  return s;
}

Overrides simulate_overrides(Overrides sets, double duration, bool stability) {
  // 0 = not given. Anything else (negative, nan, inf) goes to the reader, which names it.
  if (duration != 0) sets.emplace_back("simulation.duration", duration);
  if (stability) sets.emplace_back("simulation.stability", true);
  return sets;
}

nlohmann::ordered_json simulate_summary(const Scenario& s, const std::string& source, RunResult* run) {
  RunResult r = run_scenario(s);
  nlohmann::ordered_json summary;
  summary["design"] = source;
  const nlohmann::ordered_json metrics = run_summary(r, s);
  for (auto it = metrics.begin(); it != metrics.end(); ++it) summary[it.key()] = *it;
  if (s.simulation.stability) {
    if (r.metrics.status == "ok") {
      const nlohmann::ordered_json st = cli::stability_summary(s, 0);
      for (auto it = st.begin(); it != st.end(); ++it) summary[it.key()] = *it;
    } else {
      summary["floquet_max"] = nullptr;  // no gait to linearize: the run itself failed
      summary["stability_detail"] = {{"skipped", "the run's status is " + r.metrics.status}};
    }
  }
  summary["scenario"] = scenario_to_json(s);
  if (run) *run = std::move(r);
  return summary;
}

nlohmann::ordered_json step_response(Scenario s, const std::string& source, const StepOptions& o,
                                     StepResponseRun* series) {
  if (o.leg < 0 || o.leg >= kLegs)
    throw InputError("--leg", "--leg", "got " + std::to_string(o.leg) + ", expected 0..5 (L1 R1 L2 R2 L3 R3)");
  if (!(o.duration > 0) || !std::isfinite(o.duration))
    throw InputError("--duration", "--duration",
                     "got " + std::to_string(o.duration) + ", expected a positive finite number [s]");
  if (!(std::fabs(o.deflection_deg) <= 90.0))
    throw InputError("--deflection-deg", "--deflection-deg",
                     "got " + std::to_string(o.deflection_deg) + ", expected a finite angle in [-90, 90] deg");
  if (!(o.duration / s.simulation.dt <= kMaxRunSteps))
    throw InputError("--duration", "--duration",
                     "got " + std::to_string(o.duration) + " s: " + std::to_string(o.duration / s.simulation.dt) +
                         " steps at simulation.dt, expected at most " + std::to_string(kMaxRunSteps) +
                         " (docs/input_limits.md)");
  if (!(o.duration / 1e-4 * 2 * sizeof(double) <= kMaxRecordBytes))  // t and q every 1e-4 s
    throw InputError("--duration", "--duration",
                     "got " + std::to_string(o.duration) + " s: the recording would need " +
                         std::to_string(o.duration / 1e-4 * 2 * sizeof(double) / (1 << 30)) +
                         " GiB, expected at most 4 GiB (docs/input_limits.md)");
  if (!o.gravity) s.environment.gravity = 0.0;
  const RobotModel model = compile_model(s);
  const double q0 = o.deflection_deg * M_PI / 180.0;
  StepResponseRun run = leg_step_response(model, o.leg, q0, o.duration, 1e-4);
  const StepResponse sr = analyze_step_response(run.t, run.q);

  // The linear damped oscillator with this leg's inertia about its hip, for comparison; its
  // damping is everything acting on the hip: the flexure's and, when enabled, the tubing's drag.
  // I is the compiled model's leg inertia about its hip (LegModel::hip_inertia, pair_hip_inertia:
  // the link and rod the multibody is built of) [kg*m^2]. A pair's length offset moves only the
  // rod, so a front leg 3.3 mm shorter than legs.length has less than legs.inertia.
  const double I = model.legs[o.leg].hip_inertia;
  const double K = s.hip.stiffness;
  const double c = s.hip.damping + (s.extensions.hip_tubing_drag.enabled ? s.extensions.hip_tubing_drag.damping : 0.0);
  const double wn = std::sqrt(K / I), zeta = c / (2.0 * std::sqrt(K * I));
  nlohmann::ordered_json j;
  j["design"] = source;
  j["leg"] = o.leg;
  j["deflection_deg"] = o.deflection_deg;
  j["gravity"] = o.gravity;
  j["simulated"] = step_response_to_json(sr);
  nlohmann::ordered_json ideal;
  ideal["natural_frequency_hz"] = wn / (2 * M_PI);
  ideal["damping_ratio"] = zeta;
  ideal["t_max_overshoot"] = zeta < 1 ? M_PI / (wn * std::sqrt(1 - zeta * zeta)) : NAN;
  ideal["overshoot_ratio"] = zeta < 1 ? std::exp(-zeta * M_PI / std::sqrt(1 - zeta * zeta)) : NAN;
  j["oscillator"] = ideal;
  j["units"] = {{"t_max_overshoot", "s"},
                {"settling_time", "s"},
                {"natural_frequency_hz", "Hz"},
                {"deflection_deg", "deg"},
                {"initial", "rad"}};
  if (series) *series = std::move(run);
  return j;
}

void run_study(const std::string& study_file, const nlohmann::json* study_json, const std::string& out_dir, int jobs,
               bool quiet) {
  const doe::Study study = study_json ? doe::parse_study(*study_json, study_file, cli::scenario_path_validator())
                                      : doe::load_study(study_file, cli::scenario_path_validator());
  cli::check_study_responses(study, study_file);
  const doe::Evaluator evaluate = cli::make_simulation_evaluator(study.base_design);
  doe::RunOptions options;
  options.jobs = jobs;
  options.quiet = quiet;
  options.out_dir = out_dir;
  if (!quiet)
    std::cerr << "sprawl doe: " << study.name << ", " << study.runs() << " runs on "
              << (jobs > 0 ? jobs : static_cast<int>(std::thread::hardware_concurrency())) << " threads, into "
              << out_dir << "/\n";
  doe::run_study(study, evaluate, options);
  if (!quiet) std::cerr << "sprawl doe: wrote " << out_dir << "/results.json and results.csv\n";
}

nlohmann::ordered_json design_matrix(const std::string& study_file, const nlohmann::json* study_json) {
  const doe::Study study = study_json ? doe::parse_study(*study_json, study_file, cli::scenario_path_validator())
                                      : doe::load_study(study_file, cli::scenario_path_validator());
  nlohmann::ordered_json out;
  out["name"] = study.name;
  out["runs"] = study.runs();
  out["factors"] = nlohmann::ordered_json::array();
  for (const doe::Factor& f : study.factors) out["factors"].push_back(f.path);
  out["design"] = study.design_summary;
  out["rows"] = nlohmann::ordered_json::array();
  for (const doe::RunRequest& r : doe::expand(study))
    out["rows"].push_back({{"run_index", r.run_index},
                           {"replicate", r.replicate},
                           {"seed", r.seed},
                           {"factors", r.factors},
                           {"set", r.set}});
  return out;
}

nlohmann::ordered_json misfit(const nlohmann::json& summary, const std::string& measured_file,
                              const std::string& experiment) {
  const identify::MeasuredData data = identify::load_measured(measured_file, {});
  const identify::Experiment* e = data.find(experiment);
  if (!e) {
    std::string ids;
    for (const identify::Experiment& x : data.experiments) ids += (ids.empty() ? "" : ", ") + x.id;
    throw InputError(measured_file, "experiment", "no experiment '" + experiment + "' (it has: " + ids + ")");
  }
  if (!summary.is_object()) throw InputError("summary", "", "expected a run summary object (sprawl simulate --out)");
  const std::vector<double> z = identify::z_scores(summary, *e);
  nlohmann::ordered_json out;
  out["experiment"] = experiment;
  const double m = identify::misfit(summary, *e);
  out["misfit"] = std::isfinite(m) ? nlohmann::ordered_json(m) : nlohmann::ordered_json();
  out["z"] = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < e->observations.size(); ++i)
    out["z"][e->observations[i].name] = std::isfinite(z[i]) ? nlohmann::ordered_json(z[i]) : nlohmann::ordered_json();
  return out;
}

nlohmann::ordered_json analyze(const std::string& results_file, const std::string& speed) {
  return doe::analyze_file(results_file, speed);
}

}  // namespace sprawl::api
