#include "optimize/optimizer.h"

#include <nlopt.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <functional>
#include <future>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "core/error.h"
#include "doe/progress.h"
#include "doe/csv.h"
#include "doe/designs.h"
#include "doe/executor.h"
#include "doe/results.h"
#include "doe/runner.h"
#include "doe/seed.h"
#include "optimize/journal.h"
#include "optimize/surrogate.h"
#include "optimize/uncertainty.h"

namespace sprawl::opt {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

// ---- evaluation outcomes ----

// The final status of a run from what the evaluator said: an ok run must give the objective as
// a finite number and every constrained response with its type (doe/runner.h's rules, applied
// to the responses this spec needs). Idempotent, so it also re-checks a journal record.
void classify(const Spec& spec, std::string& status, std::string& reason, const ordered_json& responses) {
  if (!doe::known_status(status)) {
    reason = "evaluator returned unknown status '" + status + "'" + (reason.empty() ? "" : ": " + reason);
    status = "failed";
  }
  if (status == "ok") {
    std::vector<std::string> missing, nonfinite, mistyped;
    const auto check = [&](const std::string& name, bool want_bool) {
      if (!responses.is_object() || !responses.contains(name)) return missing.push_back(name);
      const ordered_json& v = responses[name];
      if (want_bool) {
        if (!v.is_boolean()) mistyped.push_back(name + " (not a bool)");
      } else if (v.is_null() || (v.is_number() && !std::isfinite(v.get<double>()))) {
        nonfinite.push_back(name);
      } else if (!v.is_number()) {
        mistyped.push_back(name + " (not a number)");
      }
    };
    check(spec.objective, false);
    for (const auto& c : spec.constraints) check(c.measured(), c.kind == Constraint::Kind::equals_bool);
    if (!missing.empty() || !mistyped.empty()) {
      status = "failed";
      reason = missing.empty() ? "" : "evaluator returned no value for: " + doe::joined(missing);
      if (!mistyped.empty()) reason += (reason.empty() ? "" : "; ") + ("wrong type: " + doe::joined(mistyped));
    } else if (!nonfinite.empty()) {
      status = "nonfinite";
      reason = "non-finite value of: " + doe::joined(nonfinite);
    }
  }
  if (status == "ok")
    reason.clear();
  else if (reason.empty())
    reason = "evaluator gave no reason";
}

// What a journal record means for this spec.
struct Outcome {
  std::string status, reason;
  bool has_objective = false;     // status ok: objective and constraint values are known
  double objective = 0;           // the response, not negated
  std::vector<double> c;          // NLopt constraint values (<= 0 holds), one per constraint
  std::vector<double> violation;  // >= 0, one per constraint
  double total_violation = 0;
  bool feasible = false;
};

Outcome derive(const Spec& spec, const ordered_json& record) {
  Outcome o;
  o.status = record.at("status").get<std::string>();
  o.reason = record.at("failure_reason").get<std::string>();
  const ordered_json& r = record.at("responses");
  classify(spec, o.status, o.reason, r);
  if (o.status != "ok") return o;
  o.has_objective = true;
  o.objective = r[spec.objective].get<double>();
  o.feasible = true;
  for (const auto& c : spec.constraints) {
    double ci = 0, vi = 0;
    if (c.kind == Constraint::Kind::equals_bool) {
      ci = vi = r[c.response].get<bool>() == c.target_bool ? 0.0 : 1.0;
    } else {
      const double v = r[c.measured()].get<double>();  // a stable_fraction's confidence bound, if it has one
      switch (c.kind) {
        case Constraint::Kind::equals_number:
          ci = vi = std::fabs(v - c.bound);
          break;
        case Constraint::Kind::min:
          ci = c.bound - v;
          break;
        case Constraint::Kind::max:
          ci = v - c.bound;
          break;
        default:
          break;
      }
      vi = std::max(0.0, ci);
    }
    o.c.push_back(ci);
    o.violation.push_back(vi);
    o.total_violation += vi;
    o.feasible = o.feasible && vi <= c.tolerance;
  }
  return o;
}

struct Entry {
  ordered_json record;  // the journal line, read back
  Outcome outcome;
};
using EntryPtr = std::shared_ptr<const Entry>;

// ---- the shared cache ----

class Cache {
 public:
  enum class Source { simulated, replayed, memory };

  void preload(const std::string& key, EntryPtr entry) {
    std::promise<EntryPtr> p;
    p.set_value(std::move(entry));
    slots_[key] = Slot{p.get_future().share(), true};
  }

  // The entry of `key`, calling `simulate` (outside the lock) if nobody has it yet.
  template <class F>
  EntryPtr get(const std::string& key, F&& simulate, Source& source) {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto it = slots_.find(key);
    if (it != slots_.end()) {
      source = it->second.unused_journal_record ? Source::replayed : Source::memory;
      it->second.unused_journal_record = false;
      std::shared_future<EntryPtr> f = it->second.value;
      lock.unlock();
      return f.get();  // waits while another search simulates it; rethrows its internal failure
    }
    std::promise<EntryPtr> promise;
    slots_[key] = Slot{promise.get_future().share(), false};
    lock.unlock();
    source = Source::simulated;
    try {
      EntryPtr e = simulate();
      promise.set_value(e);
      return e;
    } catch (...) {
      promise.set_exception(std::current_exception());
      throw;
    }
  }

 private:
  struct Slot {
    std::shared_future<EntryPtr> value;
    bool unused_journal_record = false;
  };
  std::mutex mutex_;
  std::map<std::string, Slot> slots_;
};

// ---- helpers ----

ordered_json variable_value(const Variable& v, double value) {
  if (v.integer) return static_cast<std::int64_t>(value);
  return value;
}

std::string number_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

const char* result_name(nlopt_result r) {
  switch (r) {
    case NLOPT_FAILURE:
      return "NLOPT_FAILURE";
    case NLOPT_INVALID_ARGS:
      return "NLOPT_INVALID_ARGS";
    case NLOPT_OUT_OF_MEMORY:
      return "NLOPT_OUT_OF_MEMORY";
    case NLOPT_ROUNDOFF_LIMITED:
      return "NLOPT_ROUNDOFF_LIMITED";
    case NLOPT_FORCED_STOP:
      return "NLOPT_FORCED_STOP";
    case NLOPT_SUCCESS:
      return "NLOPT_SUCCESS";
    case NLOPT_STOPVAL_REACHED:
      return "NLOPT_STOPVAL_REACHED";
    case NLOPT_FTOL_REACHED:
      return "NLOPT_FTOL_REACHED";
    case NLOPT_XTOL_REACHED:
      return "NLOPT_XTOL_REACHED";
    case NLOPT_MAXEVAL_REACHED:
      return "NLOPT_MAXEVAL_REACHED";
    case NLOPT_MAXTIME_REACHED:
      return "NLOPT_MAXTIME_REACHED";
    default:
      return "NLOPT_UNKNOWN_RESULT";
  }
}

// Latin hypercube of n points in the bounds (doe's, seeded from the spec's seed): per variable, a
// random permutation of the n strata and a uniform position inside each.
std::vector<std::vector<double>> latin_hypercube_starts(const Spec& spec) {
  const int k = static_cast<int>(spec.variables.size());
  std::vector<std::vector<double>> x =
      doe::latin_hypercube(spec.starts, k, doe::splitmix64_mix(spec.seed ^ 0x6F7074696D697A65ULL),  // "optimize"
                           /*centered=*/false);
  for (auto& row : x)
    for (int j = 0; j < k; ++j) {
      const Variable& v = spec.variables[j];
      row[j] = std::min(v.hi, std::max(v.lo, v.lo + row[j] * (v.hi - v.lo)));
    }
  return x;
}

// The screen of SCREEN+<local>: of kScreenDraws seeded Latin hypercubes of `screen` points, the
// one whose closest pair (in coordinates normalized to [0, 1]) is farthest apart (maximin), so
// that no region is sampled twice while another is left out. Mapped into the bounds like the
// MULTISTART starts.
constexpr int kScreenDraws = 20;

std::vector<std::vector<double>> screen_points(const Spec& spec) {
  const int k = static_cast<int>(spec.variables.size());
  doe::SplitMix64 seeds(doe::splitmix64_mix(spec.seed ^ 0x73637265656E2B6CULL));  // "screen+l"
  doe::CodedMatrix best;
  double best_d = -1;
  for (int draw = 0; draw < kScreenDraws; ++draw) {
    doe::CodedMatrix x = doe::latin_hypercube(spec.screen, k, seeds.next(), /*centered=*/false);
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t a = 0; a < x.size(); ++a)
      for (std::size_t b = a + 1; b < x.size(); ++b) {
        double d2 = 0;
        for (int j = 0; j < k; ++j) d2 += (x[a][j] - x[b][j]) * (x[a][j] - x[b][j]);
        d = std::min(d, d2);
      }
    if (d > best_d) {  // the first draw on ties
      best_d = d;
      best = std::move(x);
    }
  }
  for (auto& row : best)
    for (int j = 0; j < k; ++j) {
      const Variable& v = spec.variables[j];
      row[j] = std::min(v.hi, std::max(v.lo, v.lo + row[j] * (v.hi - v.lo)));
    }
  return best;
}

