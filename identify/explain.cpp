#include "identify/explain.h"

#include "doe/executor.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>

#include <Eigen/Dense>
#include <nlopt.h>

#include "core/error.h"

namespace sprawl::identify {
namespace {

// A missing metric (a run that failed) counts as this z-score: far worse than any fit, finite so
// that the optimizer can still move away from it.
constexpr double kMissingZ = 100.0;

using Clock = std::chrono::steady_clock;

// Thrown by Evaluator::summary when a new simulation is asked for after the wall-clock limit. Not
// a std::exception: it stops the fit under way (through NLopt's callback, which keeps it and
// rethrows once nlopt_optimize has returned) and is caught by the step that started the fit.
struct TimeUp {};

double to_value(double u, const FitParam& p) {
  u = std::clamp(u, 0.0, 1.0);
  if (p.log_scale) return std::exp(std::log(p.lo) + u * (std::log(p.hi) - std::log(p.lo)));
  return p.lo + u * (p.hi - p.lo);
}

double to_unit(double v, const FitParam& p) {
  if (!std::isfinite(v)) return 0.5;
  if (p.log_scale) return std::clamp((std::log(v) - std::log(p.lo)) / (std::log(p.hi) - std::log(p.lo)), 0.0, 1.0);
  return std::clamp((v - p.lo) / (p.hi - p.lo), 0.0, 1.0);
}

// One model under fit: fixed overrides, then the fitted parameters (and those coupled to them).
struct Model {
  Sets fixed;
  std::vector<FitParam> params;
  std::vector<Coupled> coupled;

  Sets sets(const std::vector<double>& u) const {
    Sets s = fixed;
    for (std::size_t i = 0; i < params.size(); ++i) s.emplace_back(params[i].path, to_value(u[i], params[i]));
    for (const Coupled& c : coupled)
      for (std::size_t i = 0; i < params.size(); ++i)
        if (params[i].path == c.of) s.emplace_back(c.path, c.factor * to_value(u[i], params[i]));
    return s;
  }
  nlohmann::ordered_json values(const std::vector<double>& u) const {
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    for (std::size_t i = 0; i < params.size(); ++i) j[params[i].path] = to_value(u[i], params[i]);
    for (const Coupled& c : coupled)
      for (std::size_t i = 0; i < params.size(); ++i)
        if (params[i].path == c.of) j[c.path] = c.factor * to_value(u[i], params[i]);
    return j;
  }
};

// The phase of the work the calling thread is doing (docs/explain.md "Speed"): every simulation is
// counted under the phase of the thread that asked for it (`runs_by_phase`). Helper threads of one
// cost evaluation take their caller's phase.
thread_local std::string t_phase = "other";

struct PhaseScope {
  std::string saved;
  explicit PhaseScope(std::string p) : saved(std::move(t_phase)) { t_phase = std::move(p); }
  ~PhaseScope() { t_phase = std::move(saved); }
  PhaseScope(const PhaseScope&) = delete;
  PhaseScope& operator=(const PhaseScope&) = delete;
};

// The memo key of a run: its sets by path (the last of a repeated path wins, as it does when they
// are applied), so that the same point asked for in another order (a block fit puts the uncertain
// parameters before the candidate's own, the joint fit after them) is simulated once. Valid when
// the sets commute, which distinct leaf paths do (the CLI writes each into the design's JSON and
// validates once, after all: core/scenario_io.cpp apply_overrides); where one path lies inside
// another ("legs" and "legs.splay_deg") the order is kept in the key.
std::string memo_key(const Sets& all) {
  std::map<std::string, const nlohmann::json*> by_path;
  for (const auto& [p, v] : all) by_path[p] = &v;
  bool nested = false;
  for (const auto& [a, va] : by_path)
    for (const auto& [b, vb] : by_path)
      nested = nested || (b.size() > a.size() && b.compare(0, a.size(), a) == 0 && b[a.size()] == '.');
  nlohmann::json key = nlohmann::json::array();
  if (nested)
    for (const auto& [p, v] : all) key.push_back({p, v});
  else
    for (const auto& [p, v] : by_path) key.push_back({p, *v});
  return key.dump();
}

class Evaluator {
 public:
  Evaluator(const MeasuredData& d, const SummaryFn& f, double max_time_s, int jobs = 1,
            std::shared_ptr<const std::map<std::string, nlohmann::json>> journaled = nullptr,
            std::function<void(const std::string&, const nlohmann::json&, bool)> on_run = {})
      : data_(d),
        run_(f),
        start_(Clock::now()),
        journaled_(std::move(journaled)),
        on_run_(std::move(on_run)),
        idle_(std::max(1, jobs) - 1) {
    if (max_time_s > 0) {
      limited_ = has_deadline_ = true;
      deadline_ = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(max_time_s));
    }
  }

  double elapsed_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  bool time_limit_reached() const { return time_up_.load(); }
  // True (and remembered as reached) once the limit has passed.
  bool past_time_limit() {
    if (has_deadline_ && Clock::now() >= deadline_) time_up_ = true;
    return has_deadline_ && time_up_.load();
  }
  // New simulations are served again (past_time_limit still tells the truth).
  void lift_time_limit() { limited_ = false; }

  // Worker slots (docs/explain.md "Speed"): `jobs` threads may simulate at once. A thread doing
  // explain's work holds a slot (Slot); a cost evaluation hands its other experiments' runs to
  // helper threads while slots are free (the baseline's calibration, the last fits, the profiles),
  // so that no core idles while one fit finishes. Which thread runs a point changes no number.
  struct Slot {
    Evaluator& ev;
    explicit Slot(Evaluator& e) : ev(e) { --ev.idle_; }
    ~Slot() { ++ev.idle_; }
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
  };
  // The calling thread stops working (it waits for a parallel_for), and starts again.
  void release_slot() { ++idle_; }
  void take_slot() { --idle_; }

  // The summary of experiment e under `sets` (memoized: fits revisit points).
  nlohmann::json summary(const Sets& sets, std::size_t e) { return summary_at(sets, data_.experiments[e].conditions); }

  // The summaries of several points (sets, then conditions), the ones not yet simulated shared
  // with helper threads while worker slots are free. Every point is computed whatever the
  // others give (so the runs made do not depend on the threads' timing); the first failure, in
  // the points' order, is rethrown after all are done.
  std::vector<nlohmann::json> summaries_at(const std::vector<std::pair<const Sets*, const Sets*>>& points) {
    const std::size_t n = points.size();
    std::vector<nlohmann::json> out(n);
    std::size_t fresh = 0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      for (const auto& [s, c] : points) {
        Sets all = *s;
        all.insert(all.end(), c->begin(), c->end());
        const std::string k = memo_key(all);
        if (cache_.find(k) == cache_.end() && !(journaled_ && journaled_->count(k))) ++fresh;
      }
    }
    int helpers = 0;
    while (static_cast<std::size_t>(helpers) + 1 < fresh) {
      int free = idle_.load();
      if (free <= 0 || !idle_.compare_exchange_weak(free, free - 1)) {
        if (free <= 0) break;
        continue;
      }
      ++helpers;
    }
    if (helpers == 0) {
      for (std::size_t k = 0; k < n; ++k) out[k] = summary_at(*points[k].first, *points[k].second);
      return out;
    }
    std::vector<std::exception_ptr> errors(n);
    std::atomic<std::size_t> next{0};
    const auto work = [&] {
      for (std::size_t k; (k = next++) < n;) {
        try {
          out[k] = summary_at(*points[k].first, *points[k].second);
        } catch (...) {
          errors[k] = std::current_exception();
        }
      }
    };
    std::vector<std::thread> threads;
    const std::string phase = t_phase;
    for (int h = 0; h < helpers; ++h) {
      try {
        threads.emplace_back([&, phase] {
          t_phase = phase;
          work();
          ++idle_;
        });
      } catch (...) {  // no thread: its slot back, the others do the work
        ++idle_;
      }
    }
    work();
    for (auto& t : threads) t.join();
    for (const auto& e : errors)
      if (e) std::rethrow_exception(e);
    return out;
  }

  // The summary under `sets` then `conditions` (a measured experiment's or a proposed one's).
  nlohmann::json summary_at(const Sets& sets, const Sets& conditions) {
    Sets all = sets;
    for (const auto& c : conditions) all.push_back(c);
    const std::string k = memo_key(all);
    {
      // The key of the sets in the order asked (the memo key before the sort by path): how many
      // distinct ones there are is how many runs an order-sensitive memo would have made.
      nlohmann::json raw = nlohmann::json::array();
      for (const auto& [p, v] : all) raw.push_back({p, v});
      std::lock_guard<std::mutex> lock(mu_);
      ordered_keys_.insert(raw.dump());
    }
    // A point is simulated once: a thread that asks for a point another thread is simulating
    // waits for that run instead of starting its own (so `runs` counts distinct points and is the
    // same on every rerun, whatever the threads' timing).
    std::shared_future<nlohmann::json> other;
    std::promise<nlohmann::json> mine;
    {
      std::lock_guard<std::mutex> lock(mu_);
      auto it = cache_.find(k);
      if (it != cache_.end()) return it->second;
      if (journaled_) {
        // Read back from the journal: counted here, where it is first used, as the run it replaces
        // would have been (no seconds: none were spent).
        const auto j = journaled_->find(k);
        if (j != journaled_->end()) {
          // Compared with == and type-checked: a journal's wrong type is no type_error here.
          const nlohmann::json& js = j->second;
          const bool was_refused = js.is_object() && js.contains("status") && js["status"] == "refused";
          const bool has_reason = was_refused && js.contains("failure_reason") && js["failure_reason"].is_string();
          count_run(was_refused, has_reason ? js["failure_reason"].get<std::string>() : std::string(), 0.0);
          ++journaled_runs_;
          return cache_.emplace(k, j->second).first->second;
        }
      }
      auto f = in_flight_.find(k);
      if (f != in_flight_.end())
        other = f->second;
      else if (limited_ && past_time_limit())
        throw TimeUp{};
      else
        in_flight_.emplace(k, mine.get_future().share());
    }
    if (other.valid()) return other.get();
    // A point the model refuses (the dt stability check, a run-size limit: an InputError) is a
    // failed evaluation with its reason, as in `sprawl optimize`: its metrics are missing, so it
    // costs kMissingZ per observation. Nothing is thrown out of here into NLopt's C frames or
    // out of a worker thread.
    nlohmann::json s;
    bool refused = false;
    const Clock::time_point t0 = Clock::now();
    try {
      try {
        s = run_(all);
      } catch (const InputError& refusal) {
        s = {{"status", "refused"}, {"failure_reason", refusal.what()}};
        refused = true;
      }
      if (on_run_) on_run_(k, s, refused);  // journaled before it is served
    } catch (...) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        in_flight_.erase(k);
      }
      mine.set_exception(std::current_exception());  // the waiters see the same failure
      throw;
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      count_run(refused, refused ? s["failure_reason"].get<std::string>() : std::string(),
                std::chrono::duration<double>(Clock::now() - t0).count());
      cache_.emplace(k, s);
      in_flight_.erase(k);
    }
    mine.set_value(s);
    return s;
  }

  // Points the model refused, and the reason of the first.
  std::pair<long, std::string> refusals() {
    std::lock_guard<std::mutex> lock(mu_);
    return {refused_, first_refusal_};
  }

  // The z-score of every observation of `experiments`, in their order (each experiment's
  // observations in the data's order); a metric the run could not produce counts as kMissingZ.
  std::vector<double> zs(const Sets& sets, const std::vector<std::size_t>& experiments) {
    std::vector<std::pair<const Sets*, const Sets*>> points;
    for (std::size_t e : experiments) points.emplace_back(&sets, &data_.experiments[e].conditions);
    const std::vector<nlohmann::json> s = summaries_at(points);
    std::vector<double> t;
    for (std::size_t k = 0; k < experiments.size(); ++k)
      for (double z : z_scores(s[k], data_.experiments[experiments[k]])) t.push_back(std::isfinite(z) ? z : kMissingZ);
    return t;
  }

  // The chi-square of `experiments`: the sum of their zs() squared.
  double cost(const Sets& sets, const std::vector<std::size_t>& experiments) {
    double sum = 0;
    for (double z : zs(sets, experiments)) sum += z * z;
    return sum;
  }

  const MeasuredData& data() const { return data_; }

  // Simulations by phase: (runs, seconds spent in them, summed over threads).
  std::map<std::string, std::pair<long, double>> runs_by_phase() {
    std::lock_guard<std::mutex> lock(mu_);
    return by_phase_;
  }

  long runs() {
    std::lock_guard<std::mutex> lock(mu_);
    return runs_;
  }
  // Of runs(), the points read back from the journal.
  long journaled_runs() {
    std::lock_guard<std::mutex> lock(mu_);
    return journaled_runs_;
  }
  // Distinct points counted by their sets in the order asked (>= runs()).
  long ordered_points() {
    std::lock_guard<std::mutex> lock(mu_);
    return static_cast<long>(ordered_keys_.size());
  }

 private:
  // One run used (simulated, or read back from the journal), under mu_.
  void count_run(bool refused, const std::string& reason, double seconds) {
    ++runs_;
    auto& ph = by_phase_[t_phase];
    ++ph.first;
    ph.second += seconds;
    if (refused) {
      ++refused_;
      if (first_refusal_.empty()) first_refusal_ = reason;
    }
  }

  const MeasuredData& data_;
  const SummaryFn& run_;
  const Clock::time_point start_;
  const std::shared_ptr<const std::map<std::string, nlohmann::json>> journaled_;
  const std::function<void(const std::string&, const nlohmann::json&, bool)> on_run_;
  bool limited_ = false;  // summary() refuses new simulations after the deadline
  bool has_deadline_ = false;
  Clock::time_point deadline_{};
  std::atomic<bool> time_up_{false};
  std::mutex mu_;
  std::map<std::string, nlohmann::json> cache_;
  std::map<std::string, std::shared_future<nlohmann::json>> in_flight_;  // points being simulated
  std::map<std::string, std::pair<long, double>> by_phase_;
  std::set<std::string> ordered_keys_;
  std::atomic<int> idle_;  // free worker slots
  long runs_ = 0;
  long journaled_runs_ = 0;
  long refused_ = 0;
  std::string first_refusal_;
};

