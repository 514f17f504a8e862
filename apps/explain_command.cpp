// sprawl explain DESIGN [--set PATH=VALUE]... --measured FILE [--out FILE] [--journal FILE]: from measured data to
// the missing physics (docs/explain.md). The workflow is identify/explain.h; this file wires the
// simulator in, builds the candidate list from core/extensions.h's registry, writes the report,
// the extended design and the residual figure, and prints a readable summary.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include "apps/api.h"
#include "apps/commands.h"
#include "core/extensions.h"
#include "doe/jsonl_journal.h"
#include "doe/seed.h"
#include "identify/measured.h"
#include "core/metrics.h"
#include "core/scenario_io.h"
#include "identify/explain.h"
#include "physics_bullet/run.h"
#include "report/figures.h"
#include "report/plot.h"
#ifdef SPRAWL_WITH_MPI
#include "mpi/distributed.h"
#endif
#include "core/json_io.h"

namespace sprawl::cli {
namespace {

api::ExplainOptions g_ex;  // the command line
CLI::App* g_ex_cmd = nullptr;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep))
    if (!cur.empty()) out.push_back(cur);
  return out;
}

// PATH=LO:HI[:log] arguments of `flag` (--calibrate, --nuisance), each starting at the design's value.
std::vector<identify::FitParam> parse_fit_params(const Scenario& s, const std::vector<std::string>& args,
                                                 const std::string& flag) {
  std::vector<identify::FitParam> out;
  for (const std::string& arg : args) {
    const auto eq = arg.find('=');
    const std::vector<std::string> parts = split(eq == std::string::npos ? "" : arg.substr(eq + 1), ':');
    if (eq == std::string::npos || parts.size() < 2 || parts.size() > 3 || (parts.size() == 3 && parts[2] != "log"))
      throw InputError(flag, arg, "expected PATH=LO:HI or PATH=LO:HI:log");
    const std::string path = arg.substr(0, eq);
    check_parameter_path(path, flag);
    identify::FitParam p;
    p.path = path;
    // The whole text must be the number: std::stod alone takes "0.1abc" as 0.1.
    const auto number = [&](const std::string& text) {
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != text.size()) throw InputError(flag, excerpt_text(arg), "LO and HI must be numbers");
      return v;
    };
    p.lo = number(parts[0]);
    p.hi = number(parts[1]);
    p.log_scale = parts.size() == 3;
    if (!std::isfinite(p.lo) || !std::isfinite(p.hi) || std::fabs(p.lo) > 1e12 || std::fabs(p.hi) > 1e12)
      throw InputError(flag, excerpt_text(arg), "expected finite LO and HI within +-1e12 (docs/input_limits.md)");
    if (!(p.lo < p.hi) || (p.log_scale && p.lo <= 0))
      throw InputError(flag, arg, "expected LO < HI (and LO > 0 for :log)");
    p.start = scenario_number(s, path);
    if (!std::isfinite(p.start))
      throw InputError(flag, path, "is not a number in the design (only numeric parameters are calibrated)");
    p.unit = find_parameter(path) ? find_parameter(path)->unit : "";
    out.push_back(p);
  }
  return out;
}

// --calibrate PATH=LO:HI[:log]; default: the effective piston pressure within +-15 % of the
// design's (it is an estimate: the supply pressure is known, the losses to the piston are not).
std::vector<identify::FitParam> uncertain_params(const Scenario& s, const api::ExplainOptions& o) {
  if (o.no_calibrate) return {};
  if (o.calibrate.empty()) {
    const double p = s.pneumatics.p_max;
    return {{"pneumatics.p_max", "Pa", 0.85 * p, 1.15 * p, false, p}};
  }
  return parse_fit_params(s, o.calibrate, "--calibrate");
}