// ---- progress ----

// A point as the progress lines print it: "(v1, v2, ...)" in variable order.
std::string point_text(const std::vector<double>& values) {
  std::string s;
  for (std::size_t j = 0; j < values.size(); ++j) s += (j ? ", " : "") + number_text(values[j]);
  return "(" + s + ")";
}

class Progress {
 public:
  Progress(const Spec& spec, doe::ProgressPrinter::Mode mode) : spec_(spec), printer_(mode) {}

  void point(bool feasible, double objective, const std::vector<double>& values) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++points_;
    if (feasible) {
      ++feasible_;
      if (!found_ || (spec_.maximize ? objective > best_ : objective < best_)) {
        best_ = objective;
        at_ = point_text(values);
      }
      found_ = true;
    }
    if (printer_.due()) printer_.print(line());
  }
  void finish() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (points_ > 0) printer_.finish(line());
  }

 private:
  std::string line() const {
    return progress_line(points_, spec_.max_evaluations, feasible_, spec_.objective, found_, best_, at_);
  }
  const Spec& spec_;
  doe::ProgressPrinter printer_;  // doe/progress.h: in place on a terminal, a line every 10 s in a log
  std::mutex mutex_;
  int points_ = 0, feasible_ = 0;
  bool found_ = false;
  double best_ = 0;
  std::string at_;  // the best point, "(v1, v2, ...)" in variable order
};

// ---- the engine shared by the searches ----

struct Engine {
  Engine(const Spec& s, const doe::Evaluator& e, EvaluationJournal& j, Progress& p)
      : spec(s), evaluate(e), journal(j), progress(p) {}
  const Spec& spec;
  const doe::Evaluator& evaluate;
  EvaluationJournal& journal;
  Progress& progress;
  Cache cache;
  bool has_deadline = false;
  Clock::time_point deadline;
  std::atomic<int> simulated{0}, replayed{0};
  std::atomic<bool> abort{false};                       // an internal failure in one search stops them all
  std::vector<std::vector<double>> samples;             // robust design: the search's samples, drawn once
  std::vector<std::vector<double>> validation_samples;  // robust design: the validation's (may be none)
  int jobs = 0;                                         // robust design: threads of one candidate's runs

  // The point run for NLopt's x: integer variables rounded, clamped to the bounds, -0 made +0.
  std::vector<double> values_of(const double* x) const {
    const std::size_t n = spec.variables.size();
    std::vector<double> values(n);
    for (std::size_t j = 0; j < n; ++j) {
      const Variable& v = spec.variables[j];
      double value = std::isfinite(x[j]) ? x[j] : 0.5 * (v.lo + v.hi);
      double lo = v.lo, hi = v.hi;
      if (v.integer) {
        value = std::round(value);
        lo = std::ceil(lo);
        hi = std::floor(hi);
      }
      value = std::min(hi, std::max(lo, value));
      values[j] = value == 0 ? 0.0 : value;  // -0 -> +0
    }
    return values;
  }

  // Simulates (or replays) the point of x into the cache without a history row, so that the
  // screen's points can run in parallel; the screen's own requests then find them there. Skips
  // the point after the deadline or an internal failure (the request that follows stops).
  void prefetch(const std::vector<double>& x) {
    if (abort || (has_deadline && Clock::now() >= deadline)) return;
    const std::vector<double> values = values_of(x.data());
    const std::string key = point_key(values);
    const std::uint64_t seed = doe::run_seed(spec.seed, doe::fnv1a64(key));
    Cache::Source source = Cache::Source::memory;
    const EntryPtr e = cache.get(
        key, [&] { return simulate(values, key, seed); }, source);
    if (source == Cache::Source::replayed) ++replayed;
    if (source != Cache::Source::memory) progress.point(e->outcome.feasible, e->outcome.objective, values);
  }

  doe::RunRequest request(const std::vector<double>& values, std::uint64_t seed) const {
    doe::RunRequest r = point_request(spec, values);
    r.seed = seed;
    return r;
  }

  // Runs `run` for `req`, classifies its record, appends its journal line (optimize/journal.h:
  // "key", then "validation_of" unless empty, "point", "seed", ...) and returns the line as read
  // back: the journal's bits, as on replay. An exception from `run` passes through with nothing
  // journaled (so a resumed run retries the point); `simulate` turns an evaluator's exception into
  // a failed record itself, validation does not (an internal error must not become a journaled
  // refusal).
  ordered_json run_journaled(const std::string& key, const std::string& validation_of, const doe::RunRequest& req,
                             const std::function<doe::RunRecord()>& run) {
    const auto start = Clock::now();
    doe::RunRecord rec = run();
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    const ordered_json responses = rec.responses.is_object() ? rec.responses : ordered_json::object();
    classify(spec, rec.status, rec.failure_reason, responses);
    ordered_json line = {{"key", key}};
    if (!validation_of.empty()) line["validation_of"] = validation_of;
    line["point"] = req.factors;
    line["seed"] = req.seed;
    line["status"] = rec.status;
    line["failure_reason"] = rec.failure_reason;
    line["responses"] = responses;
    line["wall_time_s"] = wall;
    // Non-finite numbers become null; invalid UTF-8 (say, in an exception's message) is replaced
    // rather than thrown about.
    const std::string text = line.dump(-1, ' ', false, ordered_json::error_handler_t::replace);
    journal.append(text);
    return ordered_json::parse(text);
  }

  EntryPtr simulate(const std::vector<double>& values, const std::string& key, std::uint64_t seed) {
    const doe::RunRequest req = request(values, seed);
    auto entry = std::make_shared<Entry>();
    entry->record = run_journaled(key, "", req, [&]() -> doe::RunRecord {
      try {
        return spec.uncertainty.enabled ? robust_record(spec.uncertainty, samples, spec.response, spec.statistic,
                                                        spec.q, evaluate, req, jobs)
                                        : evaluate(req);
      } catch (const std::exception& e) {
        return doe::RunRecord{"failed", std::string("evaluator threw: ") + e.what(), ordered_json::object()};
      } catch (...) {
        return doe::RunRecord{"failed", "evaluator threw a non-standard exception", ordered_json::object()};
      }
    });
    ++simulated;
    entry->outcome = derive(spec, entry->record);
    return entry;
  }
};

// ---- robust design: validation of the chosen point (optimize/uncertainty.h, "Validation") ----

constexpr const char* kValidationKeyPrefix = "validation:";

struct Validation {
  bool passed = false;
  bool incomplete = false;  // not run: the deadline (max_time_s) had passed; neither passed nor failed
  std::string reason;       // why it failed ("" when it passed)
  ordered_json record;      // its journal line (null when incomplete)
  bool replayed = false;
};

constexpr const char* kValidationIncomplete = "validation incomplete";

// The candidate at `values` (point key `key`, run seed `seed`; feasible on the search's samples)
// run on the validation samples, or its journal line replayed, and judged by the spec's
// stable_fraction constraints there. A validation not in the journal is not started once the
// deadline has passed (incomplete: "validation incomplete", never validated).
Validation validate(Engine& engine, const std::string& key, const std::vector<double>& values, std::uint64_t seed) {
  const Spec& spec = engine.spec;
  const std::string vkey = kValidationKeyPrefix + key;
  Validation v;
  const auto& journaled = engine.journal.records();
  if (const auto it = journaled.find(vkey); it != journaled.end()) {
    v.record = it->second;
    v.replayed = true;
  } else if (engine.has_deadline && Clock::now() >= engine.deadline) {
    v.incomplete = true;
    v.reason = std::string(kValidationIncomplete) + ": max_time_s reached before it ran";
    return v;
  } else {
    const doe::RunRequest req = engine.request(values, doe::run_seed(seed, kValidationSeedTag));
    v.record = engine.run_journaled(vkey, key, req, [&] {
      return robust_record(spec.uncertainty, engine.validation_samples, spec.response, spec.statistic, spec.q,
                           engine.evaluate, req, engine.jobs);  // never throws for a run
    });
  }
  Spec judge = spec;  // the stable_fraction constraints only: the others are the nominal run's
  judge.constraints.clear();
  for (const auto& c : spec.constraints)
    if (c.response == kStableFraction) judge.constraints.push_back(c);
  const Outcome o = derive(judge, v.record);
  v.passed = o.feasible;
  if (v.passed) return v;
  if (o.status != "ok") {
    v.reason = "failed validation: its nominal run on the validation seed is " + o.status + " (" + o.reason + ")";
    return v;
  }
  const ordered_json& r = v.record.at("responses");
  const int stable = stable_count(r.at("samples"));
  const int n = static_cast<int>(r.at("samples").size());
  std::string text = "failed validation: " + std::to_string(stable) + " of " + std::to_string(n) +
                     " validation samples stable (fraction " + number_text(r.at(kStableFraction).get<double>());
  if (r.contains(kStableFractionLower))
    text += ", lower bound " + number_text(r.at(kStableFractionLower).get<double>()) + " at confidence " +
            number_text(spec.uncertainty.confidence);
  text += ")";
  for (const auto& c : judge.constraints)
    if (c.kind == Constraint::Kind::min) text += ", below the min " + number_text(c.bound);
  v.reason = text;
  return v;
}

