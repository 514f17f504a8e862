#include "identify/calibrate.h"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include "core/error.h"
#include "core/metrics.h"
#include "core/scenario_io.h"
#include "doe/designs.h"
#include "doe/executor.h"
#include "doe/jsonl_journal.h"
#include "doe/seed.h"
#include "doe/study.h"

namespace sprawl::identify {

namespace {

using doe::spec::child;
using doe::spec::item;
using doe::spec::Reader;
using nlohmann::json;
using nlohmann::ordered_json;

// 2: the signed speed (2026-12-24). Older journals are refused (doe::journal_header_hash).
constexpr int kJournalVersion = 2;
constexpr double kFailedRun = 1000.0;       // per failed run in the band (header comment)
constexpr double kFailedReference = 100.0;  // misfit_t3 when the reference run fails
constexpr double kShortfallCap = 100.0;     // c(r) <= ln 100 (header comment)

std::vector<CalParam> read_params(const Reader& in, const json& list, const std::string& key,
                                  const doe::PathValidator& validate) {
  in.array(list, key);
  std::vector<CalParam> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string k = item(key, i);
    const json& p = in.object(list[i], k);
    in.only_keys(p, k, {"path", "unit", "bounds"});
    in.require(p, k, "path");
    in.require(p, k, "bounds");
    CalParam c;
    c.path = in.string(p["path"], child(k, "path"));
    doe::spec::check_path(in, child(k, "path"), c.path, validate);
    if (p.contains("unit")) c.unit = in.string(p["unit"], child(k, "unit"));
    const json& b = in.array(p["bounds"], child(k, "bounds"));
    if (b.size() != 2) in.expected(child(k, "bounds"), b, "[LO, HI]");
    c.lo = in.number(b[0], child(k, "bounds") + "[0]");
    c.hi = in.number(b[1], child(k, "bounds") + "[1]");
    if (!(c.lo < c.hi) || !std::isfinite(c.hi - c.lo)) in.expected(child(k, "bounds"), b, "[LO, HI] with LO < HI");
    if (std::max(std::fabs(c.lo), std::fabs(c.hi)) > 1e12)  // as optimizer bounds (docs/input_limits.md)
      in.expected(child(k, "bounds"), b, "bounds within +-1e12 (docs/input_limits.md)");
    // Inside the parameter's documented range (core/scenario.h), as optimizer bounds: a point
    // outside it could only be refused by the simulator, after the work had started.
    if (const ParamInfo* info = find_parameter(c.path); info && (info->kind == "number" || info->kind == "integer")) {
      const Range& r = info->range;
      const auto inside = [&](double x) {
        return (r.lo_open ? x > r.lo : x >= r.lo) && (r.hi_open ? x < r.hi : x <= r.hi);
      };
      if (!inside(c.lo) || !inside(c.hi))
        in.expected(child(k, "bounds"), b,
                    "bounds inside the range of " + c.path + ": " + (r.lo_open ? "(" : "[") +
                        doe::spec::number_text(r.lo) + ", " + doe::spec::number_text(r.hi) + (r.hi_open ? ")" : "]"));
    }
    out.push_back(c);
  }
  return out;
}

double positive(const Reader& in, const json& v, const std::string& key) {
  const double x = in.number(v, key);
  if (!(x > 0)) in.expected(key, v, "a number > 0");
  return x;
}

std::vector<double> periods(const Reader& in, const json& v, const std::string& key) {
  in.array(v, key);
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(positive(in, v[i], item(key, i)));
  return out;
}

std::string period_key(double t) {
  char s[32];
  std::snprintf(s, sizeof s, "%g", t);
  return s;
}

// One run: its set (path -> value, in the order of the header comment) and key.
struct RunJob {
  ordered_json set;
  std::string key;
  std::uint64_t seed = 0;
};

RunJob make_job(const CalibrationSpec& spec, const Variant* variant, const std::vector<CalParam>& params,
                const std::vector<double>& x, double period) {
  RunJob j;
  j.set = ordered_json::object();
  for (auto it = spec.base.set.begin(); it != spec.base.set.end(); ++it) j.set[it.key()] = *it;
  for (auto it = spec.base.simulation.begin(); it != spec.base.simulation.end(); ++it)
    j.set["simulation." + it.key()] = *it;
  j.set["simulation.duration"] = spec.duration;
  if (variant)
    for (auto it = variant->set.begin(); it != variant->set.end(); ++it) j.set[it.key()] = *it;
  for (std::size_t i = 0; i < params.size(); ++i) j.set[params[i].path] = x[i];
  j.set["gait.stride_period"] = period;
  j.key = j.set.dump();
  j.seed = doe::fnv1a64(j.key);
  return j;
}

// The run store: journal (optional) + the records by key, each as read back from its JSON line
// (so a fresh run and a resumed one give the same doubles).
class RunStore {
 public:
  RunStore(const CalibrationSpec& spec, const Options& o) : quiet_(o.quiet) {
    if (o.out_dir.empty()) return;
    path_ = (std::filesystem::path(o.out_dir) / "runs.jsonl").string();
    const std::string header = ordered_json{
        {"journal", "sprawl-calibrate"},
        {"version", kJournalVersion},
        {"spec", spec.name},
        {"hash", spec.hash}}.dump();
    journal_ = std::make_unique<doe::JsonlJournal>(
        path_,
        doe::JsonlJournalMessages{"calibrate",
                                  "another process is calibrating into the same directory (the journal is locked)",
                                  "its run will be simulated again"},
        doe::JsonlJournalHooks{
            [&](const std::string& line) {
              const std::string hash = doe::journal_header_hash(path_, line, "calibrate", kJournalVersion);
              if (hash != spec.hash)
                throw InputError(path_, "hash",
                                 "this journal was written by a different calibration spec (journal hash " + hash +
                                     ", spec '" + spec.file + "' hash " + spec.hash +
                                     "): the spec, its base design or its measured data changed. Use another output "
                                     "directory, or delete the journal to start over");
            },
            [this](const std::string& line, std::size_t line_no, bool last) { return accept(line, line_no, last); },
            [header] { return header; }},
        quiet_);
    journaled = records_.size();
  }

