// The CLI's verbs as plain functions: what `sprawl simulate`, `step-response`, `doe`, `analyze`
// and `optimize` compute, without option parsing or printing. The CLI callbacks call these and
// so does the Python module (python/sprawl_module.cpp), so both are one code path and give the
// same JSON. Errors are sprawl::InputError (core/error.h) with the CLI's messages.
//
// None of these touches global state, so they may run concurrently on different threads (the
// Python module releases the GIL around them).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scenario.h"
#include "core/scenario_io.h"
#include "physics_bullet/run.h"
#include "physics_bullet/robot_sim.h"

namespace sprawl::api {

// Parameter overrides in order: (dotted path, value), e.g. {"hip.stiffness", 0.094}.
using Overrides = std::vector<std::pair<std::string, Json>>;

// The design a verb runs: the design file `design` ("" = the shipped Sprawlita design, or the
// built-in defaults when data/ is not found) plus `sets`. `source` receives the design's name
// as the summary reports it ("data/designs/sprawlita.json", "(built-in defaults)").
Scenario resolve_design(const std::string& design, const Overrides& sets, std::string* source);
// The same from a design given as JSON (keys as in a design file); `name` names it in messages
// and in `source`.
Scenario resolve_design_json(const Json& design, const std::string& name, const Overrides& sets, std::string* source);

// `sets` followed by what `sprawl simulate --duration D --stability` adds:
// simulation.duration = D when D > 0, simulation.stability = true when `stability`.
Overrides simulate_overrides(Overrides sets, double duration, bool stability);

// The summary `sprawl simulate --out` writes: {"design": source, <run_summary keys>,
// [stability keys when simulation.stability], "scenario": <the full design>}. When `run` is not
// null it receives the run (trajectory, metrics, wall time).
nlohmann::ordered_json simulate_summary(const Scenario& s, const std::string& source, RunResult* run = nullptr);

struct StepOptions {
  int leg = 0;                 // 0..5 (L1 R1 L2 R2 L3 R3)
  double deflection_deg = 20;  // initial hip deflection [deg]
  double duration = 0.4;       // simulated time [s]
  bool gravity = false;        // keep gravity on (off: the paper's pure spring-damper-inertia leg)
};
// What `sprawl step-response` prints. When `series` is not null it receives the hip angle series
// (t [s], q [rad]).
nlohmann::ordered_json step_response(Scenario s, const std::string& source, const StepOptions& options,
                                     StepResponseRun* series = nullptr);

// `sprawl doe STUDY --out DIR --jobs N [--quiet]`: runs (or resumes from DIR/runs.jsonl) the
// study and writes DIR/results.json, results.csv, timing.json. `study_file` names the study in
// messages; `study` is its JSON (read from the file when null).
void run_study(const std::string& study_file, const nlohmann::json* study, const std::string& out_dir, int jobs,
               bool quiet);

// The runs a study would make, without running them: {name, runs, factors (paths), design (the
// design's summary: type, aliases...), rows: [{run_index, replicate, seed, factors {PATH: V},
// set {PATH: V}}]} in run order (doe/study.h make_request). `study` as in run_study.
nlohmann::ordered_json design_matrix(const std::string& study_file, const nlohmann::json* study);

// The misfit of one run summary against one experiment of a measured file (identify/measured.h):
// {experiment, misfit (sum of z^2; null if a metric is missing), z: {metric: z or null}}.
nlohmann::ordered_json misfit(const nlohmann::json& summary, const std::string& measured_file,
                              const std::string& experiment);

// `sprawl analyze RESULTS --speed R --out F`: the analysis JSON of a results.json.
nlohmann::ordered_json analyze(const std::string& results_file, const std::string& speed = "speed");

struct ExplainOptions {
  std::string design;                   // "" = the shipped Sprawlita
  std::vector<std::string> sets;        // PATH=VALUE overrides of the design
  std::string measured;                 // measured data file (required)
  std::string out, extended, figure;    // report / extended design / residual figure ("" = not written;
                                        // out given: the other two default beside it)
  std::vector<std::string> candidates;  // ids to try (empty: all)
  std::vector<std::string> calibrate;   // PATH=LO:HI[:log] (empty: pneumatics.p_max +-15 %)
  bool no_calibrate = false;            // calibrate no design parameter
  std::vector<std::string> proposals;   // PATH=V1,V2,... (empty: Fig. 4's stride periods)
  std::vector<std::string> nuisance;    // PATH=LO:HI[:log] nuisance shifts, or "none" (empty: pneumatics.tau
                                        // +-15 % unless no_calibrate)
  int folds = 0, jobs = 2, scan = 9, max_evals = 20, fold_evals = 6;
  int starts = 2;       // starts of each candidate's joint fit (docs/explain.md "Several starts")
  double max_time = 0;  // [s], 0 = none
  bool quiet = false;   // no progress on stderr
  std::string journal;  // the run journal (docs/explain.md "Journal and resume"; "" = none)
};
// `sprawl explain`: the report of docs/architecture.md "Explain report" (with design, measured,
// measured_name and the extended design); writes out / extended / figure when given.
nlohmann::ordered_json explain(const ExplainOptions& options);
// Where the extended design and the residual figure go: as given, else beside `out`.
std::pair<std::string, std::string> explain_output_paths(const ExplainOptions& options);

struct SynthOptions {
  std::string design;             // the truth design ("" = the shipped Sprawlita)
  std::vector<std::string> sets;  // PATH=VALUE overrides of the truth
  std::string experiments;        // experiments file (required)
  double noise = 0.02;            // relative noise (standard deviation / |value|, or / a trace's range)
  int seed = 1;                   // noise seed
};
// `sprawl synth`: the measured dataset simulated from the truth (apps/synth_command.cpp header).
nlohmann::ordered_json synth(const SynthOptions& options);

struct CalibrateOptions {
  std::string out_dir = "calibrate_out";
  int jobs = 2;        // simulations at a time (>= 1)
  bool quiet = false;  // no progress on stderr
};
// `sprawl calibrate SPEC --out DIR`: runs (or resumes from DIR/runs.jsonl) the joint calibration
// (identify/calibrate.h), writes DIR/result.json and DIR/best_design.json, and returns the
// summary the CLI prints {J, variant, terms, x, evaluations, best_design, result}.
nlohmann::ordered_json calibrate(const std::string& spec_file, const CalibrateOptions& options);
// `sprawl calibrate SPEC --score DESIGN --out DIR`: J of one design (no search), also written to
// DIR/score.json.
nlohmann::ordered_json calibration_score(const std::string& spec_file, const std::string& design,
                                         const CalibrateOptions& options);

struct OptimizeOptions {
  std::string out_dir = "optimize_out";
  int jobs = 0;
  bool quiet = false;
  std::string measured, experiment;  // optional misfit against measured data
};
// `sprawl optimize SPEC ...`: runs (or resumes) the search, writes DIR/result.json,
// DIR/best_design.json, the convergence figure, and returns what result.json holds.
nlohmann::ordered_json optimize(const std::string& spec_file, const OptimizeOptions& options);

}  // namespace sprawl::api