// ---- one NLopt search ----

struct Row {
  int start = 0, step = 0;
  std::string key;
  std::vector<double> values;
  std::uint64_t seed = 0;
  EntryPtr entry;
  bool cached = false;
  double value = 0;  // what NLopt got
  bool objective_call = false, constraint_call = false;
};

// What every phase maximizes: the objective, negated when the spec minimizes.
double objective_score(const Spec& spec, const Outcome& o) { return spec.maximize ? o.objective : -o.objective; }

// The best feasible row of `rows` (on the search's verdict): the first of the highest score, in
// the rows' order; nullptr when none is feasible.
const Row* best_feasible(const Spec& spec, const std::vector<const Row*>& rows) {
  const Row* b = nullptr;
  for (const Row* r : rows)
    if (r->entry->outcome.feasible &&
        (!b || objective_score(spec, r->entry->outcome) > objective_score(spec, b->entry->outcome)))
      b = r;
  return b;
}

struct ScoreRange {
  bool any = false;
  double lo = 0, hi = 0;
  void add(double s) {
    lo = any ? std::min(lo, s) : s;
    hi = any ? std::max(hi, s) : s;
    any = true;
  }
};

enum class Stop { none, budget, time, error };
enum class Call { objective, constraint };

struct Search {
  Search(Engine& e, int i, std::vector<double> start, int b) : engine(e), index(i), x0(std::move(start)), budget(b) {}
  Engine& engine;
  int index;
  std::vector<double> x0;
  int budget;
  std::vector<double> initial_step;  // empty: NLopt's default
  nlopt_opt opt = nullptr;
  std::vector<Row> rows;
  std::set<std::string> seen;
  ScoreRange feasible, with_objective;
  double max_violation = 0;
  Stop stop = Stop::none;
  std::exception_ptr error;
  std::string code, reason;
  int nlopt_calls_cap = 0;

  const Spec& spec() const { return engine.spec; }

  double score(const Outcome& o) const { return objective_score(spec(), o); }

  double barrier(double violation) const {
    const ScoreRange& r = feasible.any ? feasible : with_objective;
    if (!r.any) return -(1 + violation);
    const double unit = std::max(r.hi - r.lo, 1e-3 * std::max(1.0, std::fabs(r.lo)));
    return r.lo - unit * (1 + violation);
  }

  // The value handed to NLopt for this outcome; then the outcome joins the search's state.
  double value_of(const Outcome& o) {
    double score_value;
    if (o.feasible || (o.has_objective && spec().native_constraints()))
      score_value = score(o);
    else
      score_value = barrier(o.has_objective ? o.total_violation : 1 + max_violation);
    if (o.has_objective) {
      with_objective.add(score(o));
      max_violation = std::max(max_violation, o.total_violation);
    }
    if (o.feasible) feasible.add(score(o));
    double v = -score_value;
    if (!std::isfinite(v)) v = std::numeric_limits<double>::max();
    return v;
  }

  void halt(Stop why) {
    if (stop == Stop::none) stop = why;
    if (opt) nlopt_force_stop(opt);  // the screen has no NLopt object
  }

  // The row of the evaluation at x, or nullptr when the search must stop.
  const Row* request(const double* x, Call call) {
    if (engine.abort) {
      halt(Stop::error);
      return nullptr;
    }
    const std::vector<double> values = engine.values_of(x);
    const std::string key = point_key(values);
    // The other half of the same evaluation: objective and constraints share one row.
    if (!rows.empty() && rows.back().key == key &&
        (call == Call::objective ? !rows.back().objective_call : !rows.back().constraint_call)) {
      Row& last = rows.back();
      (call == Call::objective ? last.objective_call : last.constraint_call) = true;
      return &last;
    }
    Row row;
    row.start = index;
    row.step = static_cast<int>(rows.size());
    row.key = key;
    row.values = values;
    row.seed = doe::run_seed(spec().seed, doe::fnv1a64(key));
    row.cached = seen.count(key) > 0;
    if (!row.cached) {
      if (static_cast<int>(seen.size()) >= budget) {
        halt(Stop::budget);
        return nullptr;
      }
      if (engine.has_deadline && Clock::now() >= engine.deadline) {
        halt(Stop::time);
        return nullptr;
      }
      seen.insert(key);
    }
    Cache::Source source = Cache::Source::memory;
    row.entry = engine.cache.get(
        key, [&] { return engine.simulate(values, key, row.seed); }, source);
    if (source == Cache::Source::replayed) ++engine.replayed;
    const Outcome& o = row.entry->outcome;
    if (source != Cache::Source::memory) engine.progress.point(o.feasible, o.objective, values);
    row.value = value_of(o);
    (call == Call::objective ? row.objective_call : row.constraint_call) = true;
    rows.push_back(std::move(row));
    return &rows.back();
  }

  void fail(std::exception_ptr e) {
    if (!error) error = e;
    engine.abort = true;
    halt(Stop::error);
  }
};

double objective_callback(unsigned n, const double* x, double* grad, void* data) {
  auto* s = static_cast<Search*>(data);
  if (grad) std::fill(grad, grad + n, 0.0);
  try {
    const Row* r = s->request(x, Call::objective);
    return r ? r->value : -s->barrier(1 + s->max_violation);
  } catch (...) {
    s->fail(std::current_exception());
    return 0;
  }
}

// m = constraints + 1: the last is status_ok.
void constraint_callback(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* s = static_cast<Search*>(data);
  if (grad) std::fill(grad, grad + static_cast<std::size_t>(m) * n, 0.0);
  std::fill(result, result + m, 1.0);
  try {
    const Row* r = s->request(x, Call::constraint);
    if (!r || !r->entry->outcome.has_objective) return;
    const Outcome& o = r->entry->outcome;
    for (std::size_t i = 0; i < o.c.size(); ++i) result[i] = o.c[i];
    result[m - 1] = 0;
  } catch (...) {
    s->fail(std::current_exception());
  }
}

std::string reason_for(const Search& s, nlopt_result r) {
  const Spec& spec = s.spec();
  switch (r) {
    case NLOPT_SUCCESS:
      return "success: the algorithm's own convergence test was met";
    case NLOPT_STOPVAL_REACHED:
      return "stopval: the objective reached the stop value";
    case NLOPT_FTOL_REACHED:
      return "ftol_rel: the objective changed by less than " + number_text(spec.ftol_rel) + " (relative)";
    case NLOPT_XTOL_REACHED:
      return "xtol_rel: the variables changed by less than " + number_text(spec.xtol_rel) + " (relative)";
    case NLOPT_MAXEVAL_REACHED:
      return "nlopt_call_limit: NLopt's limit of " + std::to_string(s.nlopt_calls_cap) +
             " calls (cached repeats included) was reached after " + std::to_string(s.seen.size()) + " distinct points";
    case NLOPT_MAXTIME_REACHED:
      return "max_time_s: the time limit of " + number_text(spec.max_time_s) + " s was reached";
    case NLOPT_ROUNDOFF_LIMITED:
      return "roundoff_limited: NLopt could make no further progress (roundoff)";
    case NLOPT_FORCED_STOP:
      return "forced_stop: the search was stopped";
    case NLOPT_INVALID_ARGS:
      return "failure: NLopt refused the arguments (invalid args)";
    case NLOPT_OUT_OF_MEMORY:
      return "failure: NLopt ran out of memory";
    default:
      return "failure: NLopt reported a generic failure";
  }
}

struct OptDeleter {
  void operator()(nlopt_opt o) const { nlopt_destroy(o); }
};

nlopt_algorithm algorithm_enum(const std::string& name) {
  static const std::map<std::string, nlopt_algorithm> table = {
      {"GN_DIRECT_L", NLOPT_GN_DIRECT_L}, {"GN_CRS2_LM", NLOPT_GN_CRS2_LM}, {"GN_ISRES", NLOPT_GN_ISRES},
      {"LN_BOBYQA", NLOPT_LN_BOBYQA},     {"LN_COBYLA", NLOPT_LN_COBYLA},   {"LN_NELDERMEAD", NLOPT_LN_NELDERMEAD},
      {"LN_SBPLX", NLOPT_LN_SBPLX}};
  return table.at(name);
}