  bool has(const std::string& key) const { return records_.count(key) > 0; }
  const doe::RunRecord& get(const std::string& key) const { return records_.at(key); }

  // Stores a freshly computed run (thread-safe).
  void put(const RunJob& job, const doe::RunRecord& r) {
    ordered_json line = {
        {"key", job.key}, {"seed", job.seed}, {"status", r.status}, {"failure_reason", r.failure_reason}};
    ordered_json resp = ordered_json::object();
    for (auto it = r.responses.begin(); it != r.responses.end(); ++it)
      if (it.key() != "wall_time_s") resp[it.key()] = *it;  // the only response that is not deterministic
    line["responses"] = resp;
    const std::string text = line.dump();
    std::lock_guard<std::mutex> lock(mutex_);
    if (journal_) journal_->append(text);
    store(ordered_json::parse(text));
    ++simulated;
  }

  std::size_t simulated = 0, journaled = 0;

 private:
  void store(const ordered_json& r) {
    doe::RunRecord rec;
    rec.status = r["status"].get<std::string>();
    rec.failure_reason = r["failure_reason"].get<std::string>();
    rec.responses = r["responses"];
    records_[r["key"].get<std::string>()] = rec;
  }
  bool accept(const std::string& line, std::size_t line_no, bool last) {
    const ordered_json r = ordered_json::parse(line, nullptr, false);
    const bool shaped = r.is_object() && r.contains("key") && r["key"].is_string() && r.contains("status") &&
                        r["status"].is_string() && r.contains("failure_reason") && r["failure_reason"].is_string() &&
                        r.contains("responses") && r["responses"].is_object() && r.contains("seed");
    if (!shaped) {
      if (last) return false;
      throw InputError(path_, "line " + std::to_string(line_no),
                       "not a run record, and not the last line: the journal is damaged");
    }
    if (records_.count(r["key"].get<std::string>()))
      throw InputError(path_, "line " + std::to_string(line_no), "a run appears twice: the journal is damaged");
    store(r);
    return true;
  }