struct FitResult {
  std::vector<double> u;
  double cost = 0;
  int evaluations = 0;
};

// Told every point (the model's unit box) a fit simulates: the pool a fold's refit starts from
// (refit_fold).
using Seen = std::function<void(const std::vector<double>&)>;

struct Objective {
  Evaluator* ev = nullptr;
  const Seen* seen = nullptr;
  const Model* model = nullptr;
  const std::vector<std::size_t>* experiments = nullptr;
  int evaluations = 0;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_u;
  nlopt_opt opt = nullptr;     // set while NLopt runs: objective() stops it on a failure
  std::exception_ptr failure;  // an internal failure inside NLopt, rethrown after it returns
};

double evaluate(Objective* o, unsigned n, const double* x) {
  std::vector<double> u(x, x + n);
  const double c = o->ev->cost(o->model->sets(u), *o->experiments);
  ++o->evaluations;
  if (o->seen && *o->seen) (*o->seen)(u);
  if (c < o->best) {
    o->best = c;
    o->best_u = u;
  }
  return c;
}

// NLopt's callback: no exception may unwind through its C frames. An internal failure is kept,
// the search stopped, and the exception rethrown once nlopt_optimize has returned.
double objective(unsigned n, const double* x, double*, void* data) {
  auto* o = static_cast<Objective*>(data);
  try {
    return evaluate(o, n, x);
  } catch (...) {
    if (!o->failure) o->failure = std::current_exception();
    if (o->opt) nlopt_force_stop(o->opt);
    return std::numeric_limits<double>::infinity();
  }
}

// Local least squares in the unit box from u0: golden section on [u0 - step, u0 + step] for one
// parameter; BOBYQA with initial step step / 2 for several.
FitResult fit(Evaluator& ev, const Model& m, std::vector<double> u0, const std::vector<std::size_t>& experiments,
              int max_evaluations, double step, const Seen& seen = {}) {
  FitResult r;
  const unsigned n = static_cast<unsigned>(m.params.size());
  Objective o;
  o.ev = &ev;
  o.seen = &seen;
  o.model = &m;
  o.experiments = &experiments;
  if (n == 0) {
    r.cost = ev.cost(m.sets({}), experiments);
    r.evaluations = 1;
    return r;
  }
  o.best_u = u0;
  o.best = evaluate(&o, n, u0.data());
  if (n == 1 && max_evaluations > 2) {
    // One parameter: golden-section search on [u0 - step, u0 + step] (clipped to the box), the
    // bracket the coarse scan leaves around its best point. Robust where the cost is not smooth
    // enough for a quadratic model; the best point seen is kept.
    constexpr double kInvPhi = 0.6180339887498949;
    double a = std::max(0.0, u0[0] - step), b = std::min(1.0, u0[0] + step);
    double x1 = b - kInvPhi * (b - a), x2 = a + kInvPhi * (b - a);
    double f1 = evaluate(&o, 1, &x1), f2 = evaluate(&o, 1, &x2);
    while (o.evaluations < max_evaluations && b - a > 1e-4) {
      if (f1 <= f2) {
        b = x2;
        x2 = x1;
        f2 = f1;
        x1 = b - kInvPhi * (b - a);
        f1 = evaluate(&o, 1, &x1);
      } else {
        a = x1;
        x1 = x2;
        f1 = f2;
        x2 = a + kInvPhi * (b - a);
        f2 = evaluate(&o, 1, &x2);
      }
    }
  } else if (max_evaluations > 1) {
    std::unique_ptr<nlopt_opt_s, void (*)(nlopt_opt)> opt(nlopt_create(NLOPT_LN_BOBYQA, n), nlopt_destroy);
    std::vector<double> lo(n, 0.0), hi(n, 1.0), dx(n, 0.5 * step);
    nlopt_set_lower_bounds(opt.get(), lo.data());
    nlopt_set_upper_bounds(opt.get(), hi.data());
    nlopt_set_initial_step(opt.get(), dx.data());
    nlopt_set_min_objective(opt.get(), objective, &o);
    nlopt_set_maxeval(opt.get(), max_evaluations - 1);
    nlopt_set_xtol_abs1(opt.get(), 2e-3);
    std::vector<double> x = u0;
    double f = 0;
    o.opt = opt.get();
    nlopt_optimize(opt.get(), x.data(), &f);  // the best point seen is kept whatever it returns
    o.opt = nullptr;
    if (o.failure) std::rethrow_exception(o.failure);
  }
  r.u = o.best_u;
  r.cost = o.best;
  r.evaluations = o.evaluations;
  return r;
}

// fit() over the parameters `which` of m only, the others held at u; returns the updated u.
std::vector<double> fit_block(Evaluator& ev, const Model& m, std::vector<double> u,
                              const std::vector<std::size_t>& which, const std::vector<std::size_t>& experiments,
                              int max_evaluations, double step, int* evals, const Seen& seen = {}) {
  Model sub;
  sub.fixed = m.fixed;
  for (std::size_t k = 0; k < m.params.size(); ++k)
    if (std::find(which.begin(), which.end(), k) == which.end())
      sub.fixed.emplace_back(m.params[k].path, to_value(u[k], m.params[k]));
  std::vector<double> u0;
  for (std::size_t k : which) {
    sub.params.push_back(m.params[k]);
    u0.push_back(u[k]);
  }
  // Couplings whose source is in the block move with it; the others are fixed with their source.
  for (const Coupled& c : m.coupled) {
    bool inside = false;
    for (std::size_t k : which) inside = inside || m.params[k].path == c.of;
    if (inside)
      sub.coupled.push_back(c);
    else
      for (std::size_t k = 0; k < m.params.size(); ++k)
        if (m.params[k].path == c.of) sub.fixed.emplace_back(c.path, c.factor * to_value(u[k], m.params[k]));
  }
  // The block's points told as points of m (the others at u).
  Seen lifted;
  if (seen)
    lifted = [&](const std::vector<double>& b) {
      std::vector<double> full = u;
      for (std::size_t i = 0; i < which.size(); ++i) full[which[i]] = b[i];
      seen(full);
    };
  const FitResult r = fit(ev, sub, u0, experiments, max_evaluations, step, lifted);
  *evals += r.evaluations;
  for (std::size_t i = 0; i < which.size(); ++i) u[which[i]] = r.u[i];
  return u;
}

std::vector<std::size_t> all_indices(std::size_t n) {
  std::vector<std::size_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i;
  return v;
}

struct Folds {
  std::vector<std::vector<std::size_t>> train, test;
};

Folds make_folds(std::size_t n, int requested) {
  const std::size_t k = requested > 0 ? std::min<std::size_t>(requested, n) : std::min<std::size_t>(n, 5);
  Folds f;
  for (std::size_t j = 0; j < k; ++j) {
    std::vector<std::size_t> tr, te;
    for (std::size_t i = 0; i < n; ++i) (i % k == j ? te : tr).push_back(i);
    f.train.push_back(tr);
    f.test.push_back(te);
  }
  return f;
}

// One start of a candidate's fit (docs/explain.md "Several starts").
struct StartInfo {
  std::string label;  // calibrated | design | scan minimum | scan point | scan of PATH (a baseline of 2+ parameters)
  std::vector<double> u;  // unit-box start (after its scan)
  double cost = 0;        // training cost reached from it
  int evaluations = 0;
};

// One fold's refit (docs/explain.md "Fold refits"): the fold's training cost at the full fit, at the
// refit's start (from_pool: a point of the full fit's other than the full fit itself) and after the
// refit, the held-out cost, whether the refit moved off the full fit.
struct FoldRefit {
  double train_start = 0, train_pool = 0, train = 0, holdout = 0;
  bool from_pool = false, moved = false;
  int evaluations = 0, sweeps = 0;  // evaluations: the refit's own (the pool's reads are not counted)
  std::size_t pool_points = 0;
  std::size_t pick_points = 0;   // distinct points of the pick's variance (fold_pick_variance)
  double pick_effective = 1;     // their Kish effective number, (sum w)^2 / sum w^2
  double pick_var = 0;           // the held-out cost's variance over them
  std::size_t pick_missing = 0;  // points left out: a held-out metric missing (kMissingZ)
};

// A fold's refit, the same rule for the baseline, every candidate and every shift, whatever the
// number of free parameters n (docs/explain.md "Fold refits: the start"):
// 1. its start is ranked by the fold's training cost only: of the points the full fit simulated
//    (its scans, starts and descents, `pool`; each one run under every experiment, so its fold cost
//    is read from the memo at no run) and the full fit itself, the one of lowest training cost of
//    the fold (the full fit keeps a tie). On a rough cost the full fit is the pool's best under
//    *all* the data, held-out experiment included: a refit from it that cannot find a lower point
//    (most could not: 220 of 297 in the 11 cases of 2026-12-24) predicts the held-out experiment
//    with parameters picked partly by it, so its held-out z-score was a training residual. What
//    is left: the pool itself was made by searches driven by all the data (it is densest where the
//    cost of all experiments is low), and a model's pool is as wide as its fit's search (the
//    baseline's: a local fit from the design's values and one from each uncertain parameter's scan;
//    a candidate's: scans and several starts);
// 2. from there, sweeps of coordinate descent: each parameter in turn by golden section on
//    u +- 0.1 of its unit box (clipped) with at most `per_param` evaluations; sweeps repeat while
//    one lowers the fold's training cost by more than kFoldSweepTol, at most kFoldMaxSweeps.
// A joint BOBYQA refit with the old budget never left its initial design for n >= 2 (its first
// 2n + 1 evaluations are interpolation points 0.05 from u0): the candidate's held-out cost was
// its training cost while the baseline's golden section really refitted.
constexpr double kFoldStep = 0.1;
// kFoldSweepTol in chi-square units: at most 1/160 of the held-out rule's G at its limit (>= 4 holdout_sd^2 = 16);
// the rule's floor is 2 folds kFoldSweepTol (holdout_floor).
constexpr double kFoldSweepTol = 0.1;
constexpr int kFoldMaxSweeps = 3;

FoldRefit refit_fold(Evaluator& ev, const Model& m, const std::vector<double>& u_full,
                     const std::vector<std::vector<double>>& pool, const std::vector<std::size_t>& train, int per_param,
                     FitResult* out) {
  FoldRefit f;
  std::vector<double> u = u_full;
  double cost = ev.cost(m.sets(u), train);
  f.train_start = cost;
  int evals = 1;
  // Memoized: simulated by the full fit. Its own phase, so that a run here (a memo miss, which
  // would be a defect) shows in runs_by_phase.
  {
    PhaseScope start_phase(t_phase + " start");
    for (const std::vector<double>& p : pool) {
      const double c = ev.cost(m.sets(p), train);
      if (c < cost) {
        cost = c;
        u = p;
        f.from_pool = true;
      }
    }
  }
  f.train_pool = cost;
  f.pool_points = pool.size();
  // Below 3 evaluations a golden section cannot move a parameter (ExplainSettings): no sweep.
  for (int sweep = 0; sweep < kFoldMaxSweeps && !m.params.empty() && per_param >= 3; ++sweep) {
    const double before = cost;
    for (std::size_t k = 0; k < m.params.size(); ++k) {
      int e = 0;
      u = fit_block(ev, m, u, {k}, train, per_param, kFoldStep, &e);
      evals += e - 1;  // its first evaluation is the current point, already counted
    }
    cost = ev.cost(m.sets(u), train);  // memoized: the block searches' best point
    ++f.sweeps;
    if (before - cost <= kFoldSweepTol) break;
  }
  f.train = cost;
  for (std::size_t k = 0; k < u.size(); ++k) f.moved = f.moved || u[k] != u_full[k];
  f.evaluations = evals;
  out->u = u;
  out->cost = cost;
  out->evaluations = evals;
  return f;
}