void run_search(Search& s) {
  const Spec& spec = s.spec();
  try {
    if (s.engine.has_deadline && Clock::now() >= s.engine.deadline) {
      s.code = "NLOPT_MAXTIME_REACHED";
      s.reason = "max_time_s: the time limit of " + number_text(spec.max_time_s) + " s was reached before this start";
      return;
    }
    const unsigned n = static_cast<unsigned>(spec.variables.size());
    nlopt_srand(static_cast<unsigned long>(doe::run_seed(spec.seed, static_cast<std::uint64_t>(s.index))));
    std::unique_ptr<nlopt_opt_s, OptDeleter> opt(nlopt_create(algorithm_enum(spec.nlopt_algorithm), n));
    if (!opt) throw std::bad_alloc();
    s.opt = opt.get();
    std::vector<double> lo(n), hi(n);
    for (unsigned j = 0; j < n; ++j) {
      lo[j] = spec.variables[j].lo;
      hi[j] = spec.variables[j].hi;
    }
    s.nlopt_calls_cap = static_cast<int>(std::min<long long>(50LL * s.budget + 1000, std::numeric_limits<int>::max()));
    nlopt_set_lower_bounds(s.opt, lo.data());
    nlopt_set_upper_bounds(s.opt, hi.data());
    nlopt_set_ftol_rel(s.opt, spec.ftol_rel);
    nlopt_set_xtol_rel(s.opt, spec.xtol_rel);
    nlopt_set_maxeval(s.opt, s.nlopt_calls_cap);
    nlopt_set_min_objective(s.opt, objective_callback, &s);
    if (!s.initial_step.empty()) nlopt_set_initial_step(s.opt, s.initial_step.data());
    if (s.engine.has_deadline) {
      // NLopt's own clock too, checked inside the algorithm between evaluations (the deadline
      // check in request() only runs when NLopt calls back).
      const double left = std::chrono::duration<double>(s.engine.deadline - Clock::now()).count();
      nlopt_set_maxtime(s.opt, std::max(left, 1e-3));
    }
    if (spec.native_constraints()) {
      std::vector<double> tol;
      for (const auto& c : spec.constraints) tol.push_back(c.tolerance);
      tol.push_back(0);  // status_ok
      nlopt_add_inequality_mconstraint(s.opt, static_cast<unsigned>(tol.size()), constraint_callback, &s, tol.data());
    }
    std::vector<double> x = s.x0;
    double f = 0;
    const nlopt_result r = nlopt_optimize(s.opt, x.data(), &f);
    s.opt = nullptr;
    if (s.error) return;
    if (s.stop == Stop::budget) {
      s.code = "NLOPT_MAXEVAL_REACHED";
      s.reason = "max_evaluations: the budget of " + std::to_string(s.budget) + " distinct points is spent";
    } else if (s.stop == Stop::time) {
      s.code = "NLOPT_MAXTIME_REACHED";
      s.reason = reason_for(s, NLOPT_MAXTIME_REACHED);
    } else {
      s.code = result_name(r);
      s.reason = reason_for(s, r);
    }
  } catch (...) {
    s.opt = nullptr;
    if (!s.error) s.error = std::current_exception();
    s.engine.abort = true;
  }
}

// ---- tables ----

// Feasible, and not refused by validation (a row not validated keeps its search verdict).
bool feasible_not_refused(const Row& r, const std::map<std::string, Validation>& validations) {
  const auto v = validations.find(r.key);
  return r.entry->outcome.feasible && (v == validations.end() || v->second.passed);
}

// `validations`: robust design with validation_samples, by point key (a column "validation" then
// says "passed" or why it failed, and a failed row is not feasible).
ordered_json history_json(const Spec& spec, const std::vector<const Row*>& rows,
                          const std::map<std::string, Validation>& validations) {
  const bool validating = spec.uncertainty.validation_samples > 0;
  ordered_json spec_json = spec.canonical;
  spec_json["hash"] = spec.hash;
  ordered_json columns = ordered_json::array();
  const auto column = [&](const std::string& name, const std::string& unit, const std::string& role) {
    columns.push_back({{"name", name}, {"unit", unit}, {"role", role}});
  };
  column("index", "-", "meta");
  column("start", "-", "meta");
  column("step", "-", "meta");
  for (const auto& v : spec.variables) column(v.path, v.unit, "variable");
  column("seed", "-", "meta");
  column("status", "-", "meta");
  column("failure_reason", "-", "meta");
  column("objective", "",
         spec.maximize ? "objective (maximize " + spec.objective + ")" : "objective (minimize " + spec.objective + ")");
  for (const auto& c : spec.constraints) column("violation:" + c.label, "", "violation");
  column("feasible", "-", "meta");
  if (validating) column("validation", "-", "meta");
  column("cached", "-", "meta");
  column("value", "-", "meta");

  ordered_json table = ordered_json::array();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = *rows[i];
    const Outcome& o = r.entry->outcome;
    ordered_json row = {{"index", i}, {"start", r.start}, {"step", r.step}};
    for (std::size_t j = 0; j < spec.variables.size(); ++j)
      row[spec.variables[j].path] = variable_value(spec.variables[j], r.values[j]);
    row["seed"] = r.seed;
    row["status"] = o.status;
    row["failure_reason"] = o.reason;
    row["objective"] = o.has_objective ? ordered_json(o.objective) : ordered_json();
    for (std::size_t k = 0; k < spec.constraints.size(); ++k)
      row["violation:" + spec.constraints[k].label] = o.has_objective ? ordered_json(o.violation[k]) : ordered_json();
    const auto v = validations.find(r.key);
    row["feasible"] = feasible_not_refused(r, validations);
    if (validating) row["validation"] = v == validations.end() ? "" : v->second.passed ? "passed" : v->second.reason;
    row["cached"] = r.cached;
    row["value"] = r.value;
    table.push_back(row);
  }
  return {{"schema_version", kHistorySchemaVersion}, {"spec", spec_json}, {"columns", columns}, {"rows", table}};
}

// result.robust.validation: the rule, the validations made (best first) and what they imply for
// the family of them (optimize/uncertainty.h, "Validation"). `feasible`: the distinct feasible
// candidates (any of them could have been validated); `incomplete`: the deadline stopped it.
ordered_json validation_json(const Spec& spec, const std::vector<std::vector<double>>& samples,
                             const std::vector<const Row*>& rows, const std::vector<std::size_t>& validated_rows,
                             const std::map<std::string, Validation>& validations, int feasible, bool incomplete) {
  const Uncertainty& u = spec.uncertainty;
  ordered_json list = ordered_json::array();
  int replayed = 0;
  bool passed = false;
  for (const std::size_t i : validated_rows) {
    const Row& row = *rows[i];
    const Validation& v = validations.at(row.key);
    const ordered_json& r = v.record.at("responses");
    ordered_json point = ordered_json::object();
    for (std::size_t j = 0; j < spec.variables.size(); ++j)
      point[spec.variables[j].path] = variable_value(spec.variables[j], row.values[j]);
    ordered_json e = {{"index", i},
                      {"point", point},
                      {"objective", row.entry->outcome.objective},
                      {"search_" + std::string(kStableFraction), row.entry->record.at("responses").at(kStableFraction)},
                      {"status", v.record.at("status")}};
    if (r.contains("samples") && r.contains(kStableFraction)) {
      e["stable"] = stable_count(r.at("samples"));
      e["samples"] = r.at("samples").size();
      e[kStableFraction] = r.at(kStableFraction);
      if (r.contains(kStableFractionLower)) e[kStableFractionLower] = r.at(kStableFractionLower);
      e["validation_" + spec.objective] = r.contains(spec.objective) ? r.at(spec.objective) : ordered_json();
    }
    e["passed"] = v.passed;
    e["reason"] = v.reason;
    list.push_back(e);
    replayed += v.replayed ? 1 : 0;
    passed = passed || v.passed;
  }
  const int made = static_cast<int>(validated_rows.size());
  return {{"samples", u.validation_samples},
          {"seed_stream", "validation_stream(uncertainty.seed)"},
          {"confidence", u.confidence > 0 ? ordered_json(u.confidence) : ordered_json()},
          {"made", made},
          {"replayed", replayed},
          {"runs", made * (u.validation_samples + 1)},
          {"feasible_candidates", feasible},
          {"passed", passed},
          {"status", passed       ? "passed"
                     : incomplete ? kValidationIncomplete
                     : feasible   ? "all refused"
                                  : "no feasible candidate"},
          // Bonferroni over the F feasible candidates: validation goes on until one passes, so any
          // of them could have been the one; each passes with chance <= 1 - c when below the bound.
          {"family_wise_error_bound",
           u.confidence > 0 ? ordered_json(std::min(1.0, feasible * (1 - u.confidence))) : ordered_json()},
          {"rule",
           "the feasible candidates best first, each on the validation samples until one holds the stable_fraction "
           "constraint there; family_wise_error_bound = min(1, feasible_candidates * (1 - confidence)) bounds the "
           "chance that the chosen candidate's true stable fraction is below the bound (Bonferroni over every "
           "candidate that could have been validated, not only the ones made)"},
          {"candidates", list},
          {"draws", draws_json(u, samples)}};
}