  bool quiet_;
  std::string path_;
  std::map<std::string, doe::RunRecord> records_;
  std::mutex mutex_;
  std::unique_ptr<doe::JsonlJournal> journal_;
};

// Runs every job not in the store, `jobs` at a time. An evaluator's InputError is rethrown (the
// first in job order); any other exception becomes a failed record.
void run_all(const std::vector<RunJob>& jobs, const doe::Evaluator& evaluate, RunStore& store, int n_jobs) {
  std::vector<const RunJob*> todo;
  std::map<std::string, bool> seen;
  for (const RunJob& j : jobs)
    if (!store.has(j.key) && !seen[j.key]) {
      seen[j.key] = true;
      todo.push_back(&j);
    }
  std::vector<std::exception_ptr> errors(todo.size());
  doe::parallel_for(todo.size(), n_jobs, [&](std::size_t i) {
    try {
      doe::RunRequest req;
      req.run_index = 0;  // a run is known by its key: no index that depends on what is already journaled
      req.seed = todo[i]->seed;
      req.set = todo[i]->set;
      doe::RunRecord r;
      try {
        r = evaluate(req);
      } catch (const InputError&) {
        throw;
      } catch (const std::exception& e) {
        r.status = "failed";
        r.failure_reason = e.what();
        r.responses = ordered_json::object();
      }
      store.put(*todo[i], r);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

const char* const kAtRef[] = {"speed",       "period1",           "period1_residual",          "speed_cv",
                              "delta_com_z", "delta_theta_front", "delta_theta_middle",        "delta_theta_rear",
                              "delta_pitch", "mean_pitch",        "rear_body_contact_fraction"};

ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); }

// The optional terms appear only when the spec enables them (a spec without them writes what it
// wrote before they existed).
ordered_json terms_json(const CalibrationSpec& spec, const Terms& t, bool robust) {
  ordered_json j = {{"misfit_t3", num(t.misfit_t3)},
                    {"shape", num(t.shape)},
                    {"level", num(t.level)},
                    {"period1", num(t.period1)},
                    {"failed", num(t.failed)}};
  if (!spec.no_failure.empty()) j["no_failure"] = num(t.no_failure);
  if (spec.band_period1_on) j["band_period1"] = num(t.band_period1);
  if (robust) j["robust"] = num(t.robust);  // not with --score: no point to perturb
  return j;
}

// The no_failure periods that are not out-of-band periods: extra runs.
std::vector<double> extra_periods(const CalibrationSpec& spec) {
  std::vector<double> out;
  for (double t : spec.no_failure)
    if (std::find(spec.out_of_band.begin(), spec.out_of_band.end(), t) == spec.out_of_band.end()) out.push_back(t);
  return out;
}

struct Evaluation {
  double J = 0;
  ordered_json record;
  std::uint64_t ref_seed = 0;
};

class Scorer {
 public:
  Scorer(const CalibrationSpec& spec, const doe::Evaluator& evaluate, const Options& o)
      : spec_(spec), evaluate_(evaluate), options_(o), store_(spec, o) {}

  // Evaluates points of one variant (nullptr: the design as it is) and records each.
  std::vector<Evaluation> evaluate(const Variant* v, const std::vector<std::vector<double>>& xs,
                                   const std::string& phase) {
    const std::vector<CalParam> params = v ? spec_.variant_params(*v) : std::vector<CalParam>{};
    std::vector<double> ts = {spec_.t_ref};
    ts.insert(ts.end(), spec_.in_band.begin(), spec_.in_band.end());
    ts.insert(ts.end(), spec_.out_of_band.begin(), spec_.out_of_band.end());
    const std::vector<double> extra = extra_periods(spec_);
    ts.insert(ts.end(), extra.begin(), extra.end());
    // Per point: the runs at ts, then the robustness perturbations at the reference period (none
    // without a point's parameters: --score scores the design as it is).
    const int n_rob = params.empty() ? 0 : spec_.robustness.count(params.size());
    const std::size_t per_point = ts.size() + static_cast<std::size_t>(n_rob);
    std::vector<RunJob> jobs;
    for (const auto& x : xs) {
      for (double t : ts) jobs.push_back(make_job(spec_, v, params, x, t));
      for (int k = 0; k < n_rob; ++k)
        jobs.push_back(make_job(spec_, v, params, perturbed(spec_.robustness, params, x, k), spec_.t_ref));
    }
    run_all(jobs, evaluate_, store_, options_.jobs);
    std::vector<Evaluation> out;
    for (std::size_t p = 0; p < xs.size(); ++p) {
      const RunJob* j = &jobs[p * per_point];
      const doe::RunRecord& ref = store_.get(j[0].key);
      std::vector<doe::RunRecord> band, outer, never_fail, rob;
      for (std::size_t i = 0; i < spec_.in_band.size(); ++i) band.push_back(store_.get(j[1 + i].key));
      for (std::size_t i = 0; i < spec_.out_of_band.size(); ++i)
        outer.push_back(store_.get(j[1 + spec_.in_band.size() + i].key));
      for (double t : spec_.no_failure) {
        const std::size_t i =
            static_cast<std::size_t>(std::find(ts.begin() + 1 + spec_.in_band.size(), ts.end(), t) - ts.begin());
        never_fail.push_back(store_.get(j[i].key));
      }
      for (int k = 0; k < n_rob; ++k) rob.push_back(store_.get(j[ts.size() + static_cast<std::size_t>(k)].key));
      Terms t = joint_cost(spec_.table2, spec_.weights, ref, band, outer);
      t.no_failure = no_failure_cost(spec_.weights, never_fail);
      if (spec_.band_period1_on) t.band_period1 = band_period1_cost(spec_.weights, spec_.t_ref, spec_.in_band, band);
      if (n_rob > 0) t.robust = robust_cost(spec_.robustness, spec_.weights, rob);
      Evaluation e;
      e.J = t.J();
      e.ref_seed = j[0].seed;
      ordered_json rec;
      rec["phase"] = phase;
      rec["variant"] = v ? v->name : "";
      ordered_json x = ordered_json::object();
      for (std::size_t i = 0; i < params.size(); ++i) x[params[i].path] = xs[p][i];
      rec["x"] = x;
      rec["J"] = num(e.J);
      rec["terms"] = terms_json(spec_, t, n_rob > 0);
      ordered_json at = {{"status", ref.status}, {"failure_reason", ref.failure_reason}};
      for (const char* k : kAtRef) at[k] = ref.responses.contains(k) ? ref.responses[k] : ordered_json(nullptr);
      rec["at_ref"] = at;
      ordered_json speeds = ordered_json::object(), seeds = ordered_json::object();
      for (std::size_t i = 0; i < ts.size(); ++i) {
        const doe::RunRecord& r = store_.get(j[i].key);
        if (i > 0)
          speeds[period_key(ts[i])] =
              r.status == "ok" && r.responses.contains("speed") ? r.responses["speed"] : ordered_json(nullptr);
        seeds[period_key(ts[i])] = j[i].seed;
      }
      rec["shape_speeds"] = speeds;
      rec["seeds"] = seeds;
      if (!spec_.no_failure.empty()) {
        ordered_json st = ordered_json::object();
        for (std::size_t i = 0; i < spec_.no_failure.size(); ++i)
          st[period_key(spec_.no_failure[i])] = never_fail[i].status;
        rec["no_failure_status"] = st;
      }
      if (n_rob > 0) {
        ordered_json rl = ordered_json::array();
        for (int k = 0; k < n_rob; ++k) {
          const doe::RunRecord& r = rob[static_cast<std::size_t>(k)];
          ordered_json moved = ordered_json(nullptr);  // one at a time: the parameter moved and its value
          if (spec_.robustness.mode == Robustness::Mode::OneAtATime) {
            const std::size_t i = static_cast<std::size_t>(k) / 2;
            moved = {{"path", params[i].path}, {"value", perturbed(spec_.robustness, params, xs[p], k)[i]}};
          }
          rl.push_back({{"status", r.status},
                        {"period1", r.responses.contains("period1") ? r.responses["period1"] : ordered_json(nullptr)},
                        {"period1_residual", r.responses.contains("period1_residual") ? r.responses["period1_residual"]
                                                                                      : ordered_json(nullptr)},
                        {"seed", j[ts.size() + static_cast<std::size_t>(k)].seed}});
          if (!moved.is_null()) rl.back()["moved"] = moved;
        }
        rec["robust_runs"] = rl;
      }
      log.push_back(rec);
      e.record = rec;
      out.push_back(e);
    }
    return out;
  }

  std::size_t simulated() const { return store_.simulated; }
  std::size_t journaled() const { return store_.journaled; }
  ordered_json log = ordered_json::array();

 private:
  const CalibrationSpec& spec_;
  const doe::Evaluator& evaluate_;
  const Options& options_;
  RunStore store_;
};

// NLopt objective over unit coordinates.
struct NmContext {
  Scorer* scorer;
  const Variant* variant;
  std::vector<CalParam> params;
  double best_J;
  std::vector<double> best_x;
  std::exception_ptr error;
  nlopt_opt opt = nullptr;
};

std::vector<double> to_x(const std::vector<CalParam>& params, const double* u) {
  std::vector<double> x(params.size());
  for (std::size_t i = 0; i < params.size(); ++i)
    x[i] = params[i].lo + (params[i].hi - params[i].lo) * std::min(1.0, std::max(0.0, u[i]));
  return x;
}

double nm_objective(unsigned, const double* u, double*, void* data) {
  auto* c = static_cast<NmContext*>(data);
  try {
    const std::vector<double> x = to_x(c->params, u);
    const double J = c->scorer->evaluate(c->variant, {x}, "refine")[0].J;
    if (J < c->best_J) {
      c->best_J = J;
      c->best_x = x;
    }
    return std::isfinite(J) ? J : HUGE_VAL;
  } catch (...) {
    c->error = std::current_exception();  // an exception must not cross NLopt's C frames
    nlopt_force_stop(c->opt);
    return HUGE_VAL;
  }
}

std::string fmt(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.2f", v);
  return s;
}

}  // namespace

std::vector<CalParam> CalibrationSpec::variant_params(const Variant& v) const {
  std::vector<CalParam> out = params;
  out.insert(out.end(), v.params.begin(), v.params.end());
  return out;
}

CalibrationSpec load_calibration_spec(const std::string& file, const doe::PathValidator& validate) {
  return parse_calibration_spec(Reader(file).parse_file(), file, validate);
}

CalibrationSpec parse_calibration_spec(const json& j, const std::string& file, const doe::PathValidator& validate) {
  const Reader in(file);
  in.object(j, "");
  in.only_keys(j, "",
               {"name", "description", "base", "simulation", "variants", "parameters", "table2", "shape_periods",
                "weights", "robustness", "lhs", "refine"});
  for (const char* k : {"base", "variants", "parameters", "table2", "shape_periods", "weights", "lhs", "refine"})
    in.require(j, "", k);
  CalibrationSpec s;
  s.file = file;
  s.canonical = j;
  s.name = j.contains("name") ? in.string(j["name"], "name") : "calibration";
  if (j.contains("description")) s.description = in.string(j["description"], "description");

  // base: the study reader's "design" and "set" (and "simulation"), plus this spec's duration.
  const json& base = in.object(j["base"], "base");
  in.only_keys(base, "base", {"design", "set", "duration"});
  in.require(base, "base", "design");
  json for_reader = j;
  for_reader["base"].erase("duration");
  doe::spec::PathOwners owners(in);
  s.base = doe::spec::read_base(in, for_reader, validate, owners);
  if (base.contains("duration")) s.duration = positive(in, base["duration"], "base.duration");

  s.params = read_params(in, j["parameters"], "parameters", validate);
  const json& vs = in.array(j["variants"], "variants");
  if (vs.empty()) in.expected("variants", vs, "at least one variant");
  for (std::size_t i = 0; i < vs.size(); ++i) {
    const std::string k = item("variants", i);
    const json& v = in.object(vs[i], k);
    in.only_keys(v, k, {"name", "set", "parameters"});
    in.require(v, k, "name");
    Variant var;
    var.name = in.string(v["name"], child(k, "name"));
    for (const Variant& other : s.variants)
      if (other.name == var.name) in.expected(child(k, "name"), v["name"], "a name no other variant has");
    // Within a variant, every path has one owner: base.set, simulation, the variant's set or a parameter.
    doe::spec::PathOwners own(in);
    for (auto it = s.base.set.begin(); it != s.base.set.end(); ++it) own.claim(it.key(), child("base.set", it.key()));
    for (auto it = s.base.simulation.begin(); it != s.base.simulation.end(); ++it)
      own.claim("simulation." + it.key(), child("simulation", it.key()));
    if (v.contains("set")) {
      const json& set = in.object(v["set"], child(k, "set"));
      for (const auto& [path, value] : set.items()) {
        const std::string key = child(child(k, "set"), path);
        doe::spec::check_path(in, key, path, validate);
        doe::spec::check_scalar(in, key, value);
        own.claim(path, key);
        var.set[path] = value;
      }
    }
    if (v.contains("parameters")) var.params = read_params(in, v["parameters"], child(k, "parameters"), validate);
    for (std::size_t p = 0; p < s.params.size(); ++p) own.claim(s.params[p].path, item("parameters", p) + ".path");
    for (std::size_t p = 0; p < var.params.size(); ++p)
      own.claim(var.params[p].path, item(child(k, "parameters"), p) + ".path");
    for (const char* fixed : {"gait.stride_period", "simulation.duration"})
      for (const CalParam& p : s.variant_params(var))
        if (p.path == fixed) in.fail(k, std::string(fixed) + " is set by the calibration itself, not a parameter");
    if (s.variant_params(var).empty()) in.fail(child(k, "parameters"), "the variant has no parameter to calibrate");
    s.variants.push_back(var);
  }

  const json& t2 = in.object(j["table2"], "table2");
  in.only_keys(t2, "table2", {"measured", "experiment"});
  in.require(t2, "table2", "measured");
  in.require(t2, "table2", "experiment");
  s.measured_file = in.resolve(in.string(t2["measured"], "table2.measured"));
  s.experiment_id = in.string(t2["experiment"], "table2.experiment");
  const std::string measured_bytes = in.read_file(s.measured_file, "table2.measured");
  {
    const MeasuredData data = load_measured(s.measured_file, {});
    const Experiment* e = data.find(s.experiment_id);
    if (!e) in.expected("table2.experiment", t2["experiment"], "an experiment id of " + s.measured_file);
    s.table2 = *e;
    for (std::size_t i = 0; i < e->observations.size(); ++i)
      check_metric_name(e->observations[i].name, s.measured_file, e->id + "." + e->observations[i].name);
    bool have_t = false;
    for (const auto& [path, value] : e->conditions)
      if (path == "gait.stride_period" && value.is_number() && value.get<double>() > 0) {
        s.t_ref = value.get<double>();
        have_t = true;
      }
    if (!have_t)
      in.fail("table2.experiment", "experiment '" + s.experiment_id + "' of " + s.measured_file +
                                       " has no conditions.gait.stride_period > 0 (the reference stride period)");
  }

  const json& sp = in.object(j["shape_periods"], "shape_periods");
  in.only_keys(sp, "shape_periods", {"in_band", "out_of_band", "no_failure"});
  in.require(sp, "shape_periods", "in_band");
  in.require(sp, "shape_periods", "out_of_band");
  s.in_band = periods(in, sp["in_band"], "shape_periods.in_band");
  s.out_of_band = periods(in, sp["out_of_band"], "shape_periods.out_of_band");
  if (sp.contains("no_failure")) {
    s.no_failure = periods(in, sp["no_failure"], "shape_periods.no_failure");
    if (s.no_failure.empty()) in.expected("shape_periods.no_failure", sp["no_failure"], "at least one period");
    for (std::size_t i = 0; i < s.no_failure.size(); ++i) {
      const double t = s.no_failure[i];
      const std::string k = item("shape_periods.no_failure", i);
      if (t == s.t_ref || std::find(s.in_band.begin(), s.in_band.end(), t) != s.in_band.end())
        in.expected(k, sp["no_failure"][i],
                    "a period other than the reference and the in-band ones (their failures are counted in `failed`)");
      if (std::find(s.no_failure.begin(), s.no_failure.begin() + static_cast<std::ptrdiff_t>(i), t) !=
          s.no_failure.begin() + static_cast<std::ptrdiff_t>(i))
        in.expected(k, sp["no_failure"][i], "a period not listed before");
    }
  }

  const json& w = in.object(j["weights"], "weights");
  in.only_keys(w, "weights",
               {"speed_scale", "speed_min", "period1", "period1_margin", "band_drop", "no_failure", "band_period1"});
  for (const char* k : {"speed_scale", "speed_min", "period1", "period1_margin", "band_drop"})
    in.require(w, "weights", k);
  s.weights.speed_scale = positive(in, w["speed_scale"], "weights.speed_scale");
  s.weights.speed_min = in.number(w["speed_min"], "weights.speed_min");
  s.weights.period1 = in.number(w["period1"], "weights.period1");
  if (s.weights.period1 < 0) in.expected("weights.period1", w["period1"], "a number >= 0");
  s.weights.period1_margin = positive(in, w["period1_margin"], "weights.period1_margin");
  s.weights.band_drop = in.number(w["band_drop"], "weights.band_drop");
  if (!(s.weights.band_drop >= 0 && s.weights.band_drop < 1))
    in.expected("weights.band_drop", w["band_drop"], "a fraction in [0, 1)");
  if (w.contains("no_failure")) s.weights.no_failure = positive(in, w["no_failure"], "weights.no_failure");
  if (w.contains("band_period1")) {
    s.weights.band_period1 = in.number(w["band_period1"], "weights.band_period1");
    if (s.weights.band_period1 < 0) in.expected("weights.band_period1", w["band_period1"], "a number >= 0");
    s.band_period1_on = true;
  }

  if (j.contains("robustness")) {
    const json& rb = in.object(j["robustness"], "robustness");
    in.only_keys(rb, "robustness", {"mode", "samples", "relative", "seed", "weight"});
    if (rb.contains("mode")) {
      const std::string mode = in.string(rb["mode"], "robustness.mode");
      if (mode == "one_at_a_time")
        s.robustness.mode = Robustness::Mode::OneAtATime;
      else if (mode != "random")
        in.expected("robustness.mode", rb["mode"], "\"random\" or \"one_at_a_time\"");
    }
    const bool random = s.robustness.mode == Robustness::Mode::Random;
    for (const char* k : {"samples", "seed"}) {
      if (random) {
        in.require(rb, "robustness", k);
      } else if (rb.contains(k)) {
        in.expected(std::string("robustness.") + k, rb[k],
                    "no value: mode one_at_a_time runs every parameter's two neighbours, unseeded");
      }
    }
    for (const char* k : {"relative", "weight"}) in.require(rb, "robustness", k);
    if (random) {
      s.robustness.samples = static_cast<int>(in.integer(rb["samples"], "robustness.samples", 1, 1000));
      s.robustness.seed = in.unsigned_integer(rb["seed"], "robustness.seed");
    }
    s.robustness.relative = in.number(rb["relative"], "robustness.relative");
    if (!(s.robustness.relative > 0 && s.robustness.relative < 1))
      in.expected("robustness.relative", rb["relative"], "a fraction in (0, 1) of each parameter's value");
    s.robustness.weight = in.number(rb["weight"], "robustness.weight");
    if (s.robustness.weight < 0) in.expected("robustness.weight", rb["weight"], "a number >= 0");
  }

  const json& lhs = in.object(j["lhs"], "lhs");
  in.only_keys(lhs, "lhs", {"samples", "seed"});
  in.require(lhs, "lhs", "samples");
  in.require(lhs, "lhs", "seed");
  s.lhs_samples = static_cast<int>(in.integer(lhs["samples"], "lhs.samples", 0, 100000));
  s.lhs_seed = in.unsigned_integer(lhs["seed"], "lhs.seed");

  const json& rf = in.object(j["refine"], "refine");
  in.only_keys(rf, "refine", {"starts", "max_evaluations", "initial_step", "start_points"});
  for (const char* k : {"starts", "max_evaluations", "initial_step"}) in.require(rf, "refine", k);
  s.refine_starts = static_cast<int>(in.integer(rf["starts"], "refine.starts", 1, 1000));
  s.refine_max_evaluations = static_cast<int>(in.integer(rf["max_evaluations"], "refine.max_evaluations", 1, 100000));
  s.initial_step = in.number(rf["initial_step"], "refine.initial_step");
  if (!(s.initial_step > 0 && s.initial_step < 1))
    in.expected("refine.initial_step", rf["initial_step"], "a number in (0, 1) (a fraction of each range)");
  if (rf.contains("start_points")) {
    const json& list = in.array(rf["start_points"], "refine.start_points");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string k = item("refine.start_points", i);
      const json& p = in.object(list[i], k);
      in.only_keys(p, k, {"variant", "x"});
      in.require(p, k, "x");
      StartPoint st;
      if (p.contains("variant")) {
        const std::string name = in.string(p["variant"], child(k, "variant"));
        const auto it =
            std::find_if(s.variants.begin(), s.variants.end(), [&](const Variant& v) { return v.name == name; });
        if (it == s.variants.end()) in.expected(child(k, "variant"), p["variant"], "the name of a variant");
        st.variant = static_cast<std::size_t>(it - s.variants.begin());
      } else if (s.variants.size() != 1) {
        in.fail(k, "\"variant\" is required with more than one variant");
      }
      const json& x = in.object(p["x"], child(k, "x"));
      const std::vector<CalParam> ps = s.variant_params(s.variants[st.variant]);
      for (auto it = x.begin(); it != x.end(); ++it) {
        const std::string& path = it.key();
        if (std::none_of(ps.begin(), ps.end(), [&](const CalParam& c) { return c.path == path; }))
          in.fail(child(child(k, "x"), path), "not a parameter of variant '" + s.variants[st.variant].name + "'");
      }
      for (const CalParam& c : ps) {
        const std::string key = child(child(k, "x"), c.path);
        if (!x.contains(c.path)) in.fail(child(k, "x"), "no value for parameter " + c.path);
        const double v = in.number(x[c.path], key);
        if (!(v >= c.lo && v <= c.hi))
          in.expected(
              key, x[c.path],
              "a value inside the bounds [" + doe::spec::number_text(c.lo) + ", " + doe::spec::number_text(c.hi) + "]");
        st.x.push_back(v);
      }
      s.start_points.push_back(st);
    }
  }
  if (s.lhs_samples == 0 && s.start_points.empty())
    in.expected("lhs.samples", lhs["samples"], "an integer >= 1 (0 only with refine.start_points)");

  // robustness.mode at its default is left out of the hash: a spec that names it keeps the hash
  // (and the journal) of the same spec without it.
  json hashed = j;
  if (hashed.contains("robustness") && hashed["robustness"].contains("mode") &&
      s.robustness.mode == Robustness::Mode::Random)
    hashed["robustness"].erase("mode");
  s.hash = doe::study_hash(hashed, s.base.design_bytes, measured_bytes);
  return s;
}

Terms joint_cost(const Experiment& table2, const Weights& w, const doe::RunRecord& ref,
                 const std::vector<doe::RunRecord>& band, const std::vector<doe::RunRecord>& outer) {
  Terms t;
  const auto ok = [](const doe::RunRecord& r) { return r.status == "ok"; };
  const auto speed = [](const doe::RunRecord& r) {
    const auto it = r.responses.find("speed");
    return it != r.responses.end() && it->is_number() ? it->get<double>() : NAN;
  };
  t.failed =
      kFailedRun * ((ok(ref) ? 0 : 1) + std::count_if(band.begin(), band.end(), [&](const auto& r) { return !ok(r); }));
  if (!ok(ref)) {
    t.misfit_t3 = kFailedReference;
    return t;
  }
  t.misfit_t3 = misfit(json::parse(ref.responses.dump()), table2);
  const double v = speed(ref);
  double v_band = v;
  for (const doe::RunRecord& r : band) {
    if (!ok(r)) continue;
    t.shape += std::pow(std::max(0.0, speed(r) - (1.0 - w.band_drop) * v) / w.speed_scale, 2);
    v_band = std::max(v_band, speed(r));
  }
  for (const doe::RunRecord& r : outer)
    if (ok(r)) t.shape += std::pow(std::max(0.0, speed(r) - v_band) / w.speed_scale, 2);
  t.level = std::pow(std::max(0.0, w.speed_min - v) / w.speed_scale, 2);
  const auto res = ref.responses.find("period1_residual");
  if (res == ref.responses.end() || !res->is_number() || !std::isfinite(res->get<double>()) || !std::isfinite(v)) {
    t.period1 = HUGE_VAL;
  } else {
    t.period1 = w.period1 * std::max(0.0, std::log(std::max(res->get<double>(), 1e-12) / w.period1_margin));
  }
  return t;
}

std::vector<double> Robustness::offsets(int k, std::size_t n) const {
  doe::SplitMix64 g(doe::run_seed(seed, static_cast<std::uint64_t>(k)));
  std::vector<double> u(n);
  for (double& x : u) x = 2.0 * g.uniform() - 1.0;
  return u;
}

int Robustness::count(std::size_t n) const { return mode == Mode::OneAtATime ? 2 * static_cast<int>(n) : samples; }

std::vector<double> perturbed(const Robustness& r, const std::vector<CalParam>& params, const std::vector<double>& x,
                              int k) {
  if (r.mode == Robustness::Mode::OneAtATime) {
    std::vector<double> out = x;
    const std::size_t i = static_cast<std::size_t>(k) / 2;
    const double scale = x[i] != 0 ? std::fabs(x[i]) : params[i].hi - params[i].lo;
    out[i] = x[i] + (k % 2 == 0 ? -1.0 : 1.0) * r.relative * scale;
    // A value at a lower bound of 0 (a drag, a length: the scenario refuses a negative one) has no
    // minus neighbour: the move stops at 0, i.e. that neighbour is the point itself. A nonzero
    // value never crosses 0 (relative < 1).
    if (params[i].lo >= 0) out[i] = std::max(out[i], 0.0);
    return out;
  }
  const std::vector<double> u = r.offsets(k, params.size());
  std::vector<double> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double scale = x[i] != 0 ? std::fabs(x[i]) : params[i].hi - params[i].lo;
    out[i] = std::min(params[i].hi, std::max(params[i].lo, x[i] + r.relative * u[i] * scale));
  }
  return out;
}