// The variance of a fold's held-out cost from its refit's pick (docs/explain.md "Fold refits: the
// pick's noise"), in chi-square units squared: pick_variance over the distinct points whose held-out
// experiments were simulated (the refit's, the full fit's and the pool's), each point's training
// chi-square of the fold and held-out cost (the sum of its held-out z^2, so that the observations of
// one pick vary together). A point with a held-out metric missing (z = kMissingZ, a stand-in with
// no Gaussian meaning: its 100^2 per metric would set the variance alone) is left out and counted;
// when the refit's own point has one, no spread is claimed (variance 0, the refit counted as
// missing): its held-out cost is then the stand-in's, far beyond any spread. The training data cannot tell these points
// apart by more than their weights say, and on a rough cost their held-out predictions differ (a training cost lower by
// 0.56 moved a held-out cost by 39.8 on 2026-12-24): the refit's pick is one draw of them. The prediction itself stays
// the refit's: the pool is densest near the full fit, which saw the held-out experiment, so a weighted mean is pulled
// back to it (tried 2026-12-25: on the analytic parabola the held-out cost fell below the training cost). Read from the
// memo under the phase "MODEL/folds start": no run.
double fold_pick_variance(Evaluator& ev, const Model& m, const std::vector<std::vector<double>>& pool,
                          const std::vector<double>& u_full, const FitResult& refit, const std::vector<double>& z_refit,
                          const std::vector<std::size_t>& train, const std::vector<std::size_t>& test, FoldRefit* f) {
  const auto missing = [](const std::vector<double>& z) { return std::find(z.begin(), z.end(), kMissingZ) != z.end(); };
  f->pick_points = 1;
  if (missing(z_refit)) {  // the refit's own prediction is the stand-in: no spread is claimed
    f->pick_missing = 1;
    return 0.0;
  }
  double holdout_refit = 0;
  for (double v : z_refit) holdout_refit += v * v;
  std::set<std::vector<double>> seen{refit.u};
  std::vector<double> train_costs{refit.cost}, holdout_costs{holdout_refit};
  {
    PhaseScope start_phase(t_phase + " start");
    const auto add = [&](const std::vector<double>& p) {
      if (!seen.insert(p).second) return;
      const std::vector<double> z = ev.zs(m.sets(p), test);
      if (missing(z)) {  // no Gaussian claim: left out
        ++f->pick_missing;
        return;
      }
      double h = 0;
      for (double v : z) h += v * v;
      train_costs.push_back(ev.cost(m.sets(p), train));
      holdout_costs.push_back(h);
    };
    add(u_full);
    for (const std::vector<double>& p : pool) add(p);
  }
  const PickVariance pv = pick_variance(train_costs, holdout_costs);
  f->pick_points = train_costs.size();
  f->pick_effective = pv.effective_points;
  f->pick_var = pv.variance;
  return pv.variance;
}

nlohmann::ordered_json fold_refits_json(const std::vector<FoldRefit>& v) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const FoldRefit& f : v)
    a.push_back({{"train_cost_at_full_fit", f.train_start},
                 {"start_from_pool", f.from_pool},
                 {"pool_points", f.pool_points},
                 {"train_cost_at_start", f.train_pool},
                 {"train_cost", f.train},
                 {"holdout_cost", f.holdout},
                 {"holdout_pick_sd", std::sqrt(f.pick_var)},
                 {"pick_points", f.pick_points},
                 {"pick_points_missing", f.pick_missing},
                 {"pick_effective_points", f.pick_effective},
                 {"moved", f.moved},
                 {"evaluations", f.evaluations},
                 {"sweeps", f.sweeps}});
  return a;
}

struct Assessment {
  std::string id, description;
  Model model;
  FitResult full;
  double holdout = 0;
  std::vector<double> fold_costs;
  // The held-out z-score of every observation (each is held out exactly once, by the fold of its
  // experiment; kMissingZ for a metric missing), in the data's order: experiments, then each one's
  // observations. Its squares are the held-out chi-square terms.
  std::vector<double> holdout_z;
  double holdout_pick_var = 0;  // the folds' pick variances added up (fold_pick_variance)
  std::vector<FoldRefit> fold_refits;
  int evaluations = 0;
  double bic = 0;
  std::vector<StartInfo> starts;
  std::size_t best_start = 0;
};

// The coarse scan of parameter j from `start` (the others held): the grid's (u, cost).
std::vector<std::pair<double, double>> scan_param(Evaluator& ev, const Model& m, const std::vector<double>& start,
                                                  std::size_t j, const std::vector<std::size_t>& all, int points,
                                                  int* evals, const Seen& seen) {
  std::vector<std::pair<double, double>> grid;
  for (int i = 0; i < points; ++i) {
    std::vector<double> u = start;
    u[j] = static_cast<double>(i) / (points - 1);
    grid.emplace_back(u[j], ev.cost(m.sets(u), all));
    ++*evals;
    if (seen) seen(u);
  }
  return grid;
}

// The grid point of lowest cost (the first of equals).
double grid_best(const std::vector<std::pair<double, double>>& g) {
  std::size_t b = 0;
  for (std::size_t i = 1; i < g.size(); ++i)
    if (g[i].second < g[b].second) b = i;
  return g[b].first;
}

// `own` = how many of m.params are the candidate's own (the rest are the uncertain parameters).
// `design_u`: the uncertain parameters' values before the calibration (unit box), the second start.
Assessment assess(Evaluator& ev, const Model& m, const std::vector<double>& u0, bool scan, std::size_t own,
                  const ExplainSettings& st, const Folds& folds, std::size_t n_experiments, std::size_t n_obs,
                  const std::vector<double>& design_u = {}, const std::string& label = "fit") {
  Assessment a;
  a.model = m;
  const auto all = all_indices(n_experiments);
  int evals = 0;
  const bool scanning = scan && !m.params.empty() && st.scan_points > 1;
  const double step = scan ? 1.0 / std::max(st.scan_points - 1, 1) : 0.2;
  // Every point the full fit simulates (each under all the experiments): the folds' starts.
  std::vector<std::vector<double>> pool;
  const Seen seen = [&pool](const std::vector<double>& u) { pool.push_back(u); };
  // One local fit from `start`.
  auto descend = [&](std::vector<double> start, int* e) {
    if (own < m.params.size() && own > 0) {
      // With uncertain parameters, block coordinate descent before the joint polish: the
      // candidate's own parameters (uncertain ones held), then the uncertain ones (own held), then
      // the own again, then BOBYQA on all. A joint local search straight from the scan stalls where
      // the uncertain parameters have absorbed part of the effect and the cost is rough.
      std::vector<std::size_t> mine, theirs;
      for (std::size_t k = 0; k < m.params.size(); ++k) (k < own ? mine : theirs).push_back(k);
      start = fit_block(ev, m, start, mine, all, st.max_evaluations, step, e, seen);
      start = fit_block(ev, m, start, theirs, all, st.max_evaluations, 0.2, e, seen);
      start = fit_block(ev, m, start, mine, all, st.max_evaluations, 0.5 * step, e, seen);
      const FitResult r = fit(ev, m, start, all, std::max(2, st.max_evaluations / 2), 0.25 * step, seen);
      *e += r.evaluations;
      return r;
    }
    const FitResult r = fit(ev, m, start, all, st.max_evaluations, step, seen);
    *e += r.evaluations;
    return r;
  };
  // The starts (docs/explain.md "Several starts"), in this order, up to st.starts: 1. the
  // uncertain parameters at their calibrated values, the magnitude at the scan's best; 2. the
  // uncertain parameters at the design's own values (before the calibration, which may have
  // absorbed the effect), the magnitude at a scan made there; 3+. the calibrated values, the
  // magnitude at the first scan's other local minima by cost, then at its other points by cost,
  // each at least two grid steps from the magnitudes already started from.
  std::vector<StartInfo> starts;
  if (!scanning && own == 0 && !m.params.empty() && st.scan_points > 1 && st.baseline_scan) {
    // The baseline's calibration (docs/explain.md "The baseline's calibration: a scan first"): a
    // local fit from the design's values (the calibration of before), and each uncertain parameter
    // scanned alone from the design's values (the others held there) with a local fit from each
    // scan's best point where it is not the design's; the best fit is the baseline (on a tie, the
    // design's start), so its cost is never above the local fit's alone: a scan's best grid point
    // can lie in a worse basin (137.0 against the local fit's 122.7, the shipped valve delay). A local fit alone from
    // the design's values was measured to stop in a local minimum on these rough costs: with tau and p_max, 125.5
    // against the 20.9 a scan of tau finds (with 20, 40 or 80 evaluations); with p_max alone, 4 983 where p_max alone
    // reaches 459 from another start (2026-12-25). Scans in turn (p_max first, then tau at the p_max
    // found) missed tau too: p_max had absorbed part of its error.
    PhaseScope scan_phase("baseline/calibration");
    const double c0 = ev.cost(m.sets(u0), all);
    ++evals;
    seen(u0);
    starts.push_back({"design", u0, 0, 0});
    for (std::size_t j = 0; j < m.params.size(); ++j) {
      StartInfo s{"scan of " + m.params[j].path, u0, 0, 0};
      auto g = scan_param(ev, m, u0, j, all, st.scan_points, &evals, seen);
      g.insert(g.begin(), {u0[j], c0});  // first of equals: the design's point unless a grid point is lower
      s.u[j] = grid_best(g);
      // A start identical to an earlier one (a scan kept the design's point) is not fitted again.
      const bool repeat = std::any_of(starts.begin(), starts.end(), [&](const StartInfo& t) { return t.u == s.u; });
      if (!repeat) starts.push_back(s);
    }
  } else if (!scanning) {
    starts.push_back({"design", u0, 0, 0});  // the baseline's local fit from the design's values
  } else {
    PhaseScope scan1(label + "/scan calibrated");
    const auto g1 = scan_param(ev, m, u0, 0, all, st.scan_points, &evals, seen);
    StartInfo s1{"calibrated", u0, 0, 0};
    s1.u[0] = grid_best(g1);
    starts.push_back(s1);
    bool differs = false;
    for (std::size_t k = 0; k < design_u.size() && own + k < u0.size(); ++k)
      differs = differs || std::abs(design_u[k] - u0[own + k]) > 1e-9;
    if (static_cast<int>(starts.size()) < st.starts && differs) {
      StartInfo s2{"design", u0, 0, 0};
      for (std::size_t k = 0; k < design_u.size() && own + k < u0.size(); ++k) s2.u[own + k] = design_u[k];
      PhaseScope scan2(label + "/scan design");
      s2.u[0] = grid_best(scan_param(ev, m, s2.u, 0, all, st.scan_points, &evals, seen));
      starts.push_back(s2);
    }
    std::vector<std::size_t> minima, rest;
    for (std::size_t i = 0; i < g1.size(); ++i) {
      const bool left = i == 0 || g1[i].second <= g1[i - 1].second;
      const bool right = i + 1 == g1.size() || g1[i].second <= g1[i + 1].second;
      (left && right ? minima : rest).push_back(i);
    }
    const auto by_cost = [&](std::size_t x, std::size_t y) { return g1[x].second < g1[y].second; };
    std::stable_sort(minima.begin(), minima.end(), by_cost);
    std::stable_sort(rest.begin(), rest.end(), by_cost);
    std::vector<double> used{s1.u[0]};
    for (const auto* list : {&minima, &rest})
      for (std::size_t i : *list) {
        if (static_cast<int>(starts.size()) >= st.starts) break;
        bool near = false;
        for (double v : used) near = near || std::abs(v - g1[i].first) < 1.5 * step;
        if (near) continue;
        StartInfo s{list == &minima ? "scan minimum" : "scan point", u0, 0, 0};
        s.u[0] = g1[i].first;
        used.push_back(s.u[0]);
        starts.push_back(s);
      }
  }
  for (std::size_t k = 0; k < starts.size(); ++k) {
    int e = 0;
    PhaseScope phase(label == "baseline" ? std::string("baseline/calibration")
                                         : label + "/start " + std::to_string(k + 1) + " " + starts[k].label);
    const FitResult r = descend(starts[k].u, &e);
    evals += e;
    starts[k].cost = r.cost;
    starts[k].evaluations = e;
    if (k == 0 || r.cost < a.full.cost) {  // the earlier start keeps a tie
      a.full = r;
      a.best_start = k;
    }
  }
  a.starts = starts;
  PhaseScope fold_phase(label + "/folds");
  std::vector<std::size_t> first_obs(n_experiments + 1, 0);  // experiment e's observations start here
  for (std::size_t e = 0; e < n_experiments; ++e)
    first_obs[e + 1] = first_obs[e] + ev.data().experiments[e].observations.size();
  a.holdout_z.assign(n_obs, 0.0);
  for (std::size_t k = 0; k < folds.train.size(); ++k) {
    FitResult fr;
    FoldRefit f = refit_fold(ev, m, a.full.u, pool, folds.train[k], st.fold_max_evaluations, &fr);
    evals += fr.evaluations;
    const std::vector<double> z = ev.zs(m.sets(fr.u), folds.test[k]);
    double c = 0;
    std::size_t i = 0;
    for (std::size_t e : folds.test[k])
      for (std::size_t o = first_obs[e]; o < first_obs[e + 1]; ++o, ++i) {
        a.holdout_z[o] = z[i];
        c += z[i] * z[i];
      }
    a.holdout_pick_var += fold_pick_variance(ev, m, pool, a.full.u, fr, z, folds.train[k], folds.test[k], &f);
    f.holdout = c;
    a.fold_refits.push_back(f);
    a.fold_costs.push_back(c);
    a.holdout += c;
  }
  a.evaluations = evals;
  a.bic = a.full.cost + static_cast<double>(m.params.size()) * std::log(static_cast<double>(n_obs));
  return a;
}