std::string history_csv(const ordered_json& history) {
  std::string out;
  std::string line;
  for (const auto& c : history["columns"])
    line += (line.empty() ? "" : ",") + doe::csv_field(c["name"].get<std::string>());
  out += line + "\n";
  for (const auto& row : history["rows"]) {
    line.clear();
    bool first = true;
    for (const auto& c : history["columns"]) {
      const ordered_json& v = row[c["name"].get<std::string>()];
      if (!first) line += ",";
      first = false;
      if (v.is_string())
        line += doe::csv_field(v.get<std::string>());
      else if (!v.is_null())
        line += v.dump();
    }
    out += line + "\n";
  }
  return out;
}

std::string summarize_reasons(const std::vector<std::unique_ptr<Search>>& searches) {
  if (searches.size() == 1) return searches.front()->reason;
  std::map<std::string, int> counts;
  std::vector<std::string> order;
  for (const auto& s : searches) {
    const std::string keyword = s->reason.substr(0, s->reason.find(':'));
    if (counts[keyword]++ == 0) order.push_back(keyword);
  }
  std::string text = std::to_string(searches.size()) + " starts:";
  for (std::size_t i = 0; i < order.size(); ++i)
    text += (i ? ", " : " ") + std::to_string(counts[order[i]]) + " " + order[i];
  return text;
}

// ---- the surrogate phase of SCREEN+<local> (optimize/surrogate.h) ----

// h of an outcome for the feasibility model: <= 0 exactly when feasible. Per constraint, the
// margin beyond its tolerance in units of its bound's size (|bound|, at least the tolerance and
// 1e-12), squashed by asinh and capped at kFailedH: period1_residual 0.014 against 0.05 gives
// -0.67, 0.1 gives 0.88, 1.28 the cap. A boolean constraint gives -1 (holds) or +1. h is the
// largest over the constraints (-1 with none); a run that did not run ok gets kFailedH.
double feasibility_measure(const Spec& spec, const Outcome& o) {
  if (!o.has_objective) return kFailedH;
  double h = -1;
  for (std::size_t i = 0; i < spec.constraints.size(); ++i) {
    const Constraint& c = spec.constraints[i];
    double hi = 0;
    if (c.kind == Constraint::Kind::equals_bool) {
      hi = o.violation[i] <= c.tolerance ? -1.0 : 1.0;
    } else {
      const double scale = std::max({std::fabs(c.bound), c.tolerance, 1e-12});
      hi = std::asinh((o.c[i] - c.tolerance) / scale);
      if (o.violation[i] <= c.tolerance)
        hi = std::min(hi, 0.0);  // the verdict decides at the edge
      else
        hi = std::max(hi, 1e-9);
    }
    h = i == 0 ? hi : std::max(h, hi);
  }
  return std::min(kFailedH, std::max(-kFailedH, h));
}

// The score (objective, negated when minimizing) a row's run returned, also when its status is not
// ok (a nose dive still has a mean speed); false when it returned none (the run threw).
bool returned_score(const Search& search, const Row& r, double& score) {
  const Outcome& o = r.entry->outcome;
  if (o.has_objective) {
    score = search.score(o);
    return true;
  }
  const Spec& spec = search.spec();
  const ordered_json& responses = r.entry->record.at("responses");
  if (!responses.is_object() || !responses.contains(spec.objective) || !responses[spec.objective].is_number())
    return false;
  const double v = responses[spec.objective].get<double>();
  score = spec.maximize ? v : -v;
  return std::isfinite(v);
}

// Runs `model` (start -2): spec.surrogate points, each proposed from every row of `before` and
// of `model` itself so far. Stops early when the search is halted (time, internal failure).
void run_surrogate(Search& model, const std::vector<const Row*>& before) {
  const Spec& spec = model.spec();
  const std::size_t d = spec.variables.size();
  std::vector<SurrogatePoint> points;
  std::vector<double> best_after;  // the best feasible score among points[0..i] (-inf: none)
  std::set<std::string> keys;
  const auto add = [&](const Row& r) {
    if (!keys.insert(r.key).second) return;
    SurrogatePoint p;
    p.u.resize(d);
    for (std::size_t j = 0; j < d; ++j) {
      const Variable& v = spec.variables[j];
      p.u[j] = (r.values[j] - v.lo) / (v.hi - v.lo);
    }
    const Outcome& o = r.entry->outcome;
    // The objective model takes the run's value whenever the run returned one, also when its
    // status is not ok: it shows the slope into the region that fails. Feasibility still follows
    // the status (h = kFailedH).
    p.ran = returned_score(model, r, p.score);
    p.h = feasibility_measure(spec, o);
    p.feasible = o.feasible;
    double best = best_after.empty() ? -std::numeric_limits<double>::infinity() : best_after.back();
    if (p.feasible && p.ran) best = std::max(best, p.score);
    best_after.push_back(best);
    points.push_back(std::move(p));
  };
  for (const Row* r : before) add(*r);
  if (points.empty()) return;
  // Each proposal is a new point, except when rounding (integer variables) or clamping lands on
  // one already seen; a bounded number of such repeats keeps the loop finite.
  int attempts = 0;
  int local_start = -1;  // the phase's points when its local third began
  while (static_cast<int>(model.seen.size()) < spec.surrogate && attempts++ < 3 * spec.surrogate + 10) {
    bool local_only = static_cast<int>(model.seen.size()) >= local_third_start(spec.surrogate);
    // surrogate_stall = W > 0: after the local third's first W points, a local point whose last W
    // points did not raise the best feasible score is proposed globally instead (a stalled
    // neighbourhood hands its turn back to exploration until a point improves again).
    const std::size_t w = static_cast<std::size_t>(spec.surrogate_stall);
    if (local_only && w > 0) {
      if (local_start < 0) local_start = static_cast<int>(model.seen.size());
      if (model.seen.size() >= static_cast<std::size_t>(local_start) + w && points.size() > w &&
          !(best_after.back() > best_after[points.size() - 1 - w]))
        local_only = false;
    }
    // surrogate_clusters = k > 0: the local point proposed after n points of this phase looks only
    // around cluster n mod k (a proposal depends only on the points before it: resume replays it).
    const int cluster = local_only && spec.surrogate_clusters > 0
                            ? static_cast<int>(model.seen.size() % static_cast<std::size_t>(spec.surrogate_clusters))
                            : -1;
    const Proposal p = propose(points, static_cast<int>(d), doe::run_seed(spec.seed ^ 0x6D6F64656CULL, attempts),
                               local_only, cluster);  // "model"
    std::vector<double> x(d);
    for (std::size_t j = 0; j < d; ++j) {
      const Variable& v = spec.variables[j];
      x[j] = v.lo + p.u[j] * (v.hi - v.lo);
    }
    const Row* r = model.request(x.data(), Call::objective);
    if (!r) break;
    add(*r);
  }
}

// ---- the edge phase of SCREEN+<local> ("edge", optimize/optimizer.h 2c) ----

// Targets farther than this from the best feasible point (normalized coordinates) are not
// bracketed: a segment that long crosses other regions rather than the boundary beside the best
// point (estimated, not measured: a quarter of the unit cube's side).
constexpr double kEdgeRadius = 0.25;
// A segment is bisected until it is shorter than this (normalized): about 0.001 m of a 0.2 m
// range, finer than the patches of the outdoor robot's period-1 strip (docs/optimize.md, "The
// grid's best": the speed jumps by half over 0.02 m of x). Estimated, not measured.
constexpr double kEdgeResolution = 0.004;
// A segment also ends after this many midpoints in a row that did not improve: its crossing of
// the boundary is then within 1 / 2^kEdgeMisses of its length from b (b is already on the
// boundary there), and the budget goes to another direction. Chosen on the analytic cliff of
// tests/optimize/edge_test.cpp, not measured on the robot.
constexpr int kEdgeMisses = 3;