// --nuisance PATH=LO:HI[:log] (docs/explain.md "Nuisance shifts"); default: the pressure time
// constant within +-15 % of the design's (calibrated in stage 4 of docs/calibration.md, not by
// explain's default; +-15 % estimated, the same margin as the default calibration of p_max), none
// with --no-calibrate or --nuisance none.
std::vector<identify::FitParam> nuisance_params(const Scenario& s, const api::ExplainOptions& o) {
  if (o.nuisance.size() == 1 && o.nuisance[0] == "none") return {};
  if (o.nuisance.empty()) {
    if (o.no_calibrate) return {};
    const double tau = s.pneumatics.tau;
    return {{"pneumatics.tau", "s", 0.85 * tau, 1.15 * tau, false, tau}};
  }
  for (const std::string& arg : o.nuisance)
    if (arg == "none") throw InputError("--nuisance", arg, "'none' cannot be combined with PATH=LO:HI shifts");
  return parse_fit_params(s, o.nuisance, "--nuisance");
}

// The value of a candidate's magnitude at which it changes nothing (docs/explain.md "Detection
// limits"): the design's own value when the design enables it, else 1 for the vent ratio (eq. 2's
// single time constant), infinity for a stiffness (a rigid belt or flexure), 0 for the others (a
// drag, a delay, an offset).
double baseline_value(const Scenario& design, const CandidateInfo& info) {
  if (info.fitted.empty()) return NAN;
  const std::string pre = "extensions." + info.id + ".";
  std::string enabled = pre + "enabled";
  std::replace(enabled.begin(), enabled.end(), '.', '/');
  const Json on = scenario_to_json(design).value(Json::json_pointer("/" + enabled), Json());
  if (on.is_boolean() && on.get<bool>()) return scenario_number(design, pre + info.fitted[0].name);
  if (info.id == "pressure_asymmetry") return 1.0;
  if (info.id == "ground_compliance" || info.id == "lateral_hip_flexure") return INFINITY;
  return 0.0;
}

std::vector<identify::Candidate> candidate_list(const Scenario& design, const api::ExplainOptions& o) {
  const std::vector<std::string>& ids = o.candidates;  // CLI11 splits "a,b" (delimiter ',')
  std::vector<identify::Candidate> out;
  for (const CandidateInfo& info : candidate_registry()) {
    if (!ids.empty() && std::find(ids.begin(), ids.end(), info.id) == ids.end()) continue;
    identify::Candidate c;
    c.id = info.id;
    c.description = info.description;
    const std::string pre = "extensions." + info.id + ".";
    c.fixed.emplace_back(pre + "enabled", true);
    for (const CandidateParam& p : info.fitted) c.params.push_back({pre + p.name, p.unit, p.lo, p.hi, p.log_scale});
    for (const auto& k : info.coupled) c.coupled.push_back({pre + k.param, pre + k.of, k.factor});
    c.baseline_value = baseline_value(design, info);
    out.push_back(c);
  }
  for (const std::string& id : ids)
    if (!find_candidate(id)) {
      std::string known;
      for (const CandidateInfo& info : candidate_registry()) known += (known.empty() ? "" : ", ") + info.id;
      throw InputError("--candidates", id, "unknown candidate (known: " + known + ")");
    }
  return out;
}

// The residual figure (report/figures.h); a gnuplot that is missing or fails costs the figure only.
void write_figure(const nlohmann::ordered_json& report, const std::string& png) {
  const std::string script = png + ".gp";
  const std::string text = plot::residual_figure_script(report, std::filesystem::path(png).filename().string());
  try {
    plot::run_gnuplot(script, text, png);
  } catch (const std::runtime_error& e) {
    std::cerr << "sprawl explain: no residual figure (" << e.what() << "); the script is " << script << "\n";
  }
}

// The run journal of --journal FILE (docs/explain.md "Journal and resume"), on doe::JsonlJournal:
// line 1 {"journal": "sprawl-explain", "version": 2, "design": SOURCE, "hash": HASH}, HASH the
// FNV-1a of the design's JSON after the --set overrides (its simulation settings included: a run's
// summary depends on nothing else but the run's own sets, which are in its key); every further
// line one finished simulation {"key": the memo key of its sets, "refused": bool, "summary": {...}}.
// Not in the hash, as they change no run: --jobs, --max-time, the measured data, the candidates
// and the search settings (a journal serves any explain of the same design).
class ExplainJournal {
 public:
  // 2: the signed speed (2026-12-24). Older journals are refused (doe::journal_header_hash, then kOlder).
  static constexpr int kVersion = 2;
  static constexpr const char* kOlder =  // after doe::older_journal_reason
      "give --journal a new file, or delete the journal to start over";