// A fit's starts as reported (docs/explain.md "Several starts"): each start's label, its point in
// the model's values, the training cost its descent reached, its evaluations, and which is kept.
nlohmann::ordered_json starts_json(const Assessment& a) {
  nlohmann::ordered_json starts = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < a.starts.size(); ++k) {
    const StartInfo& si = a.starts[k];
    starts.push_back({{"label", si.label},
                      {"start", a.model.values(si.u)},
                      {"train_cost", si.cost},
                      {"evaluations", si.evaluations},
                      {"best", k == a.best_start}});
  }
  return starts;
}

// The paired held-out difference of two models (a's held-out cost minus b's), with their picks'
// variances.
PairedDifference paired(const Assessment& a, const Assessment& b) {
  return paired_difference(a.holdout_z, b.holdout_z, a.holdout_pick_var, b.holdout_pick_var);
}

// ---- Profiles (docs/explain.md "Profiles") ----
//
// The fit cost of a candidate with its magnitude x (the first parameter's departure from its
// baseline_value; for a baseline at infinity the compliance 1/value) held at fixed values and every
// other parameter (its own others and the uncertain ones) refitted. The interval at a level is the
// set of magnitudes whose profile cost is within `level` of the lowest, read between the points by
// linear interpolation; an end at the last point computed is open.
struct ProfilePoint {
  double x = 0, value = 0, cost = 0;
  bool null = false;  // the no-effect point
};

struct Interval {
  double lo = 0, hi = 0;
  bool lo_open = false, hi_open = false;
};

struct Profile {
  bool computed = false;
  std::string reason;  // when not computed
  std::vector<ProfilePoint> points;
  double null_cost = 0, min_cost = 0, level = 0;
  // The no-effect point's own local refit, and whether the baseline's fit, a point of the same
  // model, was lower and so taken as the no-effect cost.
  double null_refit_cost = 0;
  bool null_from_baseline = false;
  Interval interval, interval95;
  bool contains_null = false;
  int evaluations = 0;
};

Interval interval_at(const std::vector<ProfilePoint>& pts, double min_cost, double level) {
  std::size_t i0 = 0;
  for (std::size_t i = 1; i < pts.size(); ++i)
    if (pts[i].cost < pts[i0].cost) i0 = i;
  const double top = min_cost + level;
  const auto cross = [&](const ProfilePoint& in, const ProfilePoint& out) {
    return in.x + (out.x - in.x) * (top - in.cost) / (out.cost - in.cost);
  };
  Interval iv;
  std::size_t i = i0;
  while (i > 0 && pts[i - 1].cost <= top) --i;
  if (i == 0) {
    iv.lo = pts[0].x;
    iv.lo_open = true;
  } else {
    iv.lo = cross(pts[i], pts[i - 1]);
  }
  i = i0;
  while (i + 1 < pts.size() && pts[i + 1].cost <= top) ++i;
  if (i + 1 == pts.size()) {
    iv.hi = pts.back().x;
    iv.hi_open = true;
  } else {
    iv.hi = cross(pts[i], pts[i + 1]);
  }
  return iv;
}

// The profile of a fitted candidate (its assessment a, `own` of a.model.params its own) at the
// fitted magnitude times kProfileFractions; `level` is the naming rule's chi-square margin.
// `baseline_cost`: the baseline's training cost. When the candidate has no own parameter but its
// magnitude and none coupled (or, a stiffness, is rigid: switched off), its no-effect model is the baseline's model,
// whose fit is one of its points: the no-effect cost is the lower of the local refit from the
// candidate's values and the baseline's (a refit was measured at 1017 against the baseline's 432.5
// on 2026-12-25: a local refit from the candidate's point on a rough cost).
constexpr double kProfileFractions[] = {0.0, 0.5, 0.8, 1.0, 1.25, 2.0};
constexpr double kChi2OneDof95 = 3.841;  // the 95 % point of a chi-square with one degree of freedom

Profile profile(Evaluator& ev, const Assessment& a, const Candidate& c, std::size_t own, const ExplainSettings& st,
                std::size_t n_experiments, double level, double baseline_cost) {
  Profile pr;
  pr.level = level;
  const FitParam& p0 = a.model.params[0];
  const double m0 = c.baseline_value;
  const bool inverse = std::isinf(m0) && m0 > 0;
  if (std::isnan(m0) || (std::isinf(m0) && !inverse)) {
    pr.reason = "the baseline's value of " + p0.path + " is unknown (no no-effect point)";
    return pr;
  }
  const auto all = all_indices(n_experiments);
  const double fitted = to_value(a.full.u[0], p0);
  const double xhat = inverse ? 1.0 / fitted : fitted - m0;
  const int budget = std::max(4, st.max_evaluations / 2);
  std::vector<std::size_t> others;
  for (std::size_t k = 1; k < a.model.params.size(); ++k) others.push_back(k);
  // Whether the no-effect point with everything else refitted is the baseline's model: no own
  // parameter but the magnitude, and no coupled one (a coupling sets, e.g., a damping to factor x
  // the no-effect value, which need not be the design's damping when the design enables the
  // candidate). The rigid branch below switches the candidate off and is the baseline's model always.
  const bool baseline_model = own == 1 && c.coupled.empty();
  // The no-effect point's cost: its refit's, or the baseline's when lower and the same model.
  const auto null_cost = [&](double refit, bool same_model) {
    pr.null_refit_cost = refit;
    pr.null_from_baseline = same_model && baseline_cost < refit;
    return pr.null_from_baseline ? baseline_cost : refit;
  };
  for (double f : kProfileFractions) {
    if (f != 0.0 && xhat == 0.0) continue;  // fitted at the no-effect value: that point alone
    ProfilePoint pt;
    pt.x = f * xhat;
    pt.null = f == 0.0;
    if (f == 1.0) {
      pt.value = fitted;
      pt.cost = a.full.cost;
      pr.points.push_back(pt);
      continue;
    }
    if (inverse && pt.null) {
      // A rigid part: the candidate off, the uncertain parameters refitted from this fit's values.
      Model off;
      std::vector<double> u;
      for (std::size_t k = own; k < a.model.params.size(); ++k) {
        off.params.push_back(a.model.params[k]);
        u.push_back(a.full.u[k]);
      }
      pt.value = std::numeric_limits<double>::infinity();
      const FitResult r = fit(ev, off, u, all, budget, 0.2);
      pr.evaluations += r.evaluations;
      pt.cost = null_cost(r.cost, true);
      pr.points.push_back(pt);
      continue;
    }
    pt.value = inverse ? 1.0 / pt.x : m0 + pt.x;
    if (!pt.null && (pt.value < p0.lo || pt.value > p0.hi)) continue;  // beyond what explain searches
    std::vector<double> u = a.full.u;
    u[0] = to_unit(pt.value, p0);
    Model m = a.model;
    if (pt.null && (pt.value < p0.lo || pt.value > p0.hi)) {
      // The no-effect value outside the bounds (a design's own value): set it as is.
      m.fixed.emplace_back(p0.path, pt.value);
      for (const Coupled& cp : m.coupled)
        if (cp.of == p0.path) m.fixed.emplace_back(cp.path, cp.factor * pt.value);
      m.params.erase(m.params.begin());
      m.coupled.erase(
          std::remove_if(m.coupled.begin(), m.coupled.end(), [&](const Coupled& cp) { return cp.of == p0.path; }),
          m.coupled.end());
      u.erase(u.begin());
      const FitResult r = fit(ev, m, u, all, budget, 0.2);
      pr.evaluations += r.evaluations;
      pt.cost = null_cost(r.cost, baseline_model);
      pr.points.push_back(pt);
      continue;
    }
    int e = 0;
    if (!others.empty()) u = fit_block(ev, m, u, others, all, budget, 0.2, &e);
    pr.evaluations += e + 1;
    pt.cost = ev.cost(m.sets(u), all);  // memoized when the refit saw it
    if (pt.null) pt.cost = null_cost(pt.cost, baseline_model);
    pr.points.push_back(pt);
  }
  std::stable_sort(pr.points.begin(), pr.points.end(),
                   [](const ProfilePoint& x, const ProfilePoint& y) { return x.x < y.x; });
  pr.min_cost = std::numeric_limits<double>::infinity();
  for (const ProfilePoint& pt : pr.points) {
    pr.min_cost = std::min(pr.min_cost, pt.cost);
    if (pt.null) pr.null_cost = pt.cost;
  }
  pr.interval = interval_at(pr.points, pr.min_cost, level);
  pr.interval95 = interval_at(pr.points, pr.min_cost, kChi2OneDof95);
  pr.contains_null = pr.null_cost - pr.min_cost < level;
  pr.computed = true;
  return pr;
}

nlohmann::ordered_json profile_json(const Profile& pr, const Candidate& c) {
  nlohmann::ordered_json j;
  if (!pr.computed) {
    j["computed"] = false;
    j["reason"] = pr.reason;
    return j;
  }
  const bool inverse = std::isinf(c.baseline_value);
  j["param"] = c.params[0].path;
  j["magnitude"] = inverse ? "compliance 1/value" : "value - baseline_value";
  j["points"] = nlohmann::ordered_json::array();
  for (const ProfilePoint& pt : pr.points)
    j["points"].push_back(
        {{"magnitude", pt.x},
         {"value", std::isfinite(pt.value) ? nlohmann::ordered_json(pt.value) : nlohmann::ordered_json("infinity")},
         {"cost", pt.cost},
         {"no_effect", pt.null}});
  const auto iv = [](const Interval& i) {
    return nlohmann::ordered_json{
        {"magnitude_lo", i.lo}, {"magnitude_hi", i.hi}, {"lo_open", i.lo_open}, {"hi_open", i.hi_open}};
  };
  j["null_cost"] = pr.null_cost;
  j["null_refit_cost"] = pr.null_refit_cost;
  j["null_cost_from_baseline"] = pr.null_from_baseline;
  j["min_cost"] = pr.min_cost;
  j["level"] = pr.level;
  j["interval"] = iv(pr.interval);
  j["interval_95"] = iv(pr.interval95);
  j["contains_null"] = pr.contains_null;
  j["evaluations"] = pr.evaluations;
  return j;
}

nlohmann::ordered_json residual_table(Evaluator& ev, const MeasuredData& data, const Sets& sets) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (std::size_t e = 0; e < data.experiments.size(); ++e) {
    const Experiment& x = data.experiments[e];
    const nlohmann::json s = ev.summary(sets, e);
    const std::vector<double> z = z_scores(s, x);
    for (std::size_t i = 0; i < x.observations.size(); ++i) {
      const Observation& o = x.observations[i];
      nlohmann::ordered_json r;
      r["experiment"] = x.id;
      r["observable"] = o.name;
      r["measured"] = o.value;
      r["sigma"] = o.sigma;
      const auto it = s.find(o.name);
      r["simulated"] = (it != s.end() && it->is_number()) ? nlohmann::ordered_json(it->get<double>()) : nullptr;
      r["z"] = std::isfinite(z[i]) ? nlohmann::ordered_json(z[i]) : nullptr;
      rows.push_back(r);
    }
  }
  return rows;
}