// Runs `edge` (start -3): spec.edge points, bisecting segments b -> i from the best feasible row b
// (the first of the highest score, in history order) to an infeasible row i near it, chosen
// among the rows of `before` and of the phase itself (not as targets: its own rows lie on the
// segments already bisected). The midpoint m is evaluated; m feasible and faster than b becomes b
// (the bisection continues towards i), otherwise m becomes i. A segment ends when shorter than
// kEdgeResolution or after kEdgeMisses midpoints in a row that did not improve; the next starts
// from the best feasible row then. Targets, in order: those
// whose run returned a score above b's (whatever their status), then those that ran ok, then the
// rest; nearest first within each; each at most kEdgeRadius from b and used once. Depends only on
// the rows and their values (resume replays it); stops early when the search is halted.
void run_edge(Search& edge, const std::vector<const Row*>& before) {
  const Spec& spec = edge.spec();
  const std::size_t d = spec.variables.size();
  std::set<std::string> used;  // the targets' keys
  const auto midpoint = [&](const std::vector<double>& a, const std::vector<double>& b) {
    std::vector<double> m(d);
    for (std::size_t j = 0; j < d; ++j) m[j] = 0.5 * (a[j] + b[j]);
    return m;
  };
  // At most one target per row, each with at least one proposal: the loop ends.
  while (static_cast<int>(edge.seen.size()) < spec.edge) {
    std::vector<const Row*> rows = before;
    for (const auto& r : edge.rows) rows.push_back(&r);
    const Row* b = best_feasible(spec, rows);
    if (!b) return;
    const double b_score = edge.score(b->entry->outcome);
    struct Target {
      int rank;
      double distance;
      const Row* row;
    };
    std::vector<Target> targets;
    for (const Row* r : before) {
      if (r->entry->outcome.feasible || used.count(r->key)) continue;
      const double dist = normalized_distance(spec, r->values, b->values);
      if (dist > kEdgeRadius || dist < kEdgeResolution) continue;
      double score = 0;
      const int rank = returned_score(edge, *r, score) && score > b_score ? 0 : r->entry->outcome.has_objective ? 1 : 2;
      targets.push_back({rank, dist, r});
    }
    if (targets.empty()) return;
    const Target& t = *std::min_element(targets.begin(), targets.end(), [](const Target& x, const Target& y) {
      return x.rank != y.rank ? x.rank < y.rank : x.distance < y.distance;  // the earlier row on ties
    });
    used.insert(t.row->key);
    std::vector<double> lo = b->values, hi = t.row->values;
    double lo_score = b_score;
    int misses = 0;  // midpoints in a row that did not improve
    while (static_cast<int>(edge.seen.size()) < spec.edge && normalized_distance(spec, lo, hi) >= kEdgeResolution &&
           misses < kEdgeMisses) {
      const std::vector<double> m = edge.engine.values_of(midpoint(lo, hi).data());
      const std::string key = point_key(m);
      if (key == point_key(lo) || key == point_key(hi)) break;  // integer rounding: nothing between them
      const Row* r = edge.request(m.data(), Call::objective);
      if (!r) return;
      const Outcome& o = r->entry->outcome;
      if (o.feasible && edge.score(o) > lo_score) {
        lo = r->values;
        lo_score = edge.score(o);
        misses = 0;
      } else {
        hi = r->values;
        ++misses;
      }
    }
  }
}
}  // namespace

doe::RunRequest point_request(const Spec& spec, const std::vector<double>& values) {
  doe::RunRequest r;
  r.seed = doe::run_seed(spec.seed, doe::fnv1a64(point_key(values)));
  r.set = spec.base_set;
  for (const auto& [key, value] : spec.simulation.items()) r.set["simulation." + key] = value;
  r.factors = ordered_json::object();
  for (std::size_t j = 0; j < spec.variables.size(); ++j) {
    const ordered_json v = variable_value(spec.variables[j], values[j]);
    r.factors[spec.variables[j].path] = v;
    r.set[spec.variables[j].path] = v;
  }
  for (const auto& c : spec.couple) r.set[c.path] = c.scale * values[static_cast<std::size_t>(c.variable)];
  return r;
}

double normalized_distance(const Spec& spec, const std::vector<double>& a, const std::vector<double>& b) {
  double d2 = 0;
  for (std::size_t j = 0; j < spec.variables.size(); ++j) {
    const Variable& v = spec.variables[j];
    const double u = (a[j] - b[j]) / (v.hi - v.lo);
    d2 += u * u;
  }
  return std::sqrt(d2);
}

std::string point_key(const std::vector<double>& values) {
  std::string key;
  char text[40];
  for (std::size_t j = 0; j < values.size(); ++j) {
    std::snprintf(text, sizeof text, "%a", values[j]);
    if (j) key += ",";
    key += text;
  }
  return key;
}

std::string progress_line(int points, int budget, int feasible, const std::string& objective, bool found, double best,
                          const std::string& at) {
  std::string s = "optimize: " + std::to_string(points) + "/" + std::to_string(budget) + " points, " +
                  std::to_string(feasible) + " feasible";
  if (found) {
    char text[40];
    std::snprintf(text, sizeof text, "%.6g", best);
    s += ", best " + objective + " = " + text;
    if (!at.empty()) s += " at " + at;
  }
  return s;
}