  ExplainJournal(const std::string& path, const Scenario& design, const std::string& source, bool quiet)
      : path_(path), records_(std::make_shared<std::map<std::string, nlohmann::json>>()) {
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx",
                  static_cast<unsigned long long>(doe::fnv1a64(scenario_to_json(design).dump())));
    hash_ = hex;
    const std::string header = nlohmann::ordered_json{
        {"journal", "sprawl-explain"},
        {"version", kVersion},
        {"design", source},
        {"hash", hash_}}.dump();
    jsonl_ = std::make_unique<doe::JsonlJournal>(
        path,
        doe::JsonlJournalMessages{"explain",
                                  "another process is using this journal (it is locked): one explain per journal",
                                  "its run will be simulated again", "--journal"},
        doe::JsonlJournalHooks{
            [this, &source](const std::string& line) { check_header(line, source); },
            [this](const std::string& line, std::size_t line_no, bool last) { return accept(line, line_no, last); },
            [header] { return header; }},
        quiet);
    // For tests: SPRAWL_EXPLAIN_TEST_DIE_AFTER=N kills this process (SIGKILL, as kill -9 would)
    // right after its N-th journal line, so a test can stop an explain at a known point.
    if (const char* die = std::getenv("SPRAWL_EXPLAIN_TEST_DIE_AFTER")) die_after_ = std::atol(die);
  }

  std::shared_ptr<const std::map<std::string, nlohmann::json>> records() const { return records_; }

  // Appends one finished simulation, durable (fsync) before it returns. Thread-safe.
  void append(const std::string& key, const nlohmann::json& summary, bool refused) {
    const std::string line = nlohmann::ordered_json{{"key", key}, {"refused", refused}, {"summary", summary}}.dump();
    std::lock_guard<std::mutex> lock(mutex_);
    jsonl_->append(line);
    if (++appended_ == die_after_) ::kill(::getpid(), SIGKILL);
  }

 private:
  void check_header(const std::string& line, const std::string& source) const {
    const std::string hash = doe::journal_header_hash(path_, line, "explain", kVersion,
                                                      ": give --journal a new file or an explain journal", kOlder);
    if (hash != hash_) {
      const nlohmann::json h = nlohmann::json::parse(line);  // an object: journal_header_hash checked it
      throw InputError(path_, "hash",
                       "this journal was written for another design (journal hash " + hash + ", design '" +
                           (h.contains("design") && h["design"].is_string() ? h["design"].get<std::string>() : "?") +
                           "'; now '" + source + "' hash " + hash_ +
                           "): the design or its --set overrides changed. Use another journal file, or delete "
                           "this one to start over");
    }
  }

  bool accept(const std::string& line, std::size_t line_no, bool last) {
    const nlohmann::json r = nlohmann::json::parse(line, nullptr, false);
    // What identify::Explainer reads back from a summary must have its type, or the file is
    // damaged: a string status, and a string failure_reason when there is one.
    const auto string_or_absent = [](const nlohmann::json& s, const char* k) {
      return !s.contains(k) || s[k].is_string();
    };
    const bool shaped = r.is_object() && r.contains("key") && r["key"].is_string() && r.contains("refused") &&
                        r["refused"].is_boolean() && r.contains("summary") && r["summary"].is_object() &&
                        string_or_absent(r["summary"], "status") && string_or_absent(r["summary"], "failure_reason");
    if (!shaped) {
      if (last) return false;  // torn: dropped, its run simulated again
      throw InputError(path_, "line " + std::to_string(line_no),
                       "not an explain run record, and not the last line: the journal is damaged");
    }
    if (!records_->emplace(r["key"].get<std::string>(), r["summary"]).second)
      throw InputError(path_, "line " + std::to_string(line_no), "a run appears twice: the journal is damaged");
    return true;
  }

  std::string path_, hash_;
  std::shared_ptr<std::map<std::string, nlohmann::json>> records_;
  std::unique_ptr<doe::JsonlJournal> jsonl_;
  std::mutex mutex_;
  long appended_ = 0, die_after_ = -1;
};

}  // namespace
}  // namespace sprawl::cli