double median(std::vector<double> v) {
  if (v.empty()) return 1.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// ---- Detection limits (docs/explain.md "Detection limits") ----
//
// Around the calibrated baseline, the observations are linearized in a candidate's magnitude x
// (its first parameter's departure from baseline_value; for a baseline at infinity, x = 1/value):
// y_i(x) ~ y_i(0) + J_i x. Data made of the baseline plus the effect at x plus noise would lower
// the chi-square by x^2 S, S = J'J - J'U (U'U)^-1 U'J in units of sigma: the Fisher information of
// x once the uncertain parameters (columns U, refitted with every candidate) have absorbed what
// they can. The limit is the x where that drop reaches what the selection rule asks for.

// The observations of one experiment (measured, or proposed with the data's typical sigmas).
struct Block {
  Sets conditions;
  std::vector<std::pair<std::string, double>> rows;  // observable, sigma
};

// The scaled differences (y_probe - y_base) / (sigma h) over the blocks, appended to *out; false
// when a run lacks a metric (a failed run has no derivative).
bool scaled_diffs(Evaluator& ev, const Sets& probe, const Sets& base, double h, const std::vector<Block>& blocks,
                  std::vector<double>* out) {
  // Every block's two runs first (shared with free worker slots), then the differences.
  std::vector<std::pair<const Sets*, const Sets*>> points;
  for (const Block& b : blocks) {
    points.emplace_back(&probe, &b.conditions);
    points.emplace_back(&base, &b.conditions);
  }
  const std::vector<nlohmann::json> ys = ev.summaries_at(points);
  for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
    const Block& b = blocks[bi];
    const nlohmann::json &yp = ys[2 * bi], &yb = ys[2 * bi + 1];
    for (const auto& [name, sigma] : b.rows) {
      const auto ip = yp.find(name), ib = yb.find(name);
      if (ip == yp.end() || ib == yb.end() || !ip->is_number() || !ib->is_number()) return false;
      out->push_back((ip->get<double>() - ib->get<double>()) / (sigma * h));
    }
  }
  return true;
}

// S = J'J - J'U (U'U)^+ U'J (>= 0).
double information(const std::vector<double>& j, const std::vector<std::vector<double>>& u) {
  const Eigen::Map<const Eigen::VectorXd> jv(j.data(), static_cast<Eigen::Index>(j.size()));
  double s = jv.squaredNorm();
  if (!u.empty()) {
    Eigen::MatrixXd um(static_cast<Eigen::Index>(j.size()), static_cast<Eigen::Index>(u.size()));
    for (std::size_t k = 0; k < u.size(); ++k)
      um.col(static_cast<Eigen::Index>(k)) =
          Eigen::Map<const Eigen::VectorXd>(u[k].data(), static_cast<Eigen::Index>(u[k].size()));
    const Eigen::VectorXd b = um.transpose() * jv;
    const Eigen::MatrixXd g = um.transpose() * um;
    s -= b.dot(g.completeOrthogonalDecomposition().solve(b));
  }
  return std::max(0.0, s);
}

// The uncertain parameters' columns over `blocks` (probe: half the candidates' fraction of the
// range, into the box); a column whose probe run failed is left out.
std::vector<std::vector<double>> uncertain_columns(Evaluator& ev, const ExplainSettings& st, const Sets& base_sets,
                                                   const std::vector<Block>& blocks) {
  std::vector<std::vector<double>> cols;
  for (const FitParam& p : st.uncertain) {
    Sets probe = base_sets;
    double h = 0.5 * st.probe_fraction * (p.hi - p.lo);
    for (auto& [path, v] : probe)
      if (path == p.path) {
        const double x = v.get<double>();
        if (x + h > p.hi && x - h >= p.lo) h = -h;
        v = x + h;
      }
    std::vector<double> col;
    if (scaled_diffs(ev, probe, base_sets, h, blocks, &col)) cols.push_back(col);
  }
  return cols;
}

// Concatenated columns of two row sets (data rows, then a proposal's).
std::vector<std::vector<double>> stack(const std::vector<std::vector<double>>& a,
                                       const std::vector<std::vector<double>>& b) {
  std::vector<std::vector<double>> out = a;
  for (std::size_t k = 0; k < out.size() && k < b.size(); ++k) out[k].insert(out[k].end(), b[k].begin(), b[k].end());
  return out;
}

struct Limit {
  bool computed = false;  // a value (false: null, with reason)
  bool time_up = false;   // not computed: the wall-clock limit
  std::string reason;
  bool inverse = false;  // baseline at infinity: x = 1 / value
  double m0 = 0;         // baseline_value
  double sign = 1;       // direction of the probes
  double x = 0;          // |x| at the limit
  double probe_x = 0;    // x of the probe the derivative was taken at (signed)
  int probes = 0;
  std::vector<double> j;  // scaled derivative over the data rows at probe_x
  double information = 0;
  double need = 0;      // the chi-square drop needed (required in explain)
  double pick_var = 0;  // the pick variance the held-out need counts
  double value() const { return inverse ? 1.0 / x : m0 + sign * x; }
  double probe_value() const { return inverse ? 1.0 / probe_x : m0 + probe_x; }
};

// The design under fit with the candidate at magnitude m (its other parameters at their start).
Sets candidate_sets(const Sets& base_sets, const Candidate& c, double m) {
  Sets s = base_sets;
  s.insert(s.end(), c.fixed.begin(), c.fixed.end());
  std::vector<double> vals;
  for (std::size_t k = 0; k < c.params.size(); ++k) {
    const FitParam& p = c.params[k];
    vals.push_back(k == 0 ? m : to_value(to_unit(std::isfinite(p.start) ? p.start : NAN, p), p));
    s.emplace_back(p.path, vals.back());
  }
  for (const Coupled& cp : c.coupled)
    for (std::size_t k = 0; k < c.params.size(); ++k)
      if (c.params[k].path == cp.of) s.emplace_back(cp.path, cp.factor * vals[k]);
  return s;
}

// The limit of one candidate: a first probe, then (when the prediction is more than 1.5x away from
// it and inside the bounds) a second probe at the predicted limit, whose secant is the one kept;
// or (when the prediction is beyond the bounds) a second probe the other way from the baseline.
Limit detection_limit(Evaluator& ev, const Candidate& c, const ExplainSettings& st, const Sets& base_sets,
                      const std::vector<Block>& blocks, const std::vector<std::vector<double>>& u, double need) {
  Limit L;
  try {
    if (c.params.empty()) {
      L.reason = "the candidate has no fitted parameter";
      return L;
    }
    const FitParam& p = c.params[0];
    L.m0 = c.baseline_value;
    L.inverse = std::isinf(L.m0) && L.m0 > 0;
    if (std::isnan(L.m0) || (std::isinf(L.m0) && !L.inverse)) {
      L.reason = "the baseline's value of " + p.path + " is unknown (no magnitude to measure the effect from)";
      return L;
    }
    if (L.inverse && !(p.hi > 0 && std::isfinite(p.hi))) {
      L.reason = "a baseline at infinity needs a finite positive upper bound of " + p.path;
      return L;
    }
    double x1 = 0;
    if (L.inverse) {
      x1 = 1.0 / p.hi;  // the stiffest bound: the smallest effect within the bounds
    } else if (p.log_scale && L.m0 > 0) {
      const double up = L.m0 * std::pow(p.hi / p.lo, st.probe_fraction);
      x1 = (up <= p.hi ? up : L.m0 * std::pow(p.hi / p.lo, -st.probe_fraction)) - L.m0;
    } else {
      const double h = st.probe_fraction * (p.hi - p.lo);
      x1 = (L.m0 + h <= p.hi || L.m0 - h < p.lo) ? h : -h;
    }
    const auto to_m = [&](double x) { return L.inverse ? 1.0 / x : L.m0 + x; };
    const auto derivative = [&](double x, std::vector<double>* j) {
      j->clear();
      ++L.probes;
      return scaled_diffs(ev, candidate_sets(base_sets, c, to_m(x)), base_sets, x, blocks, j);
    };
    std::vector<double> j;
    if (!derivative(x1, &j)) {
      x1 *= 0.25;  // a failed run (a nose dive) at the probe: once more, closer to the baseline
      if (!derivative(x1, &j)) {
        L.reason = "the runs at the probe " + std::to_string(to_m(x1)) + " " + p.unit + " failed (a metric missing)";
        return L;
      }
    }
    L.sign = x1 > 0 ? 1.0 : -1.0;
    double s = information(j, u);
    double jj = 0;
    for (double v : j) jj += v * v;
    if (jj * x1 * x1 < 1e-12) {
      L.reason = "no sensitivity: no observation changes at the probe " + std::to_string(to_m(x1)) + " " + p.unit;
      return L;
    }
    if (s <= 1e-9 * jj) {
      L.reason = "no sensitivity left once the uncertain parameters are refitted (they absorb its effect)";
      return L;
    }
    L.probe_x = x1;
    L.j = j;
    L.information = s;
    L.need = need;
    L.x = std::sqrt(need / s);
    const double m_pred = to_m(L.sign * L.x);
    const bool inside = m_pred >= p.lo && m_pred <= p.hi;
    const double room = L.sign > 0 ? L.m0 - p.lo : p.hi - L.m0;  // the other direction's (finite baseline)
    if (!inside && !L.inverse && room > 0) {
      // Beyond the bounds this way: the second probe goes the other way (as far as the predicted
      // limit or the bound), and is kept if it predicts a smaller limit there.
      const double x2 = -L.sign * std::min(L.x, room);
      std::vector<double> j2;
      if (derivative(x2, &j2)) {
        const double s2 = information(j2, u);
        if (s2 > 1e-9 * jj && std::sqrt(need / s2) < L.x) {
          L.sign = -L.sign;
          L.probe_x = x2;
          L.j = j2;
          L.information = s2;
          L.x = std::sqrt(need / s2);
        }
      }
    } else if (inside && (L.x > 1.5 * std::abs(x1) || L.x < std::abs(x1) / 1.5)) {
      std::vector<double> j2;
      if (derivative(L.sign * L.x, &j2)) {
        const double s2 = information(j2, u);
        if (s2 > 1e-9 * jj) {
          L.probe_x = L.sign * L.x;
          L.j = j2;
          L.information = s2;
          L.x = std::sqrt(need / s2);
        }
      }
    }
    L.computed = true;
  } catch (const TimeUp&) {
    L = Limit{};
    L.time_up = true;
    L.reason = "not computed: the time limit was reached";
  }
  return L;
}

nlohmann::ordered_json limit_json(const Limit& L, const Candidate& c) {
  if (!L.computed) return nullptr;
  const FitParam& p = c.params[0];
  nlohmann::ordered_json j;
  j["param"] = p.path;
  j["value"] = L.value();
  j["unit"] = p.unit;
  j["method"] = "linearized";
  j["probe"] = L.probe_value();
  j["baseline_value"] = L.inverse ? nlohmann::ordered_json("infinity") : nlohmann::ordered_json(L.m0);
  j["delta"] = L.inverse ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(L.sign * L.x);
  j["within_bounds"] = L.value() >= p.lo && L.value() <= p.hi;
  j["probes"] = L.probes;
  j["required_delta_chi2"] = L.need;
  j["pick_var"] = L.pick_var;
  return j;
}

// A paired difference in the report: difference, the rule's se and its two parts (the measurement
// noise's, the fold picks'), the sample se and the rule's ratio difference / se (null when se is 0).
nlohmann::ordered_json paired_json(const PairedDifference& p) {
  return {{"difference", p.difference},
          {"se", p.se},
          {"measurement_se", p.measurement_se},
          {"pick_se", p.pick_se},
          {"ratio", p.se > 0 ? nlohmann::ordered_json(p.difference / p.se) : nlohmann::ordered_json(nullptr)},
          {"sample_se", p.sample_se}};
}

// The paired held-out rule's margin (holdout_gain below): a paired difference must exceed
// holdout_sd standard errors and min_difference (the floor, holdout_floor). The one formula, also
// quoted in the profile skip text.
double holdout_margin(const PairedDifference& p, double holdout_sd, double min_difference) {
  return std::max(holdout_sd * p.se, min_difference);
}

}  // namespace

double holdout_floor(std::size_t n_folds) { return 2.0 * static_cast<double>(n_folds) * kFoldSweepTol; }

double holdout_need(double holdout_sd, double pick_var) {
  if (!(holdout_sd >= 0) || !std::isfinite(holdout_sd) || !(pick_var >= 0) || !std::isfinite(pick_var))
    throw std::invalid_argument("holdout_need: holdout_sd and the pick variance must be finite and >= 0");
  const double h2 = holdout_sd * holdout_sd;
  return 2.0 * h2 + std::sqrt(4.0 * h2 * h2 + h2 * pick_var);
}

bool holdout_gain(const PairedDifference& p, double holdout_sd, double min_difference) {
  return p.difference > holdout_margin(p, holdout_sd, min_difference);
}