Result optimize(const Spec& spec, const doe::Evaluator& evaluate, const Options& options) {
  const std::filesystem::path dir = doe::prepare_out_dir(options.out_dir, options.jobs);

  EvaluationJournal journal((dir / "evaluations.jsonl").string(), spec, options.quiet);
  Progress progress(spec, doe::ProgressPrinter::mode_for(options.quiet));
  Engine engine(spec, evaluate, journal, progress);
  if (spec.uncertainty.enabled) {
    engine.samples = draw_samples(spec.uncertainty, spec.uncertainty.samples, spec.uncertainty.seed);
    engine.validation_samples =
        draw_samples(spec.uncertainty, spec.uncertainty.validation_samples, validation_stream(spec.uncertainty.seed));
    engine.jobs = options.jobs;
  }
  for (const auto& [key, record] : journal.records()) {
    if (key.rfind(kValidationKeyPrefix, 0) == 0) continue;  // a validation, read by validate()
    auto entry = std::make_shared<Entry>();
    entry->record = record;
    entry->outcome = derive(spec, record);
    engine.cache.preload(key, std::move(entry));
  }
  if (!options.quiet && !journal.records().empty())
    std::fprintf(stderr, "optimize: resuming '%s': %zu points already in the journal\n", spec.name.c_str(),
                 journal.records().size());
  if (spec.max_time_s > 0) {
    engine.has_deadline = true;
    engine.deadline =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(spec.max_time_s));
  }

  // The searches and their budgets.
  std::vector<std::unique_ptr<Search>> searches;
  std::unique_ptr<Search> screen;  // SCREEN+<local>: its rows come first (start -1)
  std::unique_ptr<Search> model;   // its surrogate phase (start -2), after the screen's rows
  std::unique_ptr<Search> edge;    // its edge phase (start -3), after the surrogate's rows
  std::vector<int> refined_rows;   // the screen rows the local searches start from
  if (spec.screened) {
    const auto points = screen_points(spec);
    screen = std::make_unique<Search>(engine, -1, std::vector<double>(), spec.screen);
    std::vector<std::exception_ptr> errors(points.size());
    doe::parallel_for(points.size(), options.jobs, [&](std::size_t k) {
      try {
        engine.prefetch(points[k]);
      } catch (...) {
        errors[k] = std::current_exception();
        engine.abort = true;
      }
    });
    for (const auto& e : errors)
      if (e) {
        progress.finish();
        std::rethrow_exception(e);
      }
    for (const auto& x : points) {
      const Row* r = nullptr;
      try {
        r = screen->request(x.data(), Call::objective);
      } catch (...) {
        screen->fail(std::current_exception());
      }
      if (!r) break;
    }
    if (screen->error) {
      progress.finish();
      std::rethrow_exception(screen->error);
    }
    if (screen->stop == Stop::time) {
      screen->code = "NLOPT_MAXTIME_REACHED";
      screen->reason = "max_time_s: the time limit of " + number_text(spec.max_time_s) + " s was reached in the screen";
    }
    std::vector<const Row*> pool;  // the screen's rows, then the surrogate's: history rows 0, 1, ...
    for (const auto& r : screen->rows) pool.push_back(&r);
    // A phase after the rows of `pool` (start -2: the surrogate's, -3: the edge phase's), whose
    // rows then join the pool; its time limit ends the screen's search.
    const auto run_phase = [&](std::unique_ptr<Search>& phase, int start, int budget, const char* name,
                               void (*run)(Search&, const std::vector<const Row*>&)) {
      phase = std::make_unique<Search>(engine, start, std::vector<double>(), budget);
      try {
        run(*phase, pool);
      } catch (...) {
        phase->fail(std::current_exception());
      }
      if (phase->error) {
        progress.finish();
        std::rethrow_exception(phase->error);
      }
      if (phase->stop == Stop::time) {
        screen->stop = Stop::time;
        screen->code = "NLOPT_MAXTIME_REACHED";
        screen->reason = "max_time_s: the time limit of " + number_text(spec.max_time_s) + " s was reached in " + name;
      }
      for (const auto& r : phase->rows) pool.push_back(&r);
    };
    // The surrogate's points (start -2), after the screen's rows.
    if (spec.surrogate > 0 && screen->stop == Stop::none)
      run_phase(model, -2, spec.surrogate, "the surrogate phase", run_surrogate);
    // The edge phase's points (start -3), after the surrogate's rows.
    if (spec.edge > 0 && screen->stop == Stop::none) run_phase(edge, -3, spec.edge, "the edge phase", run_edge);
    // The points that ran (with an objective), in two rankings (the earlier row on ties):
    // by_feasible: feasible points by score, then the others by total violation (least first);
    // by_objective: all by score, feasible or not.
    std::vector<int> ran;
    for (std::size_t i = 0; i < pool.size(); ++i)
      if (!pool[i]->cached && pool[i]->entry->outcome.has_objective) ran.push_back(static_cast<int>(i));
    const auto outcome = [&](int i) -> const Outcome& { return pool[static_cast<std::size_t>(i)]->entry->outcome; };
    std::vector<int> by_feasible = ran, by_objective = ran;
    std::stable_sort(by_feasible.begin(), by_feasible.end(), [&](int a, int b) {
      const Outcome &oa = outcome(a), &ob = outcome(b);
      if (oa.feasible != ob.feasible) return oa.feasible;
      if (oa.feasible) return screen->score(oa) > screen->score(ob);
      return oa.total_violation < ob.total_violation;
    });
    std::stable_sort(by_objective.begin(), by_objective.end(),
                     [&](int a, int b) { return screen->score(outcome(a)) > screen->score(outcome(b)); });
    // refine_from: "feasible" takes by_feasible's first, "objective" by_objective's, "mixed"
    // alternates (by_feasible first), skipping points already taken.
    std::vector<int> order;
    std::size_t fi = 0, oi = 0;
    const std::size_t want =
        screen->stop == Stop::time ? 0 : std::min(ran.size(), static_cast<std::size_t>(spec.refine));
    while (order.size() < want) {
      const bool from_objective =
          spec.refine_from == "objective" || (spec.refine_from == "mixed" && order.size() % 2 == 1);
      std::vector<int>& list = from_objective ? by_objective : by_feasible;
      std::size_t& next = from_objective ? oi : fi;
      while (next < list.size() && std::find(order.begin(), order.end(), list[next]) != order.end()) ++next;
      if (next < list.size())
        order.push_back(list[next++]);
      else if (spec.refine_from != "mixed")
        break;
    }
    if (order.empty() && screen->code.empty()) {
      screen->code = "NLOPT_FAILURE";
      screen->reason = "failure: no screen point ran (every one failed), so there is nothing to refine";
    }
    // Each local search's budget counts its start, a screen point already simulated: one more
    // than its share of what the screen left, so the total stays within max_evaluations.
    std::set<std::string> spent = screen->seen;
    if (model) spent.insert(model->seen.begin(), model->seen.end());
    if (edge) spent.insert(edge->seen.begin(), edge->seen.end());
    const int left = spec.max_evaluations - static_cast<int>(spent.size());
    const int n = static_cast<int>(order.size());
    std::vector<double> step;
    if (spec.refine_step > 0)
      for (const auto& v : spec.variables) step.push_back(spec.refine_step * (v.hi - v.lo));
    for (int k = 0; k < n; ++k) {
      const int budget = 1 + left / n + (k < left % n ? 1 : 0);
      const Row& from = *pool[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])];
      searches.push_back(std::make_unique<Search>(engine, k, from.values, budget));
      searches.back()->initial_step = step;
      refined_rows.push_back(order[static_cast<std::size_t>(k)]);
    }
  } else if (spec.multistart) {
    const auto starts = latin_hypercube_starts(spec);
    for (int k = 0; k < spec.starts; ++k) {
      const int budget = spec.max_evaluations / spec.starts + (k < spec.max_evaluations % spec.starts ? 1 : 0);
      searches.push_back(std::make_unique<Search>(engine, k, starts[static_cast<std::size_t>(k)], budget));
    }
  } else {
    std::vector<double> x0;
    for (const auto& v : spec.variables) x0.push_back(v.start);
    searches.push_back(std::make_unique<Search>(engine, 0, x0, spec.max_evaluations));
  }

  doe::parallel_for(searches.size(), options.jobs, [&](std::size_t k) { run_search(*searches[k]); });
  progress.finish();
  for (const auto& s : searches)
    if (s->error) std::rethrow_exception(s->error);

  // The result.
  Result result;
  std::vector<const Row*> rows;
  if (screen)
    for (const auto& r : screen->rows) rows.push_back(&r);
  if (model)
    for (const auto& r : model->rows) rows.push_back(&r);
  if (edge)
    for (const auto& r : edge->rows) rows.push_back(&r);
  for (const auto& s : searches)
    for (const auto& r : s->rows) rows.push_back(&r);
  // The best feasible row (the earliest on ties); with validation_samples, the best that also
  // holds on the validation samples, taken best first after every search (so identical across --jobs).
  std::vector<std::size_t> ranked;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (rows[i]->entry->outcome.feasible) ranked.push_back(i);
  const auto score_of = [&](std::size_t i) { return objective_score(spec, rows[i]->entry->outcome); };
  std::stable_sort(ranked.begin(), ranked.end(),
                   [&](std::size_t a, std::size_t b) { return score_of(a) > score_of(b); });
  std::map<std::string, Validation> validations;  // by point key
  std::vector<std::size_t> validated_rows;        // in the order made
  const bool validating = spec.uncertainty.validation_samples > 0;
  std::set<std::string> candidates;  // distinct feasible points: any could have been validated
  for (const std::size_t i : ranked) candidates.insert(rows[i]->key);
  const Row* best = nullptr;
  bool incomplete = false;
  for (const std::size_t i : ranked) {
    if (validating) {
      auto v = validations.find(rows[i]->key);
      if (v == validations.end()) {
        const Validation made = validate(engine, rows[i]->key, rows[i]->values, rows[i]->seed);
        if (made.incomplete) {
          incomplete = true;
          break;
        }
        v = validations.emplace(rows[i]->key, made).first;
        validated_rows.push_back(i);
        if (!made.replayed) result.validation_runs += spec.uncertainty.validation_samples + 1;
        if (!made.passed && result.first_refused_values.empty()) result.first_refused_values = rows[i]->values;
        if (!options.quiet)
          std::fprintf(stderr, "optimize: validation %zu of at most %zu candidates, %s = %.6g at %s: %s\n",
                       validated_rows.size(), candidates.size(), spec.objective.c_str(),
                       rows[i]->entry->outcome.objective, point_text(rows[i]->values).c_str(),
                       made.passed ? "passed" : made.reason.c_str());
      }
      if (!v->second.passed) continue;
    }
    best = rows[i];
    result.best_index = static_cast<int>(i);
    break;
  }
  if (validating) {
    result.validation = validation_json(spec, engine.validation_samples, rows, validated_rows, validations,
                                        static_cast<int>(candidates.size()), incomplete);
    result.feasible_candidates = static_cast<int>(candidates.size());
    result.validation_incomplete = incomplete;
    // The progress line printed before validation named the search's best; this one the validated best.
    if (!options.quiet) {
      if (best)
        std::fprintf(stderr, "optimize: validated best %s = %.6g at %s\n", spec.objective.c_str(),
                     best->entry->outcome.objective, point_text(best->values).c_str());
      else
        std::fprintf(stderr, "optimize: %s\n", not_found_text(result).c_str());
    }
  }
  const auto feasible_row = [&](const Row& r) { return feasible_not_refused(r, validations); };
  int best_start = 0;
  result.best_point = ordered_json();
  result.best_set = ordered_json();
  result.best_responses = ordered_json();
  if (best) {
    result.found = true;
    best_start = best->start;
    result.best_objective = best->entry->outcome.objective;
    result.best_point = ordered_json::object();
    result.best_set = spec.base_set;
    for (std::size_t j = 0; j < spec.variables.size(); ++j) {
      const ordered_json v = variable_value(spec.variables[j], best->values[j]);
      result.best_point[spec.variables[j].path] = v;
      result.best_set[spec.variables[j].path] = v;
    }
    for (const auto& c : spec.couple)
      result.best_set[c.path] = c.scale * best->values[static_cast<std::size_t>(c.variable)];
    result.best_responses = best->entry->record.at("responses");
    result.best_values = best->values;
  }
  if (spec.uncertainty.enabled) {
    // The nominal optimum of the same search: the best row for the nominal run's objective under
    // the constraints on the nominal run (stable_fraction left out).
    Spec nominal = spec;
    nominal.objective = spec.response;
    nominal.statistic.clear();
    nominal.constraints.clear();
    for (const auto& c : spec.constraints)
      if (c.response != kStableFraction) nominal.constraints.push_back(c);
    double best_score = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Outcome o = derive(nominal, rows[i]->entry->record);
      if (!o.feasible) continue;
      const double score = objective_score(spec, o);
      if (!result.nominal_found || score > best_score) {
        result.nominal_found = true;
        result.nominal_index = static_cast<int>(i);
        result.nominal_objective = o.objective;
        result.nominal_values = rows[i]->values;
        best_score = score;
      }
    }
    result.nominal_point = ordered_json();
    if (result.nominal_found) {
      result.nominal_point = ordered_json::object();
      for (std::size_t j = 0; j < spec.variables.size(); ++j)
        result.nominal_point[spec.variables[j].path] = variable_value(spec.variables[j], result.nominal_values[j]);
    }
    result.samples = draws_json(spec.uncertainty, engine.samples);
  }
  if (searches.empty()) {  // a screen that refined nothing
    result.nlopt_code = screen->code;
    result.stop_reason = screen->reason;
  } else {
    // A best point of the screen itself: the local search from it (the first) found nothing
    // better, so it is that search's optimum.
    result.nlopt_code = searches[static_cast<std::size_t>(std::max(0, best_start))]->code;
    result.stop_reason = summarize_reasons(searches);
  }
  if (screen) {
    result.screen_points = static_cast<int>(screen->seen.size());
    for (const auto& r : screen->rows) result.screen_feasible += !r.cached && feasible_row(r);
    result.refined_rows = refined_rows;
    if (model) {
      result.surrogate_points = static_cast<int>(model->seen.size());
      for (const auto& r : model->rows) result.surrogate_feasible += !r.cached && feasible_row(r);
    }
    if (edge) {
      result.edge_points = static_cast<int>(edge->seen.size());
      for (const auto& r : edge->rows) result.edge_feasible += !r.cached && feasible_row(r);
    }
  }
  // The nearest infeasible row to the best, in coordinates normalized by each variable's range.
  if (best) {
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = *rows[i];
      if (feasible_row(r)) continue;
      const double d = normalized_distance(spec, r.values, best->values);
      if (result.nearest_infeasible_index < 0 || d < result.nearest_infeasible_distance) {
        result.nearest_infeasible_index = static_cast<int>(i);
        result.nearest_infeasible_distance = d;
      }
    }
    if (result.nearest_infeasible_index >= 0) {
      const Row& r = *rows[static_cast<std::size_t>(result.nearest_infeasible_index)];
      result.nearest_infeasible_point = ordered_json::object();
      for (std::size_t j = 0; j < spec.variables.size(); ++j)
        result.nearest_infeasible_point[spec.variables[j].path] = variable_value(spec.variables[j], r.values[j]);
      // A row refused by validation ran ok on the search's samples: its status is why it was refused.
      const auto v = validations.find(r.key);
      result.nearest_infeasible_status =
          r.entry->outcome.feasible && v != validations.end() ? v->second.reason : r.entry->outcome.status;
    }
  }
  result.evaluations = static_cast<int>(rows.size());
  result.simulated = engine.simulated;
  result.replayed = engine.replayed;
  std::set<std::string> distinct;
  for (const Row* r : rows) distinct.insert(r->key);
  result.points = static_cast<int>(distinct.size());
  for (const auto& s : searches) {
    StartSummary st;
    st.index = s->index;
    st.x0 = ordered_json::object();
    for (std::size_t j = 0; j < spec.variables.size(); ++j) st.x0[spec.variables[j].path] = s->x0[j];
    st.nlopt_code = s->code;
    st.stop_reason = s->reason;
    st.evaluations = static_cast<int>(s->rows.size());
    st.points = static_cast<int>(s->seen.size());
    st.budget = s->budget;
    result.starts.push_back(std::move(st));
  }
  result.history = history_json(spec, rows, validations);

  doe::write_atomically((dir / "history.json").string(), result.history.dump(2) + "\n");
  doe::write_atomically((dir / "history.csv").string(), history_csv(result.history));
  if (result.found) {
    doe::write_atomically((dir / "best.json").string(), result.best_set.dump(2) + "\n");
  } else {
    std::error_code ec;  // a missing file is fine
    std::filesystem::remove(dir / "best.json", ec);
  }
  return result;
}