namespace sprawl::api {

std::pair<std::string, std::string> explain_output_paths(const ExplainOptions& o) {
  std::string extended_path = o.extended, figure = o.figure;
  if (!o.out.empty() && o.out != "-") {
    const std::filesystem::path out(o.out);
    const std::string stem = (out.parent_path() / out.stem()).string();
    if (extended_path.empty()) extended_path = stem + "_extended_design.json";
    if (figure.empty()) figure = stem + "_residuals.png";
  }
  return {extended_path, figure};
}

nlohmann::ordered_json explain(const ExplainOptions& o) {
  using namespace cli;
  if (!o.journal.empty()) {
    // The report and the files beside it are written over at the end: never onto the journal.
    const auto [extended_path, figure] = explain_output_paths(o);
    const auto same = [&o](const std::string& p) {
      std::error_code a, b;
      return !p.empty() && p != "-" &&
             std::filesystem::weakly_canonical(p, a) == std::filesystem::weakly_canonical(o.journal, b) && !a && !b;
    };
    for (const auto& [option, p] :
         {std::pair<std::string, std::string>{"--out", o.out}, {"--extended", extended_path}, {"--figure", figure}})
      if (same(p))
        throw InputError(o.journal, "--journal",
                         "is also the " + option + " file, which would be written over it: give them different files");
  }
  std::string source;
  const Scenario design = cli::resolve_design(o.design, o.sets, &source);
  const identify::MeasuredData data = identify::load_measured(o.measured, {});
  identify::ExplainSettings st;
  st.uncertain = uncertain_params(design, o);
  st.nuisance_shifts = nuisance_params(design, o);
  for (const identify::FitParam& n : st.nuisance_shifts)
    for (const identify::FitParam& u : st.uncertain)
      if (n.path == u.path)
        throw InputError("--nuisance", n.path, "is calibrated already (--calibrate): a shift of it is the baseline");
  st.starts = o.starts;
  if (st.starts < 1) throw InputError("--starts", std::to_string(st.starts), "expected at least 1");
  st.folds = o.folds;
  st.jobs = o.jobs;
  st.scan_points = o.scan;
  st.max_evaluations = o.max_evals;
  st.fold_max_evaluations = o.fold_evals;
  st.max_time_s = o.max_time;
  if (!std::isfinite(st.max_time_s) || st.max_time_s < 0)
    throw InputError("--max-time", std::to_string(st.max_time_s),
                     "expected a finite number of seconds >= 0 (0 = no limit)");
  if (st.jobs < 1) throw InputError("--jobs", std::to_string(st.jobs), "expected at least 1");
  if (st.max_evaluations < 1)
    throw InputError("--max-evaluations", std::to_string(st.max_evaluations), "expected at least 1");
  if (st.scan_points < 0) throw InputError("--scan", std::to_string(st.scan_points), "expected at least 0");
  if (st.fold_max_evaluations < 1)
    throw InputError("--fold-evaluations", std::to_string(st.fold_max_evaluations),
                     "expected at least 1 (evaluations per free parameter and sweep of a fold's refit; < 3: no refit)");
  // Proposals to separate ambiguous candidates: the measured conditions, and each of them at the
  // stride periods of Fig. 4 unless the user gives --propose PATH=V1,V2,...
  std::vector<std::string> props = o.proposals;
  if (props.empty()) props.push_back("gait.stride_period=0.08,0.10,0.13,0.16,0.20");
  for (const identify::Experiment& e : data.experiments) st.proposals.push_back(e.conditions);
  for (const std::string& arg : props) {
    const auto eq = arg.find('=');
    if (eq == std::string::npos) throw InputError("--propose", arg, "expected PATH=V1,V2,...");
    const std::string path = arg.substr(0, eq);
    check_parameter_path(path, "--propose");
    for (const std::string& v : split(arg.substr(eq + 1), ','))
      for (const identify::Experiment& e : data.experiments) {
        identify::Sets s;
        for (const auto& c : e.conditions)
          if (c.first != path) s.push_back(c);
        s.emplace_back(path, parse_set_value(v, path));  // a bad value is an InputError, not a parse_error
        st.proposals.push_back(s);
      }
  }
  const std::vector<identify::Candidate> cands = candidate_list(design, o);
  // Every condition path must be a parameter path (identify::load_measured checks them too).
  const identify::SummaryFn run = [&design](const identify::Sets& sets) -> nlohmann::json {
    std::vector<std::pair<std::string, Json>> s;
    for (const auto& [p, v] : sets) s.emplace_back(p, Json::parse(v.dump()));
    // A fixed label, not the design's path: a refusal reason is journaled and read back by any
    // explain of the same hash, which ignores where the design file is.
    const Scenario sc = apply_overrides(design, s, "design");
    return nlohmann::json::parse(run_summary(run_scenario(sc), sc).dump());
  };
  const auto progress = [quiet = o.quiet](const std::string& line) {
    if (!quiet) std::cerr << "sprawl explain: " << line << "\n";
  };
  // The run journal: opened (and locked) by the rank that runs the workflow only.
  std::unique_ptr<ExplainJournal> journal;
  bool root_rank = true;
#ifdef SPRAWL_WITH_MPI
  root_rank = !mpi::is_worker();
#endif
  if (!o.journal.empty() && root_rank) {
    journal = std::make_unique<ExplainJournal>(o.journal, design, source, o.quiet);
    st.journaled = journal->records();
    st.on_run = [j = journal.get()](const std::string& key, const nlohmann::json& summary, bool refused) {
      j->append(key, summary, refused);
    };
    progress(st.journaled->empty()
                 ? "journal " + o.journal + ": new, every run is recorded"
                 : "resumed " + std::to_string(st.journaled->size()) + " runs from the journal " + o.journal);
  }
  nlohmann::ordered_json report;
#ifdef SPRAWL_WITH_MPI
  if (mpi::size() > 1) {
    // Rank 0 runs the workflow on one thread per slot of the job (--jobs per rank), and every
    // simulation goes to a free thread of some rank as the JSON text of its sets; the summary comes
    // back as JSON text (the local summary function goes through text too: the same numbers).
    const mpi::TextFn compute = [&run](const std::string& text) {
      identify::Sets sets;
      for (const auto& kv : nlohmann::json::parse(text)) sets.emplace_back(kv.at(0).get<std::string>(), kv.at(1));
      return run(sets).dump();
    };
    const int threads = mpi::threads_per_rank(st.jobs);
    if (!o.quiet && !mpi::is_worker())
      std::cerr << "sprawl explain: " << data.experiments.size() << " experiments, " << cands.size() << " candidates, "
                << st.uncertain.size() << " uncertain parameters, " << mpi::size() << " ranks x " << threads
                << (threads == 1 ? " thread" : " threads") << " each\n";
    const bool root = mpi::distribute(st.jobs, compute, [&](const mpi::TextFn& remote, int slots) {
      identify::ExplainSettings rs = st;
      rs.jobs = slots;
      const identify::SummaryFn remote_run = [&remote](const identify::Sets& sets) {
        nlohmann::json text = nlohmann::json::array();
        for (const auto& [p, v] : sets) text.push_back({p, v});
        return nlohmann::json::parse(remote(text.dump()));
      };
      report = identify::explain(data, cands, rs, remote_run, progress);
    });
    if (!root) return nlohmann::ordered_json();  // null: a worker rank reports nothing
  } else
#endif
  {
    if (!o.quiet)
      std::cerr << "sprawl explain: " << data.experiments.size() << " experiments, " << cands.size() << " candidates, "
                << st.uncertain.size() << " uncertain parameters, " << st.jobs << " jobs\n";
    report = identify::explain(data, cands, st, run, progress);
  }

  // The extended design, as a file that `sprawl simulate` runs.
  std::vector<std::pair<std::string, Json>> ext;
  for (auto it = report["extended_sets"].begin(); it != report["extended_sets"].end(); ++it)
    ext.emplace_back(it.key(), Json::parse(it->dump()));
  const Scenario extended = apply_overrides(design, ext, "explain");
  report["extended_design"] = scenario_to_json(extended);
  nlohmann::ordered_json head;
  head["design"] = source;
  head["measured"] = o.measured;
  head["measured_name"] = data.name;
  for (auto it = report.begin(); it != report.end(); ++it) head[it.key()] = *it;
  report = head;

  const auto [extended_path, figure] = explain_output_paths(o);
  if (!o.out.empty()) write_output(o.out, report.dump(2) + "\n");
  if (!extended_path.empty()) write_output(extended_path, report["extended_design"].dump(2) + "\n");
  if (!figure.empty() && report["baseline"].contains("residuals")) write_figure(report, figure);
  return report;
}

}  // namespace sprawl::api