double period1_shortfall(const Weights& w, const doe::RunRecord& run) {
  const double cap = std::log(kShortfallCap);
  if (run.status != "ok") return cap;
  const auto it = run.responses.find("period1_residual");
  if (it == run.responses.end() || !it->is_number() || !std::isfinite(it->get<double>())) return cap;
  const double r = std::min(std::max(it->get<double>(), 1e-12), kShortfallCap * w.period1_margin);
  return std::max(0.0, std::log(r / w.period1_margin));
}

double no_failure_cost(const Weights& w, const std::vector<doe::RunRecord>& runs) {
  return w.no_failure *
         static_cast<double>(std::count_if(runs.begin(), runs.end(), [](const auto& r) { return r.status != "ok"; }));
}

double band_period1_cost(const Weights& w, double t_ref, const std::vector<double>& in_band,
                         const std::vector<doe::RunRecord>& band) {
  std::vector<std::size_t> order(in_band.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::fabs(in_band[a] - t_ref) < std::fabs(in_band[b] - t_ref);
  });
  double c = 0;
  for (std::size_t k = 0; k < std::min<std::size_t>(2, order.size()); ++k)
    if (band[order[k]].status == "ok") c += period1_shortfall(w, band[order[k]]);  // a failed one is in `failed`
  return w.band_period1 * c;
}