std::string not_found_text(const Result& r) {
  if (r.found) return "";
  if (r.validation.is_null() || r.feasible_candidates == 0) return "no feasible point";
  const std::string n =
      std::to_string(r.feasible_candidates) + " feasible candidate" + (r.feasible_candidates == 1 ? "" : "s");
  if (r.validation_incomplete)
    return n + ", " + kValidationIncomplete + " (max_time_s reached after " +
           std::to_string(r.validation.value("made", 0)) + " validations, none passed)";
  return n + ", all refused by validation";
}

ordered_json to_json(const Result& r) {
  ordered_json starts = ordered_json::array();
  for (const auto& s : r.starts)
    starts.push_back({{"index", s.index},
                      {"x0", s.x0},
                      {"nlopt_code", s.nlopt_code},
                      {"stop_reason", s.stop_reason},
                      {"evaluations", s.evaluations},
                      {"points", s.points},
                      {"budget", s.budget}});
  ordered_json nearest;  // null without a best point or an infeasible one
  if (r.found && r.nearest_infeasible_index >= 0)
    nearest = {{"distance", r.nearest_infeasible_distance},
               {"point", r.nearest_infeasible_point},
               {"index", r.nearest_infeasible_index},
               {"status", r.nearest_infeasible_status}};
  ordered_json out = {{"found", r.found},
                      {"best_point", r.best_point},
                      {"best_set", r.best_set},
                      {"best_responses", r.best_responses},
                      {"best_objective", r.found ? ordered_json(r.best_objective) : ordered_json()},
                      {"best_index", r.best_index},
                      {"nlopt_code", r.nlopt_code},
                      {"stop_reason", r.stop_reason},
                      {"evaluations", r.evaluations},
                      {"points", r.points},
                      {"simulated", r.simulated},
                      {"replayed", r.replayed},
                      {"nearest_infeasible", nearest},
                      {"starts", starts}};
  if (r.screen_points > 0)
    out["screen"] = {{"points", r.screen_points}, {"feasible", r.screen_feasible}, {"refined_rows", r.refined_rows}};
  if (r.surrogate_points > 0) out["surrogate"] = {{"points", r.surrogate_points}, {"feasible", r.surrogate_feasible}};
  if (r.edge_points > 0) out["edge"] = {{"points", r.edge_points}, {"feasible", r.edge_feasible}};
  if (!r.validation.is_null()) out["validation_runs"] = r.validation_runs;
  if (!r.samples.is_null())
    out["robust"] = {{"samples", r.samples},
                     {"validation", r.validation},
                     {"nominal_optimum",
                      {{"found", r.nominal_found},
                       {"point", r.nominal_point},
                       {"objective", r.nominal_found ? ordered_json(r.nominal_objective) : ordered_json()},
                       {"index", r.nominal_index}}}};
  return out;
}

}  // namespace sprawl::opt

namespace sprawl::opt {

nlohmann::ordered_json reevaluate(const Spec& spec, const doe::Evaluator& evaluate, const std::vector<double>& values,
                                  const std::vector<std::vector<double>>& samples, int jobs) {
  const doe::RunRecord rec =
      robust_record(spec.uncertainty, samples, spec.response, "", 0, evaluate, point_request(spec, values), jobs);
  ordered_json point = ordered_json::object();
  for (std::size_t j = 0; j < spec.variables.size(); ++j)
    point[spec.variables[j].path] = variable_value(spec.variables[j], values[j]);
  ordered_json out = {{"point", point}, {"nominal_status", rec.status}};
  out["nominal_" + spec.response] =
      rec.responses.contains(spec.response) ? rec.responses[spec.response] : ordered_json();
  out["nominal_period1"] = rec.responses.contains("period1") ? rec.responses["period1"] : ordered_json();
  out["fresh"] = sample_summary(rec.responses, spec.response);
  out["fresh_runs"] = rec.responses["samples"];
  return out;
}

nlohmann::ordered_json robust_report(const Spec& spec, const Result& result, const doe::Evaluator& evaluate, int jobs) {
  if (!spec.uncertainty.enabled) return ordered_json();
  const std::uint64_t stream = fresh_stream(spec.uncertainty.seed);
  const auto fresh = draw_samples(spec.uncertainty, spec.uncertainty.fresh_samples, stream);
  double bound = -1;  // the stable_fraction bound, if any
  for (const auto& c : spec.constraints)
    if (c.response == kStableFraction && c.kind == Constraint::Kind::min)
      bound = std::max(bound, c.bound - c.tolerance);
  const std::string stat = mean_name(spec.response);
  ordered_json out = {{"fresh_samples", spec.uncertainty.fresh_samples},
                      {"fresh_seed_stream", "fresh_stream(uncertainty.seed)"},
                      {"stable_fraction_bound", bound >= 0 ? ordered_json(bound) : ordered_json()}};
  ordered_json re = ordered_json::object();  // out["reevaluated"]; a local: a reference into out would dangle
  const auto add = [&](const char* name, const std::vector<double>& values) {
    ordered_json e = reevaluate(spec, evaluate, values, fresh, jobs);
    if (bound >= 0) e["holds_stable_fraction_bound"] = e["fresh"][kStableFraction].get<double>() >= bound;
    re[name] = std::move(e);
  };
  if (result.found) add("robust_optimum", result.best_values);
  if (result.nominal_found) add("nominal_optimum", result.nominal_values);
  if (!result.first_refused_values.empty()) add("first_refused", result.first_refused_values);
  if (!spec.compare.empty()) add("compare", spec.compare);
  if (re.contains("robust_optimum") && re.contains("nominal_optimum")) {
    const double r = re["robust_optimum"]["fresh"][stat].get<double>();
    const double n = re["nominal_optimum"]["fresh"][stat].get<double>();
    out["price_of_robustness"] = {{stat, n - r}};
    const auto& rn = re["robust_optimum"]["nominal_" + spec.response];
    const auto& nn = re["nominal_optimum"]["nominal_" + spec.response];
    if (rn.is_number() && nn.is_number())
      out["price_of_robustness"]["nominal_" + spec.response] = nn.get<double>() - rn.get<double>();
  }
  out["reevaluated"] = re;
  out["fresh_draws"] = draws_json(spec.uncertainty, fresh);
  return out;
}

}  // namespace sprawl::opt