namespace sprawl::cli {
namespace {

int run_explain() {
  const nlohmann::ordered_json report = api::explain(g_ex);
  if (report.is_null()) return 0;  // an MPI worker rank: rank 0 reports
  if (g_ex.out.empty()) std::cout << report.dump(2) << "\n";
  const auto [extended_path, figure] = api::explain_output_paths(g_ex);
  const std::string source = report["design"].get<std::string>();
  const std::string measured_name = report["measured_name"].get<std::string>();
  // The readable summary.
  const auto& b = report["baseline"];
  std::printf("explain %s against %s (%d observations, %d experiments)\n", source.c_str(), measured_name.c_str(),
              b["observations"].get<int>(), b["experiments"].get<int>());
  const auto runs_line = [&report] {
    std::printf("%ld simulations in %.1f s%s", report["runs"].get<long>(), report["elapsed_s"].get<double>(),
                report["time_limit_reached"] == true ? " (time limit reached)" : "");
    if (!g_ex.journal.empty())
      std::printf(" (%ld read back from the journal %s, %ld simulated now)", report["runs_journaled"].get<long>(),
                  g_ex.journal.c_str(), report["runs_simulated"].get<long>());
    std::printf("\n");
  };
  if (!b.contains("cost")) {  // the time limit stopped the baseline's calibration
    std::printf(
        "cause: incomplete: the time limit of %g s was reached before the baseline was calibrated; no candidate "
        "was fitted (raise --max-time)\n",
        g_ex.max_time);
    runs_line();
    if (!extended_path.empty()) std::printf("design (unchanged): %s\n", extended_path.c_str());
    return 0;
  }
  std::printf("  design as given     cost %10.2f\n", b["cost_as_given"].get<double>());
  std::printf("  baseline            cost %10.2f  held-out %10.2f  BIC %10.2f  calibrated %s\n",
              b["cost"].get<double>(), b["holdout_cost"].get<double>(), b["bic"].get<double>(),
              b["calibrated"].dump().c_str());
  std::printf("  worst residuals of the baseline:");
  std::vector<std::pair<double, std::string>> worst;
  for (const auto& r : b["residuals"])
    worst.emplace_back(r["z"].is_number() ? -std::abs(r["z"].get<double>()) : -1e300,
                       r["experiment"].get<std::string>() + ":" + r["observable"].get<std::string>() +
                           " z=" + (r["z"].is_number() ? std::to_string(r["z"].get<double>()) : std::string("n/a")));
  std::sort(worst.begin(), worst.end());
  for (std::size_t i = 0; i < std::min<std::size_t>(3, worst.size()); ++i) std::printf(" %s;", worst[i].second.c_str());
  std::printf("\n");
  // The candidates, then the nuisance shifts (rival explanations with no missing physics).
  for (const char* list : {"candidates", "nuisance_shifts"})
    for (const auto& c : report[list]) {
      if (c["complete"] == false) {
        std::printf("  %-20s not fitted (time limit)\n", c["id"].get<std::string>().c_str());
        continue;
      }
      std::printf("  %-20s cost %10.2f  held-out %10.2f  BIC %10.2f  dBIC %+9.2f %s  %s\n",
                  c["id"].get<std::string>().c_str(), c["train_cost"].get<double>(), c["holdout_cost"].get<double>(),
                  c["bic"].get<double>(), c["delta_bic"].get<double>(), c["beats_baseline"] == true ? "beats" : "     ",
                  c["params"].dump().c_str());
    }
  for (const char* list : {"candidates", "nuisance_shifts"})
    for (const auto& c : report[list])
      if (c.contains("profile") && c["profile"].is_object() && c["profile"].value("computed", true)) {
        const auto& iv = c["profile"]["interval"];
        std::printf("  profile of %s: magnitude within [%s%.4g, %.4g%s] (level %.2f), no-effect cost %+.2f: %s\n",
                    c["id"].get<std::string>().c_str(), iv["lo_open"] == true ? "<=" : "",
                    iv["magnitude_lo"].get<double>(), iv["magnitude_hi"].get<double>(),
                    iv["hi_open"] == true ? "+" : "", c["profile"]["level"].get<double>(),
                    c["profile"]["null_cost"].get<double>() - c["profile"]["min_cost"].get<double>(),
                    c["profile"]["contains_null"] == true ? "contains no effect: not named" : "excludes no effect");
      } else if (c.contains("profile_skipped") && c["profile_skipped"].is_string()) {
        std::printf("  profile of %s: skipped, %s\n", c["id"].get<std::string>().c_str(),
                    c["profile_skipped"].get<std::string>().c_str());
      }
  std::printf("cause: %s", report["cause"].get<std::string>().c_str());
  if (report["nuisance_shift"].is_object())
    std::printf(" (no missing physics: the nuisance shift %s %s explains the data)",
                report["nuisance_shift"]["id"].get<std::string>().c_str(),
                report["nuisance_shift"]["params"].dump().c_str());
  if (report["cause"] == "incomplete")
    std::printf(" (the time limit of %g s stopped %zu candidates; the finished ones alone say: %s; raise --max-time)",
                g_ex.max_time, report["incomplete_candidates"].size(),
                report["provisional_cause"].is_string() ? report["provisional_cause"].get<std::string>().c_str()
                                                        : "nothing, none finished");
  if (report["cause"] == "ambiguous") {
    std::printf(" between %s", report["ambiguous"].dump().c_str());
    if (report.contains("separating_experiment") && !report["separating_experiment"].is_null())
      std::printf("; to separate them measure %s at %s (predictions differ by %.1f sigma)",
                  report["separating_experiment"]["observable"].get<std::string>().c_str(),
                  report["separating_experiment"]["conditions"].dump().c_str(),
                  report["separating_experiment"]["separation_sigmas"].get<double>());
  }
  if (report["cause"] == "none") {
    // What none means: no candidate above its detection limit (docs/explain.md).
    std::string sep = ":";
    for (const auto& c : report["candidates"]) {
      const std::string id = c["id"].get<std::string>();
      const auto& L = c["detection_limit"];
      if (L.is_null()) {
        std::printf("%s %s: no limit (%s)", sep.c_str(), id.c_str(),
                    c.value("detection_limit_reason", std::string("not computed")).c_str());
      } else if (L["baseline_value"].is_string()) {  // a stiffness: the effect grows as it falls
        std::printf("%s no %s below %.4g %s", sep.c_str(), id.c_str(), L["value"].get<double>(),
                    L["unit"].get<std::string>().c_str());
      } else {  // one-sided: the direction of the probe kept
        const bool up = L["delta"].get<double>() > 0;
        std::printf("%s no %s %s %.4g %s", sep.c_str(), id.c_str(), up ? "above" : "below", L["value"].get<double>(),
                    L["unit"].get<std::string>().c_str());
        if (L["baseline_value"].get<double>() != 0.0)
          std::printf(" (baseline %.4g)", L["baseline_value"].get<double>());
      }
      if (L.is_object() && L["within_bounds"] == false) std::printf(" (outside its bounds)");
      sep = ",";
    }
  }
  // The next experiment for each candidate not detected: the proposal that lowers its limit most.
  for (const auto& c : report["candidates"]) {
    if (!c.contains("next_experiment") || !c["next_experiment"].is_object()) continue;
    const auto& ne = c["next_experiment"];
    std::printf("\n  next experiment for %s: %s (limit %.4g -> %.4g %s)", c["id"].get<std::string>().c_str(),
                ne["conditions"].dump().c_str(), c["detection_limit"]["value"].get<double>(),
                ne["detection_limit"].get<double>(), ne["unit"].get<std::string>().c_str());
  }
  const auto& g = report["gain"];
  std::printf("\ngain: held-out cost %.2f -> %.2f (reduction %.1f %%)\n", g["holdout_cost_before"].get<double>(),
              g["holdout_cost_after"].get<double>(), 100.0 * g["reduction"].get<double>());
  if (!extended_path.empty()) std::printf("extended design: %s\n", extended_path.c_str());
  if (!figure.empty()) std::printf("residual figure: %s\n", figure.c_str());
  runs_line();
  return 0;
}

}  // namespace

void register_explain_commands(CLI::App& app) {
  g_ex_cmd = app.add_subcommand("explain",
                                "from measured data to the missing physics: residuals, the named cause, "
                                "the extended design and its held-out gain (docs/explain.md)");
  g_ex_cmd->add_option("DESIGN", g_ex.design, "the baseline design (default: the shipped Sprawlita)");
  g_ex_cmd->add_option("--set", g_ex.sets, "PATH=VALUE override of the design, repeatable (e.g. simulation.duration)");
  g_ex_cmd->add_option("--measured", g_ex.measured, "measured data (docs/architecture.md, data/measured/*.json)")
      ->required();
  g_ex_cmd->add_option("--out", g_ex.out,
                       "the report (JSON); also writes <out>_extended_design.json and "
                       "<out>_residuals.png beside it");
  g_ex_cmd->add_option("--extended", g_ex.extended, "where to write the extended design");
  g_ex_cmd->add_option("--journal", g_ex.journal,
                       "run journal (JSONL): every finished simulation is recorded; rerun with the same file to "
                       "resume after a crash or --max-time (only for the same design and --set overrides)");
  g_ex_cmd->add_option("--figure", g_ex.figure, "where to write the residual figure (.png)");
  g_ex_cmd->add_option("--candidates", g_ex.candidates, "candidate ids to try, comma-separated (default: all)")
      ->delimiter(',');
  g_ex_cmd->add_option("--calibrate", g_ex.calibrate,
                       "PATH=LO:HI[:log], an uncertain design parameter calibrated first (repeatable; "
                       "default: pneumatics.p_max within +-15 %)");
  g_ex_cmd->add_flag("--no-calibrate", g_ex.no_calibrate,
                     "calibrate no design parameter (and no default nuisance shift)");
  g_ex_cmd->add_option("--nuisance", g_ex.nuisance,
                       "PATH=LO:HI[:log], a design parameter refitted alone as a rival explanation without "
                       "missing physics (repeatable; default: pneumatics.tau within +-15 %; 'none': no shift)");
  g_ex_cmd->add_option("--starts", g_ex.starts, "starts of each candidate's joint fit (the best is kept)")
      ->capture_default_str();
  g_ex_cmd->add_option("--propose", g_ex.proposals,
                       "PATH=V1,V2,... conditions tried to separate ambiguous candidates "
                       "(default: gait.stride_period=0.08,0.10,0.13,0.16,0.20)");
  g_ex_cmd->add_option("--folds", g_ex.folds, "k of the k-fold held-out cost (0: leave one experiment out, k <= 5)")
      ->capture_default_str();
  g_ex_cmd
      ->add_option("--max-time", g_ex.max_time,
                   "wall-clock limit in seconds (0: none); when it stops the search, no cause is claimed "
                   "(cause 'incomplete') and the report says what was not finished")
      ->capture_default_str();
  g_ex_cmd
      ->add_option("--jobs", g_ex.jobs,
                   "simulations at once: candidates fitted in parallel, a fit's experiments on the idle threads")
      ->capture_default_str();
  g_ex_cmd->add_option("--scan", g_ex.scan, "coarse-scan points of each candidate's magnitude")->capture_default_str();
  g_ex_cmd->add_option("--max-evaluations", g_ex.max_evals, "cost evaluations of one fit")->capture_default_str();
  g_ex_cmd
      ->add_option("--fold-evaluations", g_ex.fold_evals,
                   "cost evaluations per free parameter and sweep of one fold's refit (coordinate golden section; < 3: "
                   "no sweep, the fold keeps its start: the full fit's point best for it)")
      ->capture_default_str();
}

int run_explain_commands() { return g_ex_cmd->parsed() ? run_explain() : -1; }

}  // namespace sprawl::cli