double robust_cost(const Robustness& r, const Weights& w, const std::vector<doe::RunRecord>& runs) {
  if (runs.empty()) return 0;
  double c = 0;
  for (const doe::RunRecord& run : runs) c += period1_shortfall(w, run);
  return r.weight * c / static_cast<double>(runs.size());
}

Outcome calibrate(const CalibrationSpec& spec, const doe::Evaluator& evaluate, const Options& options) {
  Scorer scorer(spec, evaluate, options);
  const auto say = [&](const std::string& line) {
    if (!options.quiet && options.progress) options.progress(line);
  };
  if (scorer.journaled() > 0) say("resuming: " + std::to_string(scorer.journaled()) + " runs read from the journal");
  struct Start {
    std::size_t variant;
    std::vector<double> x;
    double J;
  };
  std::vector<Start> starts;
  if (!spec.start_points.empty()) {
    for (const StartPoint& sp : spec.start_points) {
      const Evaluation e = scorer.evaluate(&spec.variants[sp.variant], {sp.x}, "start")[0];
      starts.push_back({sp.variant, sp.x, e.J});
      say("start point " + std::to_string(starts.size()) + " (" + spec.variants[sp.variant].name + "): J " + fmt(e.J));
    }
  }
  ordered_json lhs_seeds = ordered_json::object();
  for (std::size_t vi = 0; vi < spec.variants.size(); ++vi) {
    const Variant& v = spec.variants[vi];
    const std::vector<CalParam> params = spec.variant_params(v);
    const std::size_t runs_per_point = 1 + spec.in_band.size() + spec.out_of_band.size() + extra_periods(spec).size() +
                                       static_cast<std::size_t>(spec.robustness.count(params.size()));
    const std::uint64_t seed = doe::run_seed(spec.lhs_seed, vi);
    lhs_seeds[v.name] = seed;
    if (spec.lhs_samples == 0) continue;  // only the start points (parse_calibration_spec)
    const doe::CodedMatrix u = doe::latin_hypercube(spec.lhs_samples, static_cast<int>(params.size()), seed, false);
    std::vector<std::vector<double>> xs;
    for (const auto& row : u) xs.push_back(to_x(params, row.data()));
    std::vector<Evaluation> evs;
    const std::size_t chunk = std::max<std::size_t>(1, 120 / runs_per_point);  // progress about every 120 runs
    for (std::size_t i = 0; i < xs.size(); i += chunk) {
      const std::vector<std::vector<double>> part(xs.begin() + i, xs.begin() + std::min(xs.size(), i + chunk));
      for (Evaluation& e : scorer.evaluate(&v, part, "lhs")) evs.push_back(std::move(e));
      double best = HUGE_VAL;
      for (const Evaluation& e : evs) best = std::min(best, e.J);
      say("lhs " + v.name + ": " + std::to_string(evs.size()) + "/" + std::to_string(xs.size()) + " points, best J " +
          fmt(best));
    }
    std::vector<std::size_t> order(evs.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const double ja = std::isfinite(evs[a].J) ? evs[a].J : HUGE_VAL,
                   jb = std::isfinite(evs[b].J) ? evs[b].J : HUGE_VAL;
      return ja < jb;
    });
    for (std::size_t k = 0; k < std::min<std::size_t>(order.size(), spec.refine_starts); ++k)
      starts.push_back({vi, xs[order[k]], evs[order[k]].J});
  }

  struct Refined {
    double J;
    std::size_t variant;
    std::vector<double> x;
  };
  std::vector<Refined> refined;
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const Start& st = starts[k];
    const Variant& v = spec.variants[st.variant];
    NmContext c{&scorer, &v, spec.variant_params(v), st.J, st.x, nullptr};
    const unsigned n = static_cast<unsigned>(c.params.size());
    std::vector<double> u(n), lo(n, 0.0), hi(n, 1.0), step(n, spec.initial_step);
    for (unsigned i = 0; i < n; ++i) u[i] = (st.x[i] - c.params[i].lo) / (c.params[i].hi - c.params[i].lo);
    nlopt_opt opt = nlopt_create(NLOPT_LN_NELDERMEAD, n);
    c.opt = opt;
    nlopt_set_lower_bounds(opt, lo.data());
    nlopt_set_upper_bounds(opt, hi.data());
    nlopt_set_initial_step(opt, step.data());
    nlopt_set_maxeval(opt, spec.refine_max_evaluations);
    nlopt_set_xtol_abs1(opt, 1e-3);
    nlopt_set_ftol_abs(opt, 0.05);
    nlopt_set_min_objective(opt, nm_objective, &c);
    double f = 0;
    nlopt_optimize(opt, u.data(), &f);
    nlopt_destroy(opt);
    if (c.error) std::rethrow_exception(c.error);
    say("refine " + std::to_string(k + 1) + "/" + std::to_string(starts.size()) + " (" + v.name + "): J " + fmt(st.J) +
        " -> " + fmt(c.best_J));
    refined.push_back({c.best_J, st.variant, c.best_x});
  }
  std::stable_sort(refined.begin(), refined.end(), [](const Refined& a, const Refined& b) {
    return (std::isfinite(a.J) ? a.J : HUGE_VAL) < (std::isfinite(b.J) ? b.J : HUGE_VAL);
  });
  const Refined& top = refined.front();
  const Variant& bv = spec.variants[top.variant];
  const Evaluation best = scorer.evaluate(&bv, {top.x}, "best")[0];

  Outcome out;
  out.best_J = best.J;
  out.best_seed = best.ref_seed;
  const std::vector<CalParam> bp = spec.variant_params(bv);
  const RunJob bj = make_job(spec, &bv, bp, top.x, spec.t_ref);
  out.best_set = bj.set;
  ordered_json ref_list = ordered_json::array();
  for (const Refined& r : refined) {
    ordered_json x = ordered_json::object();
    const std::vector<CalParam> ps = spec.variant_params(spec.variants[r.variant]);
    for (std::size_t i = 0; i < ps.size(); ++i) x[ps[i].path] = r.x[i];
    ref_list.push_back({{"J", num(r.J)}, {"variant", spec.variants[r.variant].name}, {"x", x}});
  }
  ordered_json& res = out.result;
  res["calibrate"] = kJournalVersion;
  res["spec"] = spec.name;
  res["hash"] = spec.hash;
  res["spec_json"] = spec.canonical;
  res["t_ref"] = spec.t_ref;
  res["lhs_seeds"] = lhs_seeds;
  res["best"] = best.record;
  res["best_set"] = out.best_set;
  res["refined"] = ref_list;
  res["evaluations"] = scorer.log;
  out.simulated = scorer.simulated();
  out.journaled = scorer.journaled();
  return out;
}

ordered_json score(const CalibrationSpec& spec, const doe::Evaluator& evaluate, const Options& options) {
  Options o = options;
  o.out_dir.clear();  // no journal: a handful of runs
  Scorer scorer(spec, evaluate, o);
  return scorer.evaluate(nullptr, {std::vector<double>{}}, "score")[0].record;
}

}  // namespace sprawl::identify