PickVariance pick_variance(const std::vector<double>& train_costs, const std::vector<double>& holdout_costs) {
  if (train_costs.empty() || train_costs.size() != holdout_costs.size())
    throw std::invalid_argument("pick_variance: " + std::to_string(train_costs.size()) + " training and " +
                                std::to_string(holdout_costs.size()) +
                                " held-out costs (expected the same number, at least 1)");
  for (std::size_t j = 0; j < train_costs.size(); ++j)
    if (!std::isfinite(train_costs[j]) || !std::isfinite(holdout_costs[j]))
      throw std::invalid_argument("pick_variance: a cost is not finite");
  const double c_min = *std::min_element(train_costs.begin(), train_costs.end());
  std::vector<double> w;
  double sw = 0, sw2 = 0, mean = 0;
  for (std::size_t j = 0; j < train_costs.size(); ++j) {
    w.push_back(std::exp(-0.5 * (train_costs[j] - c_min)));
    sw += w.back();
    sw2 += w.back() * w.back();
    mean += w.back() * holdout_costs[j];
  }
  mean /= sw;
  PickVariance pv;
  for (std::size_t j = 0; j < w.size(); ++j)
    pv.variance += w[j] * (holdout_costs[j] - mean) * (holdout_costs[j] - mean);
  pv.variance /= sw;
  pv.effective_points = sw * sw / sw2;
  return pv;
}

PairedDifference paired_difference(const std::vector<double>& za, const std::vector<double>& zb, double pick_var_a,
                                   double pick_var_b) {
  if (za.size() != zb.size() || za.size() < 2)
    throw std::invalid_argument("paired_difference: " + std::to_string(za.size()) + " and " +
                                std::to_string(zb.size()) + " z-scores (expected the same number, at least 2)");
  if (!(pick_var_a >= 0) || !(pick_var_b >= 0) || !std::isfinite(pick_var_a) || !std::isfinite(pick_var_b))
    throw std::invalid_argument("paired_difference: a pick variance is negative or not finite");
  const double n = static_cast<double>(za.size());
  PairedDifference p;
  double dz2 = 0;
  for (std::size_t i = 0; i < za.size(); ++i) {
    p.difference += za[i] * za[i] - zb[i] * zb[i];
    dz2 += (za[i] - zb[i]) * (za[i] - zb[i]);
  }
  p.measurement_se = 2.0 * std::sqrt(dz2);
  p.pick_se = std::sqrt(pick_var_a + pick_var_b);
  p.se = std::sqrt(p.measurement_se * p.measurement_se + p.pick_se * p.pick_se);
  const double mean = p.difference / n;
  double ss = 0;
  for (std::size_t i = 0; i < za.size(); ++i) {
    const double d = za[i] * za[i] - zb[i] * zb[i] - mean;
    ss += d * d;
  }
  p.sample_se = std::sqrt(n * ss / (n - 1));
  return p;
}

