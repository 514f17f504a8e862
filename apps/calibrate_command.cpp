// sprawl calibrate SPEC --out DIR [--jobs N] [--quiet] [--score DESIGN]: the joint calibration of
// docs/calibration.md (stage 4). The search and the cost J are identify/calibrate.h; this file
// wires the simulator in and writes DIR/result.json and DIR/best_design.json (or, with --score,
// DIR/score.json: J of one design, no search).
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include "apps/api.h"
#include "apps/commands.h"
#include "apps/evaluator.h"
#include "core/error.h"
#include "doe/runner.h"
#include "identify/calibrate.h"
#ifdef SPRAWL_WITH_MPI
#include "mpi/distributed.h"
#endif

namespace sprawl::cli {
namespace {

struct CalibrateArgs {
  std::string spec, out = "calibrate_out", score;
  int jobs = 2;
  bool quiet = false;
} g_cal;
CLI::App* g_cal_cmd = nullptr;

// The simulator; a point where simulation.dt is beyond the explicit stability limit of the
// regularized friction (too small a contact.friction.v_s) is not simulable at that step, so it
// is a failed run ("invalid_dt"), not bad input. Any other InputError stops the calibration.
doe::Evaluator calibration_evaluator(const std::string& design) {
  const doe::Evaluator inner = make_simulation_evaluator(design);
  return [inner](const doe::RunRequest& r) {
    try {
      return inner(r);
    } catch (const InputError& e) {
      if (e.key() != "simulation.dt" || std::string(e.what()).find("stability limit") == std::string::npos) throw;
      doe::RunRecord rec;
      rec.status = "failed";
      // Without the file prefix, which names the design and the request: the record depends on the run alone.
      std::string why = e.what();
      if (why.rfind(e.file() + ": ", 0) == 0) why = why.substr(e.file().size() + 2);
      rec.failure_reason = "invalid_dt: " + why;
      rec.responses = nlohmann::ordered_json::object();
      return rec;
    }
  };
}

struct Prepared {
  identify::CalibrationSpec spec;
  identify::Options options;
  std::string dir;
};

// The spec read and checked, the options checked, the output folder made: all before any run.
Prepared prepare(const std::string& spec_file, const api::CalibrateOptions& options) {
  Prepared p{identify::load_calibration_spec(spec_file, scenario_path_validator()), {}, {}};
  if (options.jobs < 1) throw InputError("--jobs", std::to_string(options.jobs), "expected at least 1");
  p.options.jobs = options.jobs;
  p.options.quiet = options.quiet;
  if (!options.quiet)
    p.options.progress = [](const std::string& line) { std::cerr << "sprawl calibrate: " << line << "\n"; };
#ifdef SPRAWL_WITH_MPI
  // A worker rank only simulates: rank 0 owns the folder, the journal and the output.
  if (mpi::is_worker()) return p;
#endif
  p.dir = doe::prepare_out_dir(options.out_dir, options.jobs).string();
  p.options.out_dir = p.dir;
  return p;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// body(evaluate, jobs) in this process, or, under mpirun with more than one rank, on rank 0 with an
// evaluator whose runs go to every rank's threads (mpi/distributed.h; `jobs` is then the threads per
// rank). Returns false on a worker rank, which only simulated.
bool run_distributed(const doe::Evaluator& evaluate, int jobs, bool quiet,
                     const std::function<void(const doe::Evaluator&, int)>& body) {
#ifdef SPRAWL_WITH_MPI
  if (mpi::size() > 1) {
    const int threads = mpi::threads_per_rank(jobs);
    if (!quiet && !mpi::is_worker())
      std::cerr << "sprawl calibrate: " << mpi::size() << " ranks x " << threads
                << (threads == 1 ? " thread" : " threads") << " each\n";
    return mpi::distribute_evaluator(jobs, evaluate, body);
  }
#endif
  (void)quiet;
  body(evaluate, jobs);
  return true;
}

}  // namespace
}  // namespace sprawl::cli

namespace sprawl::api {

nlohmann::ordered_json calibration_score(const std::string& spec_file, const std::string& design,
                                         const CalibrateOptions& options) {
  using namespace cli;
  const auto t0 = std::chrono::steady_clock::now();
  Prepared p = prepare(spec_file, options);
  // J of one design: resolve it first (bad input is exit 2 before any run).
  std::string source;
  (void)cli::resolve_design(design, {}, &source);
  nlohmann::ordered_json rec;
  if (!run_distributed(calibration_evaluator(design), p.options.jobs, p.options.quiet,
                       [&](const doe::Evaluator& evaluate, int slots) {
                         identify::Options o = p.options;
                         o.jobs = slots;
                         rec = identify::score(p.spec, evaluate, o);
                       }))
    return nlohmann::ordered_json();  // null: a worker rank reports nothing
  nlohmann::ordered_json out;
  out["design"] = design;
  out["spec"] = p.spec.name;
  out["hash"] = p.spec.hash;
  for (auto it = rec.begin(); it != rec.end(); ++it) out[it.key()] = *it;
  write_output(p.dir + "/score.json", out.dump(2) + "\n");
  if (!options.quiet)
    std::cerr << "sprawl calibrate: J of " << design << " = " << rec["J"].dump() << " (" << seconds_since(t0)
              << " s)\n";
  return out;
}

nlohmann::ordered_json calibrate(const std::string& spec_file, const CalibrateOptions& options) {
  using namespace cli;
  const auto t0 = std::chrono::steady_clock::now();
  Prepared p = prepare(spec_file, options);
  const identify::CalibrationSpec& spec = p.spec;
  const identify::Options& o = p.options;
  const std::string& dir = p.dir;

  // Every variant at the longest stride period, before the first run: a duration too short for
  // the transient and two strides, or a variant set the design refuses, is bad input now, not
  // after an hour of runs.
  double longest = spec.t_ref;
  for (double t : spec.in_band) longest = std::max(longest, t);
  for (double t : spec.out_of_band) longest = std::max(longest, t);
  for (double t : spec.no_failure) longest = std::max(longest, t);
  for (const identify::Variant& v : spec.variants) {
    std::vector<std::string> sets;
    for (auto it = spec.base.set.begin(); it != spec.base.set.end(); ++it) sets.push_back(it.key() + "=" + it->dump());
    for (auto it = spec.base.simulation.begin(); it != spec.base.simulation.end(); ++it)
      sets.push_back("simulation." + it.key() + "=" + it->dump());
    sets.push_back("simulation.duration=" + nlohmann::json(spec.duration).dump());
    for (auto it = v.set.begin(); it != v.set.end(); ++it) sets.push_back(it.key() + "=" + it->dump());
    sets.push_back("gait.stride_period=" + nlohmann::json(longest).dump());
    std::string source;
    try {
      (void)cli::resolve_design(spec.base.design, sets, &source);
    } catch (const InputError& e) {
      // dt beyond the friction's stability limit depends on the point (contact.friction.v_s):
      // a failed run of the search (calibration_evaluator), not bad input.
      if (e.key() != "simulation.dt" || std::string(e.what()).find("stability limit") == std::string::npos)
        throw InputError(spec_file, "variants[" + std::to_string(&v - spec.variants.data()) + "]",
                         std::string("the base design with this variant's set does not run: ") + e.what());
    }
  }
  identify::Outcome r;
  if (!run_distributed(calibration_evaluator(spec.base.design), o.jobs, o.quiet,
                       [&](const doe::Evaluator& evaluate, int slots) {
                         identify::Options ro = o;
                         ro.jobs = slots;
                         r = identify::calibrate(spec, evaluate, ro);
                       }))
    return nlohmann::ordered_json();  // null: a worker rank reports nothing
  std::vector<std::string> sets;
  for (auto it = r.best_set.begin(); it != r.best_set.end(); ++it) sets.push_back(it.key() + "=" + it->dump());
  // The reference run's seed (it matters only when simulation.perturbation > 0), as the evaluator reduces it.
  sets.push_back("simulation.seed=" + std::to_string(r.best_seed % 2147483647ULL));
  write_output(dir + "/result.json", r.result.dump(1) + "\n");
  // The best point is a design unless every point failed the way a design is refused (e.g. every
  // point's simulation.dt beyond the friction's stability limit): then there is no design to write.
  nlohmann::ordered_json best_path = dir + "/best_design.json";
  try {
    std::string source;
    const Scenario best = cli::resolve_design(spec.base.design, sets, &source);
    write_output(dir + "/best_design.json", scenario_to_json(best).dump(2) + "\n");
  } catch (const InputError& e) {
    std::error_code ec;
    std::filesystem::remove(dir + "/best_design.json", ec);  // not a stale one from an earlier spec
    best_path = nullptr;
    std::cerr << "sprawl calibrate: no best_design.json: the best point (J " << r.best_J
              << ") is not a design that runs: " << e.what() << "\n";
  }
  nlohmann::ordered_json summary = {{"J", r.result["best"]["J"]},
                                    {"variant", r.result["best"]["variant"]},
                                    {"terms", r.result["best"]["terms"]},
                                    {"x", r.result["best"]["x"]},
                                    {"evaluations", r.result["evaluations"].size()},
                                    {"best_design", best_path},
                                    {"result", dir + "/result.json"}};
  if (!o.quiet)
    std::cerr << "sprawl calibrate: best J " << r.best_J << " (" << r.result["best"]["variant"].get<std::string>()
              << "), " << r.result["evaluations"].size() << " evaluations, " << r.simulated << " runs simulated, "
              << r.journaled << " read from the journal, " << seconds_since(t0) << " s\n";
  return summary;
}

}  // namespace sprawl::api

namespace sprawl::cli {
namespace {

int run_calibrate() {
  api::CalibrateOptions o;
  o.out_dir = g_cal.out;
  o.jobs = g_cal.jobs;
  o.quiet = g_cal.quiet;
  const nlohmann::ordered_json out =
      g_cal.score.empty() ? api::calibrate(g_cal.spec, o) : api::calibration_score(g_cal.spec, g_cal.score, o);
  if (!out.is_null()) std::cout << out.dump(2) << "\n";  // null on MPI worker ranks
  return 0;
}

}  // namespace

void register_calibrate_commands(CLI::App& app) {
  g_cal_cmd = app.add_subcommand(
      "calibrate",
      "joint calibration (docs/calibration.md, stage 4): cost J = Table 2 misfit + Fig. 4 shape + speed level + "
      "period-1 margin + failures; Latin hypercube per variant, then bounded Nelder-Mead; resumes from DIR/runs.jsonl");
  g_cal_cmd->add_option("SPEC", g_cal.spec, "calibration spec (JSON, e.g. data/calibration/joint.json)")->required();
  g_cal_cmd->add_option("--out", g_cal.out, "output directory")->capture_default_str();
  g_cal_cmd->add_option("--jobs", g_cal.jobs, "simulations at a time (>= 1)")->capture_default_str();
  g_cal_cmd->add_flag("--quiet", g_cal.quiet, "no progress on stderr");
  g_cal_cmd->add_option("--score", g_cal.score,
                        "no search: J of this design file (with the spec's base.set, simulation and duration), "
                        "written to DIR/score.json");
}

int run_calibrate_commands() { return g_cal_cmd && g_cal_cmd->parsed() ? run_calibrate() : -1; }

}  // namespace sprawl::cli