nlohmann::ordered_json explain(const MeasuredData& data, const std::vector<Candidate>& candidates,
                               const ExplainSettings& st, const SummaryFn& run, const ExplainProgress& progress) {
  const std::size_t n_exp = data.experiments.size();
  if (n_exp < 2)
    throw InputError(data.name, "experiments", "explain needs at least two experiments (one is held out at a time)");
  if (!(st.max_time_s >= 0) || !std::isfinite(st.max_time_s))
    throw InputError("max_time_s", std::to_string(st.max_time_s),
                     "expected a finite number of seconds >= 0 (0 = no limit)");
  if (st.starts < 1) throw InputError("starts", std::to_string(st.starts), "expected at least 1 start per fit");
  std::size_t n_obs = 0;
  for (const Experiment& e : data.experiments) n_obs += e.observations.size();
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  Evaluator ev(data, run, st.max_time_s, st.jobs, st.journaled, st.on_run);
  // parallel_for whose workers hold the evaluator's worker slots (the calling thread gives its own
  // back while it waits), so that a cost evaluation can use a slot a finished worker left free.
  const auto parallel = [&](std::size_t count, const std::function<void(std::size_t)>& body) {
    ev.release_slot();
    try {
      doe::parallel_for(count, std::max(1, st.jobs), [&](std::size_t i) {
        Evaluator::Slot slot(ev);
        body(i);
      });
    } catch (...) {
      ev.take_slot();
      throw;
    }
    ev.take_slot();
  };
  const Folds folds = make_folds(n_exp, st.folds);
  nlohmann::ordered_json report;
  const auto all = all_indices(n_exp);
  // The counts every report ends with (wall time, time limit, runs).
  auto finish = [&](const std::vector<std::string>& unfinished) {
    report["runs"] = ev.runs();
    // Of them, read back from the run journal and simulated by this invocation (docs/explain.md
    // "Journal and resume"); `runs` and everything else is the same for a fresh and a resumed run.
    report["runs_journaled"] = ev.journaled_runs();
    report["runs_simulated"] = ev.runs() - ev.journaled_runs();
    // Where the runs went (docs/explain.md "Speed"): simulations by phase, and the seconds spent in
    // them summed over threads (those differ from run to run; the counts do not).
    nlohmann::ordered_json by_phase = nlohmann::ordered_json::object(), seconds = nlohmann::ordered_json::object();
    for (const auto& [phase, rs] : ev.runs_by_phase()) {
      by_phase[phase] = rs.first;
      seconds[phase] = rs.second;
    }
    report["runs_by_phase"] = by_phase;
    // The runs a memo keyed by the sets' order would have made: the points asked for in another
    // order are the difference (docs/explain.md "Speed").
    report["runs_if_memo_by_order"] = ev.ordered_points();
    report["run_seconds_by_phase"] = seconds;
    const auto [refused, first_reason] = ev.refusals();
    report["refused_runs"] = refused;  // points the model refused: failed evaluations (cost kMissingZ)
    report["first_refusal"] = refused ? nlohmann::ordered_json(first_reason) : nlohmann::ordered_json(nullptr);
    report["complete"] = unfinished.empty();
    report["time_limit_s"] =
        st.max_time_s > 0 ? nlohmann::ordered_json(st.max_time_s) : nlohmann::ordered_json(nullptr);
    report["time_limit_reached"] = ev.time_limit_reached();
    report["incomplete_candidates"] = unfinished;
    report["elapsed_s"] = ev.elapsed_s();
  };
  auto time_note = [&](const std::string& what) {
    say("time limit of " + std::to_string(st.max_time_s) + " s reached " + what);
  };

  // 1. What the design as given gets wrong. 2. The baseline: the design with its uncertain
  // parameters calibrated.
  double raw_cost = std::numeric_limits<double>::quiet_NaN();
  Model base;
  base.params = st.uncertain;
  std::vector<double> u_base0;
  for (const FitParam& p : st.uncertain) u_base0.push_back(to_unit(std::isfinite(p.start) ? p.start : NAN, p));
  Assessment baseline;
  bool baseline_done = false;
  try {
    {
      PhaseScope phase("design as given");
      raw_cost = ev.cost({}, all);
    }
    say("design as given: cost " + std::to_string(raw_cost) + " over " + std::to_string(n_obs) + " observations in " +
        std::to_string(n_exp) + " experiments");
    baseline = assess(ev, base, u_base0, /*scan=*/false, 0, st, folds, n_exp, n_obs, {}, "baseline");
    baseline_done = true;
  } catch (const TimeUp&) {
  }
  if (!baseline_done) {
    time_note("before the baseline was calibrated: no candidate fitted, no cause claimed");
    nlohmann::ordered_json b;
    b["cost_as_given"] = std::isfinite(raw_cost) ? nlohmann::ordered_json(raw_cost) : nlohmann::ordered_json(nullptr);
    b["observations"] = n_obs;
    b["experiments"] = n_exp;
    b["parameters"] = st.uncertain.size();
    report["baseline"] = b;
    report["candidates"] = nlohmann::ordered_json::array();
    report["nuisance_shifts"] = nlohmann::ordered_json::array();
    report["cause"] = "incomplete";
    report["provisional_cause"] = nullptr;
    report["ambiguous"] = nlohmann::ordered_json::array();
    report["extended_sets"] = nlohmann::ordered_json::object();
    report["gain"] = nullptr;
    report["detection_limits"] = {{"complete", false}, {"reason", "not computed: the time limit was reached"}};
    std::vector<std::string> unfinished;
    for (const Candidate& c : candidates) unfinished.push_back(c.id);
    for (const FitParam& p : st.nuisance_shifts) unfinished.push_back("shift:" + p.path);
    finish(unfinished);
    return report;
  }
  const Sets base_sets = base.sets(baseline.full.u);
  say("baseline (" + std::to_string(st.uncertain.size()) + " uncertain parameters calibrated): cost " +
      std::to_string(baseline.full.cost) + ", held-out " + std::to_string(baseline.holdout) + ", BIC " +
      std::to_string(baseline.bic));

  // 3. Each candidate, and each nuisance shift (docs/explain.md "Nuisance shifts": one more
  // design parameter refitted, no missing physics), with the uncertain parameters, from several
  // starts.
  const std::size_t nc = candidates.size();
  std::vector<Candidate> fits = candidates;
  for (const FitParam& p : st.nuisance_shifts) {
    Candidate s;
    s.id = "shift:" + p.path;
    s.description = "no missing physics: " + p.path + " off its design value (a nuisance shift)";
    s.params.push_back(p);
    s.baseline_value = std::isfinite(p.start) ? p.start : NAN;
    fits.push_back(s);
  }
  std::vector<double> design_u;  // the uncertain parameters before the calibration (unit box)
  for (const FitParam& p : st.uncertain) design_u.push_back(to_unit(std::isfinite(p.start) ? p.start : NAN, p));
  const long runs_before_fits = ev.runs();
  std::vector<Assessment> results(fits.size());
  std::vector<std::exception_ptr> errors(fits.size());
  std::vector<char> unfinished(fits.size(), 0);
  std::mutex say_mu;
  auto fit_candidate = [&](std::size_t i) {
    results[i].id = fits[i].id;
    results[i].description = fits[i].description;
    try {
      const Candidate& c = fits[i];
      Model m;
      m.fixed = c.fixed;
      m.params = c.params;
      m.coupled = c.coupled;
      std::vector<double> u0;
      for (const FitParam& p : c.params) u0.push_back(to_unit(std::isfinite(p.start) ? p.start : NAN, p));
      for (std::size_t k = 0; k < st.uncertain.size(); ++k) {
        m.params.push_back(st.uncertain[k]);
        u0.push_back(baseline.full.u[k]);
      }
      results[i] = assess(ev, m, u0, /*scan=*/true, c.params.size(), st, folds, n_exp, n_obs, design_u, c.id);
      results[i].id = c.id;
      results[i].description = c.description;
      std::lock_guard<std::mutex> lock(say_mu);
      say((i < nc ? "candidate " : "nuisance ") + c.id + ": cost " + std::to_string(results[i].full.cost) +
          ", held-out " + std::to_string(results[i].holdout) + ", BIC " + std::to_string(results[i].bic) + " (" +
          std::to_string(results[i].starts.size()) +
          " starts, best: " + results[i].starts[results[i].best_start].label + "; " + std::to_string(ev.runs()) +
          " runs, " + std::to_string(static_cast<int>(ev.elapsed_s())) + " s so far)");
    } catch (const TimeUp&) {
      unfinished[i] = 1;  // the wall-clock limit stopped its fit: reported, never ranked
    } catch (...) {
      // No exception leaves a worker thread (that is std::terminate): kept per candidate and
      // the first (in candidate order) rethrown after every fit is done.
      errors[i] = std::current_exception();
    }
  };
  parallel(fits.size(), fit_candidate);
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  const long fit_runs = ev.runs() - runs_before_fits;
  say("fits of " + std::to_string(nc) + " candidates and " + std::to_string(fits.size() - nc) +
      " nuisance shifts: " + std::to_string(fit_runs) + " runs, " + std::to_string(ev.runs()) + " in all, " +
      std::to_string(static_cast<int>(ev.elapsed_s())) + " s");

  // 4. The cause.
  // The held-out rule (docs/explain.md step 4): a's held-out cost is lower than b's by more than
  // holdout_sd standard errors of their paired difference over the observations' held-out terms,
  // and by more than the fold refits can resolve (holdout_floor).
  const double ho_floor = holdout_floor(folds.train.size());
  const auto holdout_lower = [&](const Assessment& a, const Assessment& b) {
    return holdout_gain(paired(b, a), st.holdout_sd, ho_floor);
  };
  auto beats = [&](const Assessment& a) { return baseline.bic - a.bic >= st.bic_min && holdout_lower(a, baseline); };
  // A fit that beats the baseline can be named (or be a rival) only when its profile over its
  // magnitude, at the naming rule's level bic_min + k ln n, excludes the no-effect value: with the
  // magnitude at no effect and everything else refitted, the cost must be worse by what the BIC
  // rule asks of the candidate against the baseline.
  //
  // Profiled lazily, in BIC order (docs/explain.md "Profiles", an exact cut): the best eligible fit
  // is the lowest-BIC fit that beats the baseline and whose profile excludes no effect, and its
  // rivals are eligible fits within ambiguity_bic of its BIC whose held-out cost it does not beat by
  // the held-out rule; no other fit's profile can change the answer. So each round takes the lowest
  // fit j not yet excluded and profiles, in parallel, j and every fit that could be its rival (by
  // the two rules against j); when j's profile contains no effect, j is excluded and the next round
  // does the same for the next one. The fits left unprofiled are those that can be neither named
  // nor a rival of the best eligible fit: reported with `profile: null` and `profile_skipped`.
  // A profile stopped by the time limit leaves its fit unfinished (it is never ranked) and stops
  // the rounds there: a later round would only time out too, or (on memoized points) settle on a
  // fit that the unfinished one might have beaten. When that round's j is eligible, every fit that
  // could be its rival was tried, and the fits beyond are settled (skipped) as usual; otherwise
  // every fit not yet profiled is unfinished. No cause is claimed either way (`incomplete`).
  const long runs_before_profiles = ev.runs();
  std::vector<Profile> profiles(fits.size());
  std::vector<char> profiled(fits.size(), 0);
  std::vector<std::size_t> ranked;  // the finished fits that beat the baseline, by BIC (ties: fit order)
  for (std::size_t i = 0; i < results.size(); ++i)
    if (!unfinished[i] && beats(results[i])) ranked.push_back(i);
  std::stable_sort(ranked.begin(), ranked.end(),
                   [&](std::size_t a, std::size_t b) { return results[a].bic < results[b].bic; });
  const auto excluded = [&](std::size_t i) {
    return unfinished[i] || (profiled[i] && profiles[i].computed && profiles[i].contains_null);
  };
  // Whether r could be a rival of j (the rivals' rule below, without r's own profile).
  const auto could_rival = [&](std::size_t r, std::size_t j) {
    return results[r].bic - results[j].bic < st.ambiguity_bic && !holdout_lower(results[j], results[r]);
  };
  const auto profile_fits = [&](const std::vector<std::size_t>& todo) {
    parallel(todo.size(), [&](std::size_t t) {
      const std::size_t i = todo[t];
      // One phase for all profiles: two profiles can share a point (a stiffness's no-effect point is
      // the baseline model), and which of them runs it depends on the threads' timing.
      PhaseScope phase("profiles");
      try {
        const double k = static_cast<double>(fits[i].params.size());
        profiles[i] = profile(ev, results[i], fits[i], fits[i].params.size(), st, n_exp,
                              st.bic_min + k * std::log(static_cast<double>(n_obs)), baseline.full.cost);
        profiled[i] = 1;
      } catch (const TimeUp&) {
        unfinished[i] = 1;  // its profile not finished: it cannot be named
      }
    });
  };
  // Whether a fit's own fit was stopped by the time limit: one could have been the best eligible
  // fit (its BIC is not known), so a fit skipped by the held-out rule could have been its rival.
  const bool fits_unfinished = std::find(unfinished.begin(), unfinished.end(), 1) != unfinished.end();
  std::size_t settled = ranked.size();  // the best eligible fit's place in `ranked` (none: ranked.size())
  long not_reached = 0;                 // fits left unsettled (unfinished) by a round the limit stopped
  if (st.profile_every_fit) {
    profile_fits(ranked);
  } else {
    for (std::size_t p = 0; p < ranked.size();) {
      if (excluded(ranked[p])) {
        ++p;
        continue;
      }
      const std::size_t j = ranked[p];
      std::vector<std::size_t> todo;
      if (!profiled[j]) todo.push_back(j);
      for (std::size_t q = p + 1; q < ranked.size(); ++q)
        if (!profiled[ranked[q]] && !unfinished[ranked[q]] && could_rival(ranked[q], j)) todo.push_back(ranked[q]);
      if (todo.empty()) {  // j eligible and every fit that could be its rival profiled
        settled = p;
        break;
      }
      profile_fits(todo);
      if (std::none_of(todo.begin(), todo.end(), [&](std::size_t i) { return unfinished[i] != 0; })) continue;
      if (profiled[j] && !excluded(j)) {
        settled = p;  // j eligible, and every fit that could be its rival was tried
      } else {
        for (std::size_t q = p + 1; q < ranked.size(); ++q)
          if (!profiled[ranked[q]] && !unfinished[ranked[q]]) {
            unfinished[ranked[q]] = 1;
            ++not_reached;
          }
      }
      break;
    }
  }
  std::vector<std::string> profile_skipped(fits.size());
  if (settled < ranked.size()) {
    const std::size_t j = ranked[settled];
    const auto num = [](double v) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.6g", v);
      return std::string(buf);
    };
    for (std::size_t q = settled + 1; q < ranked.size(); ++q) {
      const std::size_t r = ranked[q];
      if (profiled[r] || unfinished[r]) continue;
      // With a fit not finished, j is the best eligible of the finished fits only. A fit at least
      // ambiguity_bic above j is still neither named nor a rival (the best eligible fit, finished or
      // not, is no higher than j); one skipped by the held-out rule is not j's rival, but it could
      // be the rival of a lower fit not finished.
      const std::string best = fits_unfinished ? "the best eligible finished fit's " : "the best eligible fit's ";
      profile_skipped[r] =
          results[r].bic - results[j].bic >= st.ambiguity_bic
              ? "bic " + num(results[r].bic) + " above " + best + num(results[j].bic) + " by at least ambiguity_bic " +
                    num(st.ambiguity_bic) + " (" + results[j].id + "): cannot be named or a rival" +
                    (fits_unfinished ? ", whatever the fits not finished would give" : "")
              : "held-out cost " + num(results[r].holdout) + " above " + best + num(results[j].holdout) +
                    " by more than max(holdout_sd paired standard errors, the floor) " +
                    num(holdout_margin(paired(results[r], results[j]), st.holdout_sd, ho_floor)) + " (" +
                    results[j].id + "): " +
                    (fits_unfinished ? "cannot be named or be " + results[j].id +
                                           "'s rival; it could be the rival of a fit not finished"
                                     : std::string("cannot be named or a rival"));
    }
  }
  const long profile_runs = ev.runs() - runs_before_profiles;
  long n_profiled = 0, n_skipped = 0;
  for (std::size_t i = 0; i < fits.size(); ++i) {
    n_profiled += profiled[i];
    n_skipped += !profile_skipped[i].empty();
  }
  if (not_reached > 0)
    time_note("in the profiles: the rounds stopped, " + std::to_string(not_reached) + " fits not profiled");
  say("profiles: " + std::to_string(n_profiled) + " fits profiled, " + std::to_string(n_skipped) + " skipped" +
      (fits_unfinished ? " (by the finished fits' best eligible one)" : " (they can be neither named nor a rival)") +
      ", " + std::to_string(profile_runs) + " runs, " + std::to_string(static_cast<int>(ev.elapsed_s())) + " s");
  // A skipped fit is not ranked: it can be neither the best eligible fit nor its rival.
  auto eligible = [&](std::size_t i) {
    return beats(results[i]) && profile_skipped[i].empty() &&
           !(profiled[i] && profiles[i].computed && profiles[i].contains_null);
  };
  std::vector<std::size_t> order;
  std::vector<std::string> unfinished_ids;
  for (std::size_t i = 0; i < results.size(); ++i) {
    if (unfinished[i])
      unfinished_ids.push_back(results[i].id);
    else if (eligible(i))
      order.push_back(i);
  }
  if (!unfinished_ids.empty())
    time_note("with " + std::to_string(unfinished_ids.size()) + " of " + std::to_string(results.size()) +
              " fits not finished: no cause claimed");
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return results[a].bic < results[b].bic; });
  std::string cause = "none";
  std::vector<std::size_t> rivals;
  if (!order.empty()) {
    const Assessment& best = results[order[0]];
    rivals.push_back(order[0]);
    for (std::size_t k = 1; k < order.size(); ++k) {
      const Assessment& r = results[order[k]];
      if (r.bic - best.bic < st.ambiguity_bic && !holdout_lower(best, r)) rivals.push_back(order[k]);
    }
    bool any_candidate = false;
    for (std::size_t i : rivals) any_candidate = any_candidate || i < nc;
    // Only nuisance shifts explain the data: no missing physics is needed (`nuisance_shift` says
    // which). A shift among candidates that fit alike: ambiguous, the shift listed.
    cause = !any_candidate ? "none" : rivals.size() == 1 ? best.id : "ambiguous";
  }
  const bool shift_explains = cause == "none" && !rivals.empty();
  const std::size_t shift_best = shift_explains ? rivals[0] : 0;
  if (shift_explains) rivals.clear();
  // A candidate not fitted could have beaten the one named: no cause is claimed, the finished
  // ones' verdict is reported as provisional.
  const std::string provisional = cause;
  if (!unfinished_ids.empty()) {
    cause = "incomplete";
    rivals.clear();
  }

  // Detection limits of every candidate, by the rule of `beats` (docs/explain.md "Detection
  // limits"); then, for each candidate neither named nor ambiguous, the proposal that would lower
  // its limit most. Under the wall-clock limit like the fits: a limit not computed says so.
  std::vector<Sets> proposals = st.proposals;
  if (proposals.empty())
    for (const Experiment& e : data.experiments) proposals.push_back(e.conditions);
  std::map<std::string, std::vector<double>> sigmas;  // observable -> the data's sigmas of it
  for (const Experiment& e : data.experiments)
    for (const Observation& o : e.observations) sigmas[o.name].push_back(o.sigma);
  std::vector<Block> blocks;
  for (const Experiment& e : data.experiments) {
    Block blk;
    blk.conditions = e.conditions;
    for (const Observation& o : e.observations) blk.rows.emplace_back(o.name, o.sigma);
    blocks.push_back(blk);
  }
  Block proposal_rows;  // a proposed experiment observes everything the data does, at its typical sigma
  for (const auto& [name, sg] : sigmas) proposal_rows.rows.emplace_back(name, median(sg));
  // The chi-square drop G a candidate with k parameters needs over n observations: the BIC margin
  // with its penalty, and the held-out rule's. For the truth in a linear model the candidate's terms
  // are z_i^2 and the baseline's (z_i + delta_i)^2 (z_i unit noise, sum delta_i^2 = G), so the paired
  // difference d_i = 2 z_i delta_i + delta_i^2 has sum G and standard error 2 sqrt(G); D > holdout_sd
  // SE then reads G > 4 holdout_sd^2, whatever n, and G > the floor (docs/explain.md "Detection
  // limits"), when the predictions are taken as fixed. With the fold picks' noise the rule's SE is
  // sqrt(4G + V), V = va + vb the two models' pick variances (fold_pick_variance), and D > holdout_sd
  // SE at D = G reads G > holdout_need(holdout_sd, V). V is not a property of the experiments but of
  // a fit's rough cost: the plug-in is the baseline's own pick variance plus the candidate's fit's (a
  // fit not finished: the baseline's twice), measured on these data, where the limit's hypothetical
  // data would have the candidate at its limit instead (docs/explain.md "Detection limits").
  const auto pick_var_of = [&](std::size_t i) {
    return baseline.holdout_pick_var + (unfinished[i] ? baseline.holdout_pick_var : results[i].holdout_pick_var);
  };
  const auto required = [&](std::size_t n, std::size_t k, double pick_var) {
    const double dn = static_cast<double>(n);
    return std::max(
        {st.bic_min + static_cast<double>(k) * std::log(dn), holdout_need(st.holdout_sd, pick_var), ho_floor});
  };
  const long runs_before_limits = ev.runs();
  const double t_limits = ev.elapsed_s();
  std::vector<Limit> limits(candidates.size());
  std::vector<std::vector<double>> u_data;
  bool columns_done = false;
  try {
    PhaseScope phase("detection_limits");
    u_data = uncertain_columns(ev, st, base_sets, blocks);
    columns_done = true;
  } catch (const TimeUp&) {
  }
  if (columns_done) {
    parallel(candidates.size(), [&](std::size_t i) {
      PhaseScope phase("detection_limits");
      const double v = pick_var_of(i);
      limits[i] = detection_limit(ev, candidates[i], st, base_sets, blocks, u_data,
                                  required(n_obs, candidates[i].params.size(), v));
      limits[i].pick_var = v;
    });
  } else {
    for (Limit& L : limits) {
      L.time_up = true;
      L.reason = "not computed: the time limit was reached";
    }
  }
  const long limit_runs = ev.runs() - runs_before_limits;
  std::vector<char> detected(candidates.size(), 0);
  for (std::size_t i : rivals)
    if (i < nc) detected[i] = 1;
  struct Next {
    bool ranked = false, cut = false;
    std::size_t best = 0, count = 0;
    double x = 0;
  };
  std::vector<Next> next(candidates.size());
  parallel(candidates.size(), [&](std::size_t i) {
    const Limit& L = limits[i];
    if (!L.computed || detected[i]) return;
    PhaseScope phase("next_experiments");
    Next& nx = next[i];
    const Sets probe = candidate_sets(base_sets, candidates[i], L.probe_value());
    for (std::size_t q = 0; q < proposals.size(); ++q) {
      try {
        Block pb = proposal_rows;
        pb.conditions = proposals[q];
        std::vector<double> j = L.j;
        if (!scaled_diffs(ev, probe, base_sets, L.probe_x, {pb}, &j)) continue;
        const auto up = uncertain_columns(ev, st, base_sets, {pb});
        if (up.size() != u_data.size()) continue;  // an uncertain parameter's run failed there
        const double s_new = information(j, stack(u_data, up));
        if (!(s_new > 0)) continue;
        const double x =
            std::sqrt(required(n_obs + pb.rows.size(), candidates[i].params.size(), pick_var_of(i)) / s_new);
        ++nx.count;
        if (!nx.ranked || x < nx.x) {
          nx.ranked = true;
          nx.best = q;
          nx.x = x;
        }
      } catch (const TimeUp&) {
        nx.cut = true;  // the proposals ranked so far stand; the rest are not run
        break;
      }
    }
  });
  const long proposal_runs = ev.runs() - runs_before_limits - limit_runs;
  bool limits_complete = true;
  for (const Limit& L : limits) limits_complete = limits_complete && !L.time_up;
  for (const Next& nx : next) limits_complete = limits_complete && !nx.cut;
  say("detection limits: " + std::to_string(limit_runs) + " runs, next experiments: " + std::to_string(proposal_runs) +
      " runs, " + std::to_string(ev.elapsed_s() - t_limits) + " s" +
      (limits_complete ? "" : " (time limit reached: not all computed)"));

  // Report. Its residual tables are of points the fits simulated (memoized): lift the limit so
  // that a table is never cut short.
  ev.lift_time_limit();
  PhaseScope report_phase("report");
  nlohmann::ordered_json b;
  b["cost"] = baseline.full.cost;
  b["cost_as_given"] = raw_cost;
  b["observations"] = n_obs;
  b["experiments"] = n_exp;
  b["calibrated"] = base.values(baseline.full.u);
  b["holdout_cost"] = baseline.holdout;
  b["fold_holdout_costs"] = baseline.fold_costs;
  b["fold_refits"] = fold_refits_json(baseline.fold_refits);
  b["holdout_z"] = baseline.holdout_z;
  b["holdout_pick_var"] = baseline.holdout_pick_var;
  b["bic"] = baseline.bic;
  b["parameters"] = st.uncertain.size();
  b["evaluations"] = baseline.evaluations;
  b["starts"] = starts_json(baseline);
  b["residuals_as_given"] = residual_table(ev, data, {});
  b["residuals"] = residual_table(ev, data, base_sets);
  report["baseline"] = b;
  // The order of every model's holdout_z: [experiment id, observable] per observation.
  nlohmann::ordered_json order_obs = nlohmann::ordered_json::array();
  for (const Experiment& e : data.experiments)
    for (const Observation& o : e.observations) order_obs.push_back({e.id, o.name});
  report["holdout_observations"] = order_obs;
  report["candidates"] = nlohmann::ordered_json::array();
  report["nuisance_shifts"] = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < results.size(); ++i) {
    const Assessment& a = results[i];
    const bool shift = i >= nc;
    nlohmann::ordered_json c;
    c["id"] = a.id;
    c["description"] = a.description;
    c["complete"] = !unfinished[i];
    if (!shift) {
      c["detection_limit"] = limit_json(limits[i], candidates[i]);
      if (!limits[i].computed) c["detection_limit_reason"] = limits[i].reason;
    }
    if (std::find(rivals.begin(), rivals.end(), i) != rivals.end()) {
      if (cause == "ambiguous") c["next_experiment"] = "separating_experiment";  // one ranking, below
    } else if (shift) {
    } else if (limits[i].computed) {
      const Next& nx = next[i];
      if (nx.ranked) {
        nlohmann::ordered_json ne, cond = nlohmann::ordered_json::object();
        for (const auto& [path, v] : proposals[nx.best]) cond[path] = v;
        Limit after = limits[i];
        after.x = nx.x;
        ne["conditions"] = cond;
        ne["detection_limit"] = after.value();
        ne["unit"] = candidates[i].params[0].unit;
        ne["limit_ratio"] = nx.x / limits[i].x;  // new limit / current one (< 1: the experiment helps)
        ne["proposals_ranked"] = nx.count;
        if (nx.cut) ne["proposals_ranked_before_time_limit"] = true;
        c["next_experiment"] = ne;
      } else {
        c["next_experiment"] = nullptr;
        c["next_experiment_reason"] = nx.cut ? "not computed: the time limit was reached"
                                             : "no proposal could be run (failed runs at every proposal)";
      }
    }
    auto& list = report[shift ? "nuisance_shifts" : "candidates"];
    if (unfinished[i]) {
      list.push_back(c);
      continue;
    }
    c["params"] = a.model.values(a.full.u);
    c["train_cost"] = a.full.cost;
    c["holdout_cost"] = a.holdout;
    c["fold_holdout_costs"] = a.fold_costs;
    c["fold_refits"] = fold_refits_json(a.fold_refits);
    c["bic"] = a.bic;
    c["delta_bic"] = baseline.bic - a.bic;
    c["holdout_gain"] = baseline.holdout - a.holdout;
    c["holdout_z"] = a.holdout_z;
    c["holdout_pick_var"] = a.holdout_pick_var;
    c["holdout_paired_baseline"] = paired_json(paired(baseline, a));
    if (!order.empty() && i != order[0]) {  // against the best eligible fit (the rivals' rule): this one minus it
      nlohmann::ordered_json pb{{"best", results[order[0]].id}};
      pb.update(paired_json(paired(a, results[order[0]])));
      c["holdout_paired_best"] = pb;
    }
    c["beats_baseline"] = beats(a);
    c["evaluations"] = a.evaluations;
    c["starts"] = starts_json(a);
    if (profiled[i]) {
      c["profile"] = profile_json(profiles[i], fits[i]);
      c["named_eligible"] = eligible(i);
    } else if (!profile_skipped[i].empty()) {
      c["profile"] = nullptr;  // beats the baseline, but no profile could change the answer
      c["profile_skipped"] = profile_skipped[i];
      c["named_eligible"] = nullptr;  // not known without its profile
    } else {
      c["profile"] = nullptr;  // profiled only when it beats the baseline
      c["named_eligible"] = false;
    }
    list.push_back(c);
  }
  report["cause"] = cause;
  // null when no candidate finished, or when the profiles' rounds stopped with fits that beat the
  // baseline left unprofiled: the finished fits' verdict would then leave out fits whose fits did
  // finish (the best among them, say), and "none" would misread as no missing physics.
  if (!unfinished_ids.empty())
    report["provisional_cause"] = unfinished_ids.size() < results.size() && not_reached == 0
                                      ? nlohmann::ordered_json(provisional)
                                      : nlohmann::ordered_json(nullptr);
  if (shift_explains) {
    const Assessment& sa = results[shift_best];
    report["nuisance_shift"] = {{"id", sa.id},
                                {"params", sa.model.values(sa.full.u)},
                                {"delta_bic", baseline.bic - sa.bic},
                                {"holdout_gain", baseline.holdout - sa.holdout}};
  } else {
    report["nuisance_shift"] = nullptr;
  }
  report["multi_start"] = {{"starts", st.starts},
                           {"fit_runs", fit_runs},
                           {"profile_runs", profile_runs},
                           {"profiled", n_profiled},
                           {"profiles_skipped", n_skipped},
                           {"profile_every_fit", st.profile_every_fit},
                           {"profile_fractions", kProfileFractions}};
  report["criteria"] = {
      {"bic_min", st.bic_min},
      {"holdout_rule",
       "paired: D > max(holdout_sd SE, floor), SE = sqrt(4 sum (za_i - zb_i)^2 + va + vb), va, vb the models' "
       "fold picks' held-out cost variances, floor = 2 folds kFoldSweepTol (0.1)"},
      {"holdout_sd", st.holdout_sd},
      {"holdout_floor", ho_floor},
      {"ambiguity_bic", st.ambiguity_bic},
      {"profile_level", "bic_min + k ln n"},
      {"folds", folds.train.size()}};
  report["detection_limits"] = {{"method", "linearized"},
                                {"required_delta_chi2",
                                 "max(bic_min + k ln n, 2 holdout_sd^2 + sqrt(4 holdout_sd^4 + holdout_sd^2 V), "
                                 "holdout_floor), V = the baseline's and the candidate's pick variances"},
                                {"uncertain_columns", u_data.size()},
                                {"runs", limit_runs},
                                {"next_experiment_runs", proposal_runs},
                                {"complete", limits_complete}};
  nlohmann::ordered_json ambiguous = nlohmann::ordered_json::array();
  if (cause == "ambiguous") {
    for (std::size_t i : rivals) ambiguous.push_back(results[i].id);
    // Which experiment would separate them: each proposal run on each rival's fitted model; the
    // observable whose predictions differ most (in the data's typical sigma of that observable)
    // for the closest pair.
    double best_sep = -1;
    nlohmann::ordered_json best_prop;
    bool proposals_cut = false;
    for (const Sets& prop : proposals) {
      if (ev.past_time_limit()) {  // the proposals seen so far are ranked; the rest are not run
        proposals_cut = true;
        time_note("while ranking the separating experiments");
        break;
      }
      PhaseScope phase("separating_experiment");
      std::vector<Sets> rival_sets;
      for (std::size_t i : rivals) rival_sets.push_back(results[i].model.sets(results[i].full.u));
      std::vector<std::pair<const Sets*, const Sets*>> points;
      for (const Sets& rs : rival_sets) points.emplace_back(&rs, &prop);
      const std::vector<nlohmann::json> preds = ev.summaries_at(points);
      for (const auto& [name, sg] : sigmas) {
        const double sigma = median(sg);
        double sep = std::numeric_limits<double>::infinity();
        bool ok = true;
        for (std::size_t a = 0; a < preds.size() && ok; ++a)
          for (std::size_t c = a + 1; c < preds.size() && ok; ++c) {
            const auto ia = preds[a].find(name), ic = preds[c].find(name);
            if (ia == preds[a].end() || ic == preds[c].end() || !ia->is_number() || !ic->is_number()) {
              ok = false;
              break;
            }
            sep = std::min(sep, std::abs(ia->get<double>() - ic->get<double>()) / sigma);
          }
        if (ok && sep > best_sep) {
          best_sep = sep;
          nlohmann::ordered_json cond = nlohmann::ordered_json::object();
          for (const auto& [p, v] : prop) cond[p] = v;
          nlohmann::ordered_json pr = nlohmann::ordered_json::object();
          for (std::size_t k = 0; k < rivals.size(); ++k) pr[results[rivals[k]].id] = preds[k][name];
          best_prop = {{"conditions", cond}, {"observable", name}, {"separation_sigmas", sep}, {"predictions", pr}};
        }
      }
    }
    if (!best_prop.empty() && proposals_cut) best_prop["proposals_ranked_before_time_limit"] = true;
    report["separating_experiment"] = best_prop.empty() ? nlohmann::ordered_json(nullptr) : best_prop;
  }
  report["ambiguous"] = ambiguous;

  // 5. The extended design's overrides and 6. the gain.
  const Assessment* chosen =
      cause == "none" || cause == "ambiguous" || cause == "incomplete" ? nullptr : &results[rivals[0]];
  nlohmann::ordered_json ext = nlohmann::ordered_json::object();
  for (const auto& [p, v] : (chosen ? chosen->model.sets(chosen->full.u) : base_sets)) ext[p] = v;
  report["extended_sets"] = ext;
  report["extended_residuals"] = residual_table(ev, data, chosen ? chosen->model.sets(chosen->full.u) : base_sets);
  const double after = chosen ? chosen->holdout : baseline.holdout;
  report["gain"] = {{"holdout_cost_before", baseline.holdout},
                    {"holdout_cost_after", after},
                    {"reduction", baseline.holdout > 0 ? 1.0 - after / baseline.holdout : 0.0},
                    {"train_cost_before", baseline.full.cost},
                    {"train_cost_after", chosen ? chosen->full.cost : baseline.full.cost}};
  finish(unfinished_ids);
  return report;
}

}  // namespace sprawl::identify
