// The explain workflow (identify/explain.h) on an analytic "simulator" whose hidden effects are
// known exactly: it must name the hidden cause and its magnitude, answer `none` when nothing is
// hidden, see through a nuisance parameter error, and answer `ambiguous` (with the separating
// experiment) when two candidates predict the same data.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>

#include "core/error.h"
#include "identify/explain.h"

namespace sprawl::identify {
namespace {

// Observables of the analytic model at condition c (a stride-period-like knob):
//   speed = p (1 + 0.5 c) - 0.2 a c - 0.2 e g(c)   (drag a; its twin e, g(c) = c for c < 3.5, else 3c)
//   bounce = 2 + 0.3 c + 0.1 b c^2 + 0.1 d           (delay b)
//   pitch = 1 + 0.5 d + 0.05 p                        (offset d)
// p is the uncertain design parameter (1 by default); each effect acts only when its
// x.<id>.enabled is true. q is a design parameter (1 by default) that the nuisance-shift tests
// move: speed - 0.2 (q - 1) h(c), h(c) = c for c < 3.5, else 0 (the drag's twin below 3.5).
nlohmann::json analytic(const Sets& sets);
nlohmann::json analytic(const Sets& sets) {
  std::map<std::string, double> v{{"p", 1.0},        {"c", 1.0},      {"x.drag.a", 0}, {"x.delay.b", 0},
                                  {"x.offset.d", 0}, {"x.twin.e", 0}, {"q", 1.0}};
  std::map<std::string, bool> on;
  for (const auto& [path, val] : sets) {
    if (val.is_boolean())
      on[path.substr(0, path.rfind('.'))] = val.get<bool>();
    else
      v[path] = val.get<double>();
  }
  const double c = v["c"], p = v["p"];
  const double a = on["x.drag"] ? v["x.drag.a"] : 0, b = on["x.delay"] ? v["x.delay.b"] : 0;
  const double d = on["x.offset"] ? v["x.offset.d"] : 0, e = on["x.twin"] ? v["x.twin.e"] : 0;
  const double g = c < 3.5 ? c : 3 * c;
  const double h = c < 3.5 ? c : 0.0;
  return {{"speed", p * (1 + 0.5 * c) - 0.2 * a * c - 0.2 * e * g - 0.2 * (v["q"] - 1) * h},
          {"bounce", 2 + 0.3 * c + 0.1 * b * c * c + 0.1 * d},
          {"pitch", 1 + 0.5 * d + 0.05 * p}};
}

Candidate cand(const std::string& id, const std::string& param, double lo, double hi) {
  Candidate c;
  c.id = id;
  c.description = id;
  c.fixed.emplace_back("x." + id + ".enabled", true);
  c.params.push_back({"x." + id + "." + param, "-", lo, hi, false});
  return c;
}

std::vector<Candidate> library(bool with_twin = false) {
  std::vector<Candidate> v{cand("drag", "a", 0, 1), cand("delay", "b", 0, 1), cand("offset", "d", -1, 1)};
  if (with_twin) v.push_back(cand("twin", "e", 0, 1));
  return v;
}

// Measured data from the model with `truth` applied, 1 % relative sigmas and fixed "noise"
// of at most one sigma (deterministic, sign alternating).
MeasuredData measure(const Sets& truth, const SummaryFn& model = analytic,
                     const std::vector<double>& conditions = {1.0, 2.0, 3.0}) {
  MeasuredData m;
  m.name = "analytic";
  const double deviates[] = {0.6, -0.9, 0.3, -0.2, 0.8, -0.5, 0.1, -0.7, 0.4, -0.3, 0.9, -0.6};
  int k = 0;
  for (double c : conditions) {
    Experiment e;
    e.id = "c" + std::to_string(static_cast<int>(c));
    e.conditions.emplace_back("c", c);
    Sets s = truth;
    s.emplace_back("c", c);
    const nlohmann::json out = model(s);
    for (const char* name : {"speed", "bounce", "pitch"}) {
      const double value = out[name].get<double>(), sigma = 0.01 * std::abs(value);
      e.observations.push_back({name, value + deviates[k++ % 12] * sigma, sigma});
    }
    m.experiments.push_back(e);
  }
  return m;
}

ExplainSettings settings() {
  ExplainSettings st;
  st.max_evaluations = 60;
  st.fold_max_evaluations = 30;
  return st;
}

TEST(Explain, FindsTheHiddenCauseItsMagnitudeAndTheHeldOutGain) {
  const MeasuredData data = measure({{"x.drag.enabled", true}, {"x.drag.a", 0.4}});
  const auto r = explain(data, library(), settings(), analytic);
  ASSERT_EQ(r["cause"], "drag") << r.dump(1);
  EXPECT_NEAR(r["extended_sets"]["x.drag.a"].get<double>(), 0.4, 0.1 * 0.4);
  EXPECT_GE(r["gain"]["reduction"].get<double>(), 0.5);
  EXPECT_LT(r["gain"]["holdout_cost_after"].get<double>(), r["gain"]["holdout_cost_before"].get<double>());
  // The baseline residuals show what is wrong: speed too high, most at large c.
  const auto& res = r["baseline"]["residuals"];
  double z_speed_c3 = 0;
  for (const auto& row : res)
    if (row["experiment"] == "c3" && row["observable"] == "speed") z_speed_c3 = row["z"].get<double>();
  EXPECT_GT(z_speed_c3, 5.0);
  EXPECT_EQ(r["candidates"].size(), 3u);
}

TEST(Explain, AnswersNoneWhenNothingIsHidden) {
  const MeasuredData data = measure({});
  const auto r = explain(data, library(), settings(), analytic);
  EXPECT_EQ(r["cause"], "none") << r.dump(1);
  EXPECT_EQ(r["gain"]["reduction"].get<double>(), 0.0);
  for (const auto& c : r["candidates"]) EXPECT_FALSE(c["beats_baseline"].get<bool>()) << c.dump();
}

TEST(Explain, FindsTheEffectDespiteANuisanceParameterError) {
  const MeasuredData data = measure({{"p", 1.05}, {"x.delay.enabled", true}, {"x.delay.b", 0.3}});
  ExplainSettings st = settings();
  st.uncertain.push_back({"p", "-", 0.8, 1.2, false, 1.0});
  const auto r = explain(data, library(), st, analytic);
  ASSERT_EQ(r["cause"], "delay") << r.dump(1);
  EXPECT_NEAR(r["extended_sets"]["x.delay.b"].get<double>(), 0.3, 0.25 * 0.3);
  EXPECT_NEAR(r["extended_sets"]["p"].get<double>(), 1.05, 0.01);
  EXPECT_NEAR(r["baseline"]["calibrated"]["p"].get<double>(), 1.05, 0.05);
  EXPECT_GE(r["gain"]["reduction"].get<double>(), 0.5);
}

TEST(Explain, AmbiguousTwinsAreListedWithTheExperimentThatSeparatesThem) {
  const MeasuredData data = measure({{"x.drag.enabled", true}, {"x.drag.a", 0.4}});
  ExplainSettings st = settings();
  for (double c : {1.0, 3.0, 5.0}) st.proposals.push_back({{"c", c}});
  const auto r = explain(data, library(/*with_twin=*/true), st, analytic);
  ASSERT_EQ(r["cause"], "ambiguous") << r.dump(1);
  std::vector<std::string> ids;
  for (const auto& id : r["ambiguous"]) ids.push_back(id.get<std::string>());
  EXPECT_EQ(ids.size(), 2u);
  EXPECT_NE(std::find(ids.begin(), ids.end(), "drag"), ids.end());
  EXPECT_NE(std::find(ids.begin(), ids.end(), "twin"), ids.end());
  // Only c = 5 tells them apart (g(c) differs there), by speed.
  EXPECT_EQ(r["separating_experiment"]["conditions"]["c"], 5.0);
  EXPECT_EQ(r["separating_experiment"]["observable"], "speed");
  EXPECT_GT(r["separating_experiment"]["separation_sigmas"].get<double>(), 10.0);
  // The rivals' next experiment is that one (one ranking); the others get their own.
  for (const auto& c : r["candidates"]) {
    const bool rival = c["id"] == "drag" || c["id"] == "twin";
    if (rival) {
      EXPECT_EQ(c["next_experiment"], "separating_experiment") << c.dump(1);
    } else {
      EXPECT_TRUE(c["next_experiment"].is_object()) << c.dump(1);
    }
  }
}

TEST(Explain, IsDeterministicWhateverTheNumberOfJobs) {
  const MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}});
  ExplainSettings one = settings();
  for (double c : {1.0, 4.0}) one.proposals.push_back({{"c", c}});
  ExplainSettings two = one;
  two.jobs = 2;
  auto a = explain(data, library(), one, analytic), b = explain(data, library(), two, analytic);
  for (const char* k : {"elapsed_s", "run_seconds_by_phase"}) {  // the wall times alone differ; the runs do not
    a.erase(k);
    b.erase(k);
  }
  EXPECT_EQ(a.dump(), b.dump());
  EXPECT_EQ(a["cause"], "offset");
}

// runs_by_phase accounts for every run (docs/explain.md "Speed"): its counts add up to `runs`,
// the baseline's calibration, each candidate's scan, starts and folds, and the detection limits are
// there, and every phase has its seconds.
TEST(Explain, RunsByPhaseAddUpToTheRuns) {
  const MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}});
  ExplainSettings st = settings();
  st.uncertain.push_back({"p", "-", 0.8, 1.2, false, 1.0});
  st.jobs = 2;
  const auto r = explain(data, library(), st, analytic);
  long sum = 0;
  for (const auto& [phase, n] : r["runs_by_phase"].items()) {
    sum += n.get<long>();
    EXPECT_TRUE(r["run_seconds_by_phase"].contains(phase)) << phase;
  }
  EXPECT_EQ(sum, r["runs"].get<long>());
  for (const char* phase : {"design as given", "baseline/calibration", "baseline/folds", "offset/scan calibrated",
                            "offset/start 1 calibrated", "offset/folds", "detection_limits"})
    EXPECT_TRUE(r["runs_by_phase"].contains(phase)) << phase << " in " << r["runs_by_phase"].dump();
  // A fold's start is read from the memo (refit_fold): its phase never simulates.
  for (const auto& [phase, n] : r["runs_by_phase"].items())
    EXPECT_EQ(phase.find("/folds start"), std::string::npos) << phase << ": " << n.dump();
}

// The report's speed fields measure something (docs/explain.md "Speed"): with a model of at least
// 1 ms a run, the seconds by phase sum to at least 1 ms a run, every phase's at least 1 ms a run of
// it; runs_if_memo_by_order (the distinct points in the order asked) is never below `runs`, and
// above it here: the block fits ask for the uncertain parameter before the candidate's own, the
// joint fit after, and the two orders are one run.
TEST(Explain, TheSpeedFieldsCountSecondsAndReorderedPoints) {
  const MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}});
  ExplainSettings st = settings();
  st.uncertain.push_back({"p", "-", 0.8, 1.2, false, 1.0});
  const SummaryFn slow = [](const Sets& sets) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return analytic(sets);
  };
  const auto r = explain(data, library(), st, slow);
  const long runs = r["runs"].get<long>();
  double seconds = 0;
  for (const auto& [phase, sec] : r["run_seconds_by_phase"].items()) {
    seconds += sec.get<double>();
    EXPECT_GE(sec.get<double>(), 1e-3 * r["runs_by_phase"][phase].get<double>()) << phase;
  }
  EXPECT_GE(seconds, 1e-3 * static_cast<double>(runs));
  EXPECT_LE(seconds, 2.0 * r["elapsed_s"].get<double>());  // one job: the runs fit in the wall time
  EXPECT_GT(r["runs_if_memo_by_order"].get<long>(), runs);
}

// Every fold's refit is a real refit, for a candidate with two free parameters (its magnitude and
// the uncertain p) as for the one-parameter baseline, with the default budget (docs/explain.md
// "Fold refits"). Before, BOBYQA's first 2n + 1 evaluations were its initial design 0.05 from the
// full fit and the default 6 ended there: the candidate's refits never moved and its held-out cost
// equalled its training cost, while the baseline's golden section moved (a bias of the held-out
// rule toward every candidate with two or more parameters).
TEST(ExplainFolds, EveryModelsFoldRefitMovesWithTheDefaultBudget) {
  const MeasuredData data = measure({{"p", 1.05}, {"x.delay.enabled", true}, {"x.delay.b", 0.3}});
  ExplainSettings st;  // the default budgets
  st.uncertain.push_back({"p", "-", 0.8, 1.2, false, 1.0});
  const auto r = explain(data, library(), st, analytic);
  std::vector<nlohmann::ordered_json> models{r["baseline"]};
  for (const auto& c : r["candidates"]) models.push_back(c);
  for (const auto& m : models) {
    const double train = m.contains("train_cost") ? m["train_cost"].get<double>() : m["cost"].get<double>();
    const double holdout = m["holdout_cost"].get<double>();
    const std::string id = m.contains("id") ? m["id"].get<std::string>() : "baseline";
    // Every observation is held out once: at the full fit the held-out costs add up to its training
    // cost; a refit without the held-out experiment predicts it worse.
    EXPECT_GT(holdout, train + 1e-3) << id << " " << m.dump();
    ASSERT_EQ(m["fold_refits"].size(), 3u) << id;
    double sum = 0;
    int moved = 0;
    for (const auto& f : m["fold_refits"]) {
      EXPECT_LE(f["train_cost"].get<double>(), f["train_cost_at_full_fit"].get<double>()) << id;
      moved += f["moved"].get<bool>() ? 1 : 0;
      sum += f["holdout_cost"].get<double>();
    }
    EXPECT_GE(moved, 2) << id << " " << m["fold_refits"].dump();
    EXPECT_NEAR(sum, holdout, 1e-9 * std::max(1.0, holdout)) << id;
  }
  // The named delay's refits move both of its parameters' fold optima: the fold training cost drops.
  ASSERT_EQ(r["cause"], "delay") << r.dump(1);
  for (const auto& c : r["candidates"]) {
    if (c["id"] != "delay") continue;
    for (const auto& f : c["fold_refits"])
      EXPECT_LT(f["train_cost"].get<double>(), f["train_cost_at_full_fit"].get<double>() - 1e-3) << f.dump();
  }
}

// The analytic model with the COM offset acting in whole steps of 0.1 (as the simulator's valve
// delay acts in whole integration steps): d is rounded to the nearest step before it is applied.
nlohmann::json stepped(const Sets& sets) {
  Sets s = sets;
  for (auto& [path, val] : s)
    if (path == "x.offset.d") val = std::round(val.get<double>() * 10.0) / 10.0;
  return analytic(s);
}

// The cost of the offset model `model` at d on the experiments `which` (all but `skip`, or only
// `skip` when `only`).
double offset_cost(const MeasuredData& data, const SummaryFn& model, double d, std::size_t skip, bool only = false) {
  double sum = 0;
  for (std::size_t i = 0; i < data.experiments.size(); ++i) {
    if ((i == skip) != only) continue;
    Sets s{{"x.offset.enabled", true}, {"x.offset.d", d}};
    for (const auto& c : data.experiments[i].conditions) s.push_back(c);
    for (double z : z_scores(model(s), data.experiments[i])) sum += z * z;
  }
  return sum;
}

nlohmann::ordered_json offset_of(const nlohmann::ordered_json& r) {
  for (const auto& c : r["candidates"])
    if (c["id"] == "offset") return c;
  return {};
}

// The diagnosis of docs/explain.md "Fold refits" (2026-12-20), on the analytic model, leave-one-out
// over 3 experiments, the default budgets, no uncertain parameter (the baseline refits nothing).
// 1. Where the full fit is already every fold's optimum, as the simulator's named 4 ms valve delay
// on the 8-experiment case is (of the 32 points scanned within +-0.02 of the unit box, every one
// costs more in each of its 5 folds but one, 0.05 ms shorter and in the same integration step,
// which costs the same; points off the scan's lines were not tried), a refit that reports `moved: false` is right, and
// its held-out cost (the full fit's own cost on the held-out experiment) is the exact k-fold value, not a bias. Here
// the offset acts in steps of 0.1 (as the valve delay acts in whole integration steps) and is hidden at -0.3; each fold
// prefers the step -0.3 to its neighbours (checked), so every refit must keep the full fit.
TEST(ExplainFolds, ARefitThatKeepsAFoldsOwnOptimumReportsNotMovedAndIsExact) {
  const MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}}, stepped);
  for (std::size_t k = 0; k < data.experiments.size(); ++k) {  // fold k holds out experiment k
    const double at = offset_cost(data, stepped, -0.3, k);
    EXPECT_LT(at, offset_cost(data, stepped, -0.2, k) - 1.0) << "fold " << k;
    EXPECT_LT(at, offset_cost(data, stepped, -0.4, k) - 1.0) << "fold " << k;
  }
  const auto r = explain(data, library(), ExplainSettings{}, stepped);
  ASSERT_EQ(r["cause"], "offset") << r.dump(1);
  const auto c = offset_of(r);
  EXPECT_NEAR(std::round(c["params"]["x.offset.d"].get<double>() * 10.0) / 10.0, -0.3, 1e-12);
  ASSERT_EQ(c["fold_refits"].size(), 3u);
  double exact = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& f = c["fold_refits"][k];
    EXPECT_FALSE(f["moved"].get<bool>()) << f.dump();
    EXPECT_EQ(f["train_cost"].get<double>(), f["train_cost_at_full_fit"].get<double>());
    EXPECT_NEAR(f["train_cost"].get<double>(), offset_cost(data, stepped, -0.3, k), 1e-9);
    exact += offset_cost(data, stepped, -0.3, k, true);
  }
  EXPECT_NEAR(c["holdout_cost"].get<double>(), exact, 1e-9);
  EXPECT_NEAR(c["holdout_cost"].get<double>(), c["train_cost"].get<double>(), 1e-9);
}

// The fold optimum of the offset model on the smooth analytic model, in closed form: every
// observable is linear in d with a fixed sigma, so a fold's training cost is a parabola in d, and
// three evaluations (d = -1, 0, 1) give its minimum exactly (to rounding).
double offset_fold_optimum(const MeasuredData& data, std::size_t skip) {
  const double qm = offset_cost(data, analytic, -1.0, skip), q0 = offset_cost(data, analytic, 0.0, skip),
               qp = offset_cost(data, analytic, 1.0, skip);
  return -0.5 * (qp - qm) / (qp + qm - 2.0 * q0);
}

// 2. The same data on the smooth model: each fold's optimum is a little off the full fit (the held-
// out experiment's noise pulled it), here 0.0008 to 0.0022 of the unit box, nearer than the 0.0028
// below which the golden section's probes at B = 6 (+-0.0236, 0.0528, +-0.0056 of the unit box)
// cannot beat the full fit on a parabola. Until 2026-12-24 every refit started from the full fit
// and kept it: held-out == train, the lowest it can be (2.84 reported against 3.30 exact). A refit
// now starts from the fold's best of the points the full fit simulated (refit_fold; its golden
// section's last probes bracket the full optimum, at no new run): each fold starts nearer its own
// optimum, and the held-out cost moves most of the way to the exact k-fold value (here not past it;
// a pool point beyond a fold's optimum could be, on another case).
TEST(ExplainFolds, AFoldRefitStartsFromTheFullFitsPointBestForItsFold) {
  const MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}}, stepped);
  const auto r = explain(data, library(), ExplainSettings{}, analytic);
  const auto c = offset_of(r);
  const double d0 = c["params"]["x.offset.d"].get<double>();
  EXPECT_NEAR(d0, offset_fold_optimum(data, data.experiments.size()), 1e-6) << "the full fit is converged";
  ASSERT_EQ(c["fold_refits"].size(), 3u);
  double exact = 0, at_full_fit = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double at = offset_fold_optimum(data, k);
    EXPECT_GT(std::abs(at - d0) / 2.0, 5e-4) << "fold " << k << ": its optimum must differ from the full fit";
    EXPECT_LT(std::abs(at - d0) / 2.0, 0.0028) << "fold " << k << ": nearer than the probes can resolve";
    const auto& f = c["fold_refits"][k];
    EXPECT_TRUE(f["start_from_pool"].get<bool>()) << "fold " << k << ": " << f.dump();
    EXPECT_TRUE(f["moved"].get<bool>()) << "fold " << k;
    EXPECT_LT(f["train_cost_at_start"].get<double>(), f["train_cost_at_full_fit"].get<double>()) << "fold " << k;
    EXPECT_LE(f["train_cost"].get<double>(), f["train_cost_at_start"].get<double>()) << "fold " << k;
    EXPECT_GE(f["train_cost"].get<double>(), offset_cost(data, analytic, at, k) - 1e-6)
        << "fold " << k << ": a refit cannot beat the fold's optimum";
    exact += offset_cost(data, analytic, at, k, true);
    at_full_fit += offset_cost(data, analytic, d0, k, true);
  }
  const double reported = c["holdout_cost"].get<double>();
  EXPECT_GT(reported, c["train_cost"].get<double>() + 0.1) << "held-out > train";
  // Measured 2026-12-24: 3.247 reported, 3.303 exact, 2.843 at the full fit (88 % of the way).
  EXPECT_GT(reported - at_full_fit, 0.8 * (exact - at_full_fit)) << "most of the way to the exact value";
  EXPECT_LT(reported, exact + 1e-6) << "measured: not past it on this case";
}

// 3. The converse: the third experiment's pitch 8 sigma off pulls its fold's optimum (the fold
// that holds it out) beyond 0.0118 of the unit box from the full fit, where the golden section's
// first probe pair beats the full fit, so that refit must move, lower its fold's training cost
// (not below the closed-form optimum) and predict its held-out experiment worse than the full fit.
TEST(ExplainFolds, AFoldOptimumBeyondTheProbesMovesTheRefit) {
  MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}}, analytic);
  for (auto& o : data.experiments[2].observations)
    if (o.name == "pitch") o.value += 8.0 * o.sigma;
  const auto r = explain(data, library(), ExplainSettings{}, analytic);
  const auto c = offset_of(r);
  const double d0 = c["params"]["x.offset.d"].get<double>();
  EXPECT_NEAR(d0, offset_fold_optimum(data, data.experiments.size()), 1e-4)
      << "the full fit is converged (measured 2.3e-5 off: the golden section stops there)";
  ASSERT_EQ(c["fold_refits"].size(), 3u);
  const double at = offset_fold_optimum(data, 2);
  EXPECT_GT(std::abs(at - d0) / 2.0, 0.0118) << "the fold's optimum must lie beyond the first probes' reach";
  const auto& f = c["fold_refits"][2];
  EXPECT_TRUE(f["moved"].get<bool>()) << f.dump();
  EXPECT_LT(f["train_cost"].get<double>(), f["train_cost_at_full_fit"].get<double>() - 1.0) << f.dump();
  EXPECT_GE(f["train_cost"].get<double>(), offset_cost(data, analytic, at, 2) - 1e-6) << f.dump();
  EXPECT_GT(f["holdout_cost"].get<double>(), offset_cost(data, analytic, d0, 2, true) + 1.0) << f.dump();
  EXPECT_GT(c["holdout_cost"].get<double>(), c["train_cost"].get<double>() + 1.0) << "held-out > train";
}

// The same point asked for with its sets in another order is simulated once (the memo key sorts
// the sets by path): the model is called with each distinct set of (path, value) once.
TEST(Explain, APointInAnotherOrderIsSimulatedOnce) {
  const MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}});
  std::mutex mu;
  std::map<std::string, int> calls;
  const SummaryFn counted = [&](const Sets& sets) {
    std::map<std::string, std::string> sorted;
    for (const auto& [p, v] : sets) sorted[p] = v.dump();
    {
      std::lock_guard<std::mutex> lock(mu);
      ++calls[nlohmann::json(sorted).dump()];
    }
    return analytic(sets);
  };
  const auto r = explain(data, library(), settings(), counted);
  int most = 0;
  for (const auto& [k, n] : calls) most = std::max(most, n);
  EXPECT_EQ(most, 1) << "a point was simulated twice under another order of its sets";
  EXPECT_EQ(r["runs"].get<long>(), static_cast<long>(calls.size()));
}

// Each distinct point is simulated once, also when two candidates' fits ask for it at the same
// time: the second waits for the first's run (so `runs` is the same for any number of jobs and on
// every rerun). A 1 ms model makes the threads overlap.
TEST(Explain, APointIsSimulatedOnceWhateverTheThreadsTiming) {
  const MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}});
  std::mutex mu;
  std::map<std::string, int> calls;
  const SummaryFn counted = [&](const Sets& sets) {
    nlohmann::json key = nlohmann::json::array();
    for (const auto& [p, v] : sets) key.push_back({p, v});
    {
      std::lock_guard<std::mutex> lock(mu);
      ++calls[key.dump()];
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return analytic(sets);
  };
  ExplainSettings one = settings();
  for (double c : {1.0, 4.0}) one.proposals.push_back({{"c", c}});
  ExplainSettings three = one;
  three.jobs = 3;
  const auto a = explain(data, library(), one, analytic);
  const auto b = explain(data, library(), three, counted);
  int most = 0;
  for (const auto& [k, n] : calls) most = std::max(most, n);
  EXPECT_EQ(most, 1) << "a point was simulated twice";
  EXPECT_EQ(b["runs"].get<long>(), static_cast<long>(calls.size()));
  EXPECT_EQ(a["runs"], b["runs"]);
}

// The analytic model at >= 2 ms a run: a candidate's fit (scan, golden section, folds: over a
// hundred runs) cannot finish in 0.1 s, the baseline without uncertain parameters (3 runs) can.
nlohmann::json slow_analytic(const Sets& sets) {
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  return analytic(sets);
}

TEST(Explain, AWallClockLimitStopsTheFitsAndClaimsNoCause) {
  const MeasuredData data = measure({{"x.drag.enabled", true}, {"x.drag.a", 0.4}});
  ExplainSettings st = settings();
  st.max_time_s = 0.1;
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = explain(data, library(), st, slow_analytic);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r["cause"], "incomplete") << r.dump(1);
  EXPECT_FALSE(r["complete"].get<bool>());
  EXPECT_TRUE(r["time_limit_reached"].get<bool>());
  EXPECT_EQ(r["time_limit_s"].get<double>(), 0.1);
  EXPECT_TRUE(r["extended_sets"].empty()) << "an incomplete search proposes no extension";
  EXPECT_EQ(r["gain"]["reduction"].get<double>(), 0.0);
  ASSERT_TRUE(r["baseline"].contains("residuals")) << "the baseline finished";
  ASSERT_FALSE(r["incomplete_candidates"].empty());
  for (const auto& c : r["candidates"]) {
    if (c["complete"] == false) {
      EXPECT_FALSE(c.contains("bic")) << c.dump();
    }
  }
  // Honoured: one run under way (2 ms) past the limit, not the whole search (several seconds).
  EXPECT_LT(wall, 1.0);
  EXPECT_LT(r["elapsed_s"].get<double>(), 1.0);
}

TEST(Explain, AWallClockLimitInsideTheBaselineReportsOnlyCounts) {
  const MeasuredData data = measure({{"p", 1.05}});
  ExplainSettings st = settings();
  st.uncertain.push_back({"p", "-", 0.8, 1.2, false, 1.0});  // its calibration: dozens of runs
  st.max_time_s = 0.01;
  const auto r = explain(data, library(), st, slow_analytic);
  EXPECT_EQ(r["cause"], "incomplete") << r.dump(1);
  EXPECT_TRUE(r["time_limit_reached"].get<bool>());
  EXPECT_FALSE(r["baseline"].contains("cost"));
  EXPECT_EQ(r["baseline"]["observations"], 9);
  EXPECT_TRUE(r["candidates"].empty());
  EXPECT_EQ(r["incomplete_candidates"].size(), 3u);
  EXPECT_TRUE(r["gain"].is_null());
}

TEST(Explain, AGenerousWallClockLimitChangesNothing) {
  const MeasuredData data = measure({{"x.delay.enabled", true}, {"x.delay.b", 0.3}});
  ExplainSettings st = settings();
  auto a = explain(data, library(), st, analytic);
  st.max_time_s = 600;
  auto b = explain(data, library(), st, analytic);
  EXPECT_FALSE(b["time_limit_reached"].get<bool>());
  EXPECT_TRUE(b["complete"].get<bool>());
  EXPECT_EQ(a["cause"], "delay");
  for (const char* k : {"elapsed_s", "time_limit_s", "run_seconds_by_phase"}) {
    a.erase(k);
    b.erase(k);
  }
  EXPECT_EQ(a.dump(), b.dump());
}

// The limit of drag a and delay b on data with nothing hidden, no uncertain parameter: speed and
// bounce are linear in a and b (d speed / da = -0.2 c, d bounce / db = 0.1 c^2), so the
// linearization is exact and the limit is sqrt(need / S), S = sum (J_i / sigma_i)^2, need =
// max(bic_min + 1 ln n, holdout_need(holdout_sd, V)) with n = 9 and V the baseline's and the
// candidate's pick variances from the report (the held-out rule's G, docs/explain.md "Detection
// limits").
TEST(ExplainDetection, TheLinearizedLimitIsTheClosedFormOnALinearModel) {
  const MeasuredData data = measure({});
  const auto r = explain(data, library(), settings(), analytic);
  ASSERT_EQ(r["cause"], "none") << r.dump(1);
  double s_drag = 0, s_delay = 0;
  for (const Experiment& e : data.experiments) {
    const double c = e.conditions[0].second.get<double>();
    s_drag += std::pow(0.2 * c / e.observations[0].sigma, 2);
    s_delay += std::pow(0.1 * c * c / e.observations[1].sigma, 2);
  }
  const auto& drag = r["candidates"][0]["detection_limit"];
  const auto& delay = r["candidates"][1]["detection_limit"];
  ASSERT_TRUE(drag.is_object()) << r["candidates"][0].dump(1);
  EXPECT_EQ(drag["param"], "x.drag.a");
  EXPECT_EQ(drag["method"], "linearized");
  const auto need = [&](std::size_t i) {
    const double v =
        r["baseline"]["holdout_pick_var"].get<double>() + r["candidates"][i]["holdout_pick_var"].get<double>();
    const auto& limit = r["candidates"][i]["detection_limit"];
    EXPECT_NEAR(limit["pick_var"].get<double>(), v, 1e-9 * (1 + v));
    const double g = std::max(10.0 + std::log(9.0), holdout_need(2.0, v));
    EXPECT_NEAR(limit["required_delta_chi2"].get<double>(), g, 1e-9 * g);
    return g;
  };
  EXPECT_NEAR(drag["value"].get<double>(), std::sqrt(need(0) / s_drag), 1e-9);
  EXPECT_NEAR(delay["value"].get<double>(), std::sqrt(need(1) / s_delay), 1e-9);
  // Measured 2026-12-25: the fold picks' noise of the delay's fit and the baseline's raises the
  // delay's held-out need above the measurement's 16, and its limit with it.
  EXPECT_GT(need(1), 16.0 + 1.0);
  EXPECT_TRUE(drag["within_bounds"].get<bool>());
  EXPECT_EQ(r["detection_limits"]["complete"], true);
  // The limit costs at most 2 runs per experiment per candidate.
  EXPECT_LE(r["detection_limits"]["runs"].get<long>(), 2 * 3 * 3);
  // An uncertain p that moves speed too absorbs part of the drag: its limit rises.
  ExplainSettings st = settings();
  st.uncertain.push_back({"p", "-", 0.8, 1.2, false, 1.0});
  const auto ru = explain(data, library(), st, analytic);
  EXPECT_GT(ru["candidates"][0]["detection_limit"]["value"].get<double>(), 1.05 * drag["value"].get<double>());
}

TEST(ExplainDetection, ACandidateNoObservationSeesHasNoLimitAndSaysWhy) {
  std::vector<Candidate> lib = library();
  lib.push_back(cand("ghost", "z", 0, 1));  // the analytic model ignores x.ghost.*
  const auto r = explain(measure({}), lib, settings(), analytic);
  const auto& ghost = r["candidates"][3];
  ASSERT_EQ(ghost["id"], "ghost");
  EXPECT_TRUE(ghost["detection_limit"].is_null()) << ghost.dump(1);
  EXPECT_NE(ghost["detection_limit_reason"].get<std::string>().find("no sensitivity"), std::string::npos);
  EXPECT_TRUE(r["candidates"][0]["detection_limit"].is_object());
}

// Bounce grows as c^2 with the delay: of the proposals c = 3, 5, 1, the next experiment for the
// delay is c = 5, and its predicted limit adds that experiment's rows (the data's median sigmas)
// to the information.
TEST(ExplainDetection, TheNextExperimentIsTheProposalThatRaisesTheSensitivity) {
  const MeasuredData data = measure({});
  ExplainSettings st = settings();
  for (double c : {3.0, 5.0, 1.0}) st.proposals.push_back({{"c", c}});
  const auto r = explain(data, library(), st, analytic);
  ASSERT_EQ(r["cause"], "none") << r.dump(1);
  const auto& delay = r["candidates"][1];
  ASSERT_TRUE(delay["next_experiment"].is_object()) << delay.dump(1);
  EXPECT_EQ(delay["next_experiment"]["conditions"]["c"], 5.0);
  std::vector<double> sb;
  double s = 0;
  for (const Experiment& e : data.experiments) {
    const double c = e.conditions[0].second.get<double>();
    s += std::pow(0.1 * c * c / e.observations[1].sigma, 2);
    sb.push_back(e.observations[1].sigma);
  }
  std::sort(sb.begin(), sb.end());
  s += std::pow(0.1 * 25 / sb[1], 2);
  // The same pick variances as the limit's: the proposal adds rows, not a fit.
  const double need = std::max(10.0 + std::log(12.0), holdout_need(2.0, delay["detection_limit"]["pick_var"]));
  EXPECT_NEAR(delay["next_experiment"]["detection_limit"].get<double>(), std::sqrt(need / s), 1e-9);
  EXPECT_LT(delay["next_experiment"]["limit_ratio"].get<double>(), 0.5);
  EXPECT_EQ(r["candidates"][0]["next_experiment"]["conditions"]["c"], 5.0);  // the drag's -0.2 a c too
}

// The probe of the drag (0.1, a tenth of its range) takes 2 s: the limit of 1.5 s passes during it,
// and no limit after it is made up. The fits before it must finish inside the limit: they take
// about 0.1 s in a release build and were measured over 0.25 s (the limit until 2026-12-25) under
// the address sanitizer on a loaded machine, hence the margin.
nlohmann::json slow_probe(const Sets& sets) {
  for (const auto& [path, v] : sets)
    if (path == "x.drag.a" && v.get<double>() == 0.1) std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  return analytic(sets);
}

TEST(ExplainDetection, TheTimeLimitStopsTheLimitsHonestly) {
  const MeasuredData data = measure({{"x.drag.enabled", true}, {"x.drag.a", 0.4}});
  ExplainSettings st = settings();
  st.max_time_s = 1.5;
  const auto r = explain(data, library(), st, slow_probe);
  EXPECT_EQ(r["cause"], "drag") << "the fits finished before the limit: " << r.dump(1);
  EXPECT_TRUE(r["time_limit_reached"].get<bool>());
  EXPECT_EQ(r["detection_limits"]["complete"], false);
  for (const auto& c : r["candidates"]) {
    EXPECT_TRUE(c["detection_limit"].is_null()) << c.dump(1);
    EXPECT_NE(c["detection_limit_reason"].get<std::string>().find("time limit"), std::string::npos);
  }
  EXPECT_LT(r["elapsed_s"].get<double>(), 4.0) << "the probe's 2 s and nothing after it";
}

// ---- Several starts, profiles, nuisance shifts (docs/explain.md) ----

// A model where calibrating p first hides the effect: the hump's speed term aliases exactly with p
// (the baseline takes it up with p = 1.08), and its bounce term acts only near p = 1 (w(p) = 0 for
// |p - 1| > 0.04). From the calibrated p the hump's cost is flat in its bounce and the fit stays at
// a = 0; from the design's own p = 1 its scan finds a = 0.4.
nlohmann::json basin(const Sets& sets) {
  double p = 1, c = 1, a = 0;
  bool on = false;
  for (const auto& [path, val] : sets) {
    if (path == "x.hump.enabled") on = val.get<bool>();
    if (path == "p") p = val.get<double>();
    if (path == "c") c = val.get<double>();
    if (path == "x.hump.a") a = val.get<double>();
  }
  if (!on) a = 0;
  const double w = std::max(0.0, 1.0 - std::pow((p - 1.0) / 0.04, 2));
  return {{"speed", (p + 0.2 * a) * (1 + 0.5 * c)}, {"bounce", 2 + 0.3 * c + 0.5 * a * c * w}, {"pitch", 1 + 0.05 * p}};
}

// A cost with a trap for a local fit: bounce moves with r as g(r) = (r - 0.8)^2 - 0.3 exp(-((r -
// 0.2) / 0.05)^2), a dip at the design's r = 0.2 (g = 0.06) beside the truth's r = 0.8 (g = 0).
nlohmann::json trapped(const Sets& sets) {
  double p = 1.0, r = 0.2, c = 1.0;
  for (const auto& [path, val] : sets) {
    if (path == "p") p = val.get<double>();
    if (path == "r") r = val.get<double>();
    if (path == "c") c = val.get<double>();
  }
  const double g = (r - 0.8) * (r - 0.8) - 0.3 * std::exp(-std::pow((r - 0.2) / 0.05, 2));
  return {{"speed", p * (1 + 0.5 * c)}, {"bounce", 2 + 0.3 * c + c * g}, {"pitch", 1 + 0.05 * p}};
}

// The baseline's calibration scans each uncertain parameter alone from the design's values before a
// local fit from each scan's best (docs/explain.md "The baseline's calibration: a scan first"): it
// finds r = 0.8 with two uncertain parameters and with r alone. Without the scans
// (baseline_scan false: one local fit from the design's values) it stays in the dip at the
// design's 0.2: that half asserts the trap itself (a local fit from 0.2 sees r = 0 and 0.4 worse),
// so that the other halves' r = 0.8 is the scans' doing.
TEST(ExplainStarts, TheBaselinesCalibrationIsScannedBeforeItsLocalFit) {
  const MeasuredData data = measure({{"r", 0.8}}, trapped);
  ExplainSettings st = settings();
  st.uncertain = {{"p", "-", 0.8, 1.2, false, 1.0}, {"r", "-", 0.0, 1.0, false, 0.2}};
  const auto two = explain(data, library(), st, trapped);
  EXPECT_NEAR(two["baseline"]["calibrated"]["r"].get<double>(), 0.8, 0.02) << two["baseline"].dump(1);
  EXPECT_LT(two["baseline"]["cost"].get<double>(), 9.0) << "the truth with noise of at most one sigma";
  const auto best_label = [](const nlohmann::json& r) {
    for (const auto& s : r["baseline"]["starts"])
      if (s["best"] == true) return s["label"].get<std::string>();
    return std::string("none");
  };
  EXPECT_EQ(two["baseline"]["starts"][0]["label"], "design") << two["baseline"].dump(1);
  EXPECT_EQ(best_label(two), "scan of r");
  st.uncertain = {{"r", "-", 0.0, 1.0, false, 0.2}};
  const auto one = explain(data, library(), st, trapped);
  EXPECT_NEAR(one["baseline"]["calibrated"]["r"].get<double>(), 0.8, 0.02) << one["baseline"].dump(1);
  EXPECT_LT(one["baseline"]["cost"].get<double>(), 9.0);
  EXPECT_EQ(best_label(one), "scan of r");
  st.baseline_scan = false;
  const auto local = explain(data, library(), st, trapped);
  EXPECT_NEAR(local["baseline"]["calibrated"]["r"].get<double>(), 0.2, 0.05) << local["baseline"].dump(1);
  EXPECT_GT(local["baseline"]["cost"].get<double>(), 10 * one["baseline"]["cost"].get<double>());
  ASSERT_EQ(local["baseline"]["starts"].size(), 1u);
  EXPECT_EQ(local["baseline"]["starts"][0]["label"], "design");
  // The scans add starts and never lose the local fit: its cost is the design start's of `one`.
  EXPECT_EQ(one["baseline"]["starts"][0]["train_cost"].get<double>(), local["baseline"]["cost"].get<double>());
}

// Two basins in r: g = min(-1 + 20 (r - 0.56)^2, -0.99 + 50 (r - 0.125)^2), the truth at r = 0.56
// (g = -1). The scan's grid (0, 0.125, ..., 1) sees the narrow basin's floor at 0.125 (-0.99) but
// only the wide one's sides (0.5: -0.928, 0.625: -0.9155), so its best point lies in the worse
// basin; the local fit from the design's 0.5 finds 0.56. The baseline keeps the design start's fit.
nlohmann::json two_basins(const Sets& sets) {
  double r = 0.5, c = 1.0;
  for (const auto& [path, val] : sets) {
    if (path == "r") r = val.get<double>();
    if (path == "c") c = val.get<double>();
  }
  const double g = std::min(-1 + 20 * (r - 0.56) * (r - 0.56), -0.99 + 50 * (r - 0.125) * (r - 0.125));
  return {{"speed", 1 + 0.5 * c}, {"bounce", 3 + 0.3 * c + 5 * c * (g + 1)}, {"pitch", 1.0}};
}

TEST(ExplainStarts, TheBaselineKeepsItsLocalFitWhereTheScansBestLiesInAWorseBasin) {
  const MeasuredData data = measure({{"r", 0.56}}, two_basins);
  ExplainSettings st = settings();
  st.uncertain = {{"r", "-", 0.0, 1.0, false, 0.5}};
  const auto r = explain(data, library(), st, two_basins);
  const auto& b = r["baseline"];
  ASSERT_EQ(b["starts"].size(), 2u) << b.dump(1);
  EXPECT_EQ(b["starts"][0]["label"], "design");
  EXPECT_EQ(b["starts"][0]["best"], true);
  EXPECT_EQ(b["starts"][1]["label"], "scan of r");
  EXPECT_NEAR(b["starts"][1]["start"]["r"].get<double>(), 0.125, 1e-12) << "the scan's best grid point";
  EXPECT_GT(b["starts"][1]["train_cost"].get<double>(), b["starts"][0]["train_cost"].get<double>() + 20);
  EXPECT_NEAR(b["calibrated"]["r"].get<double>(), 0.56, 0.02);
  EXPECT_EQ(b["cost"].get<double>(), b["starts"][0]["train_cost"].get<double>());
}

// The calibration absorbs the hump when it is one local fit from the design's p (baseline_scan
// false); its scan would find p = 1 with the hump's bounce left over (this test is of the candidates'
// starts, not of the baseline's).
TEST(ExplainStarts, TheDesignsOwnValuesFindTheEffectTheCalibrationAbsorbed) {
  const MeasuredData data = measure({{"x.hump.enabled", true}, {"x.hump.a", 0.4}}, basin);
  ExplainSettings st = settings();
  st.baseline_scan = false;
  st.uncertain.push_back({"p", "-", 0.8, 1.2, false, 1.0});
  const std::vector<Candidate> lib{cand("hump", "a", 0, 1)};
  st.starts = 1;  // the calibrated values alone: the wrong basin
  const auto one = explain(data, lib, st, basin);
  EXPECT_GT(one["baseline"]["calibrated"]["p"].get<double>(), 1.05) << "the baseline absorbed the hump";
  EXPECT_EQ(one["cause"], "none") << one.dump(1);
  EXPECT_LT(one["candidates"][0]["params"]["x.hump.a"].get<double>(), 0.1);
  EXPECT_EQ(one["candidates"][0]["starts"].size(), 1u);
  st.starts = 3;
  const auto three = explain(data, lib, st, basin);
  ASSERT_EQ(three["cause"], "hump") << three.dump(1);
  EXPECT_NEAR(three["extended_sets"]["x.hump.a"].get<double>(), 0.4, 0.04);
  EXPECT_NEAR(three["extended_sets"]["p"].get<double>(), 1.0, 0.01);
  const auto& starts = three["candidates"][0]["starts"];
  ASSERT_GE(starts.size(), 2u);
  EXPECT_EQ(starts[1]["label"], "design");
  EXPECT_EQ(starts[1]["best"], true);
  EXPECT_LT(starts[1]["train_cost"].get<double>(), starts[0]["train_cost"].get<double>() - 100);
  EXPECT_GT(three["runs"].get<long>(), one["runs"].get<long>());
  EXPECT_GT(three["multi_start"]["fit_runs"].get<long>(), 0);
}

// Nothing hidden, p = 1.15 while the baseline's calibration (baseline_scan false: one golden-section bracket of a fifth
// of the range around the design's 1.0) stops at 1.08: every candidate's joint fit moves p on to
// 1.15 with its own magnitude near no effect, and beats the baseline by BIC. Its profile shows it:
// at no effect, with p refitted, the cost is as low, so none is named. The fold refits' sweeps here
// are off (a budget below 3: every fold keeps the full fit's point best for it, at no new run), and
// the held-out rule lets at least one through, so that the profile is the rule left to stop it;
// with the sweeps on the baseline's folds move p to 1.15 too and the held-out rule stops it as well
// (checked at the end).
TEST(ExplainProfile, AnIntervalContainingTheNoEffectValueIsNotNamed) {
  const MeasuredData data = measure({{"p", 1.15}});
  ExplainSettings st = settings();
  st.baseline_scan = false;  // the calibration stuck short of the truth, as a local fit can be
  st.uncertain.push_back({"p", "-", 0.8, 1.2, false, 1.0});
  st.fold_max_evaluations = 1;
  const auto r = explain(data, library(), st, analytic);
  EXPECT_EQ(r["cause"], "none") << r.dump(1);
  EXPECT_LT(r["baseline"]["calibrated"]["p"].get<double>(), 1.1);
  int beat = 0;
  for (const auto& c : r["candidates"]) {
    if (c["beats_baseline"] != true) continue;
    ++beat;
    ASSERT_TRUE(c["profile"].is_object()) << c.dump(1);
    EXPECT_TRUE(c["profile"]["contains_null"].get<bool>()) << c["profile"].dump(1);
    EXPECT_FALSE(c["named_eligible"].get<bool>());
    EXPECT_LT(c["profile"]["null_cost"].get<double>() - c["profile"]["min_cost"].get<double>(),
              c["profile"]["level"].get<double>());
    EXPECT_NEAR(c["profile"]["level"].get<double>(), 10.0 + std::log(9.0), 1e-9);
  }
  EXPECT_GE(beat, 1) << "the case must be one the BIC and held-out rules get wrong without fold refits' sweeps";
  // Below 3 evaluations no sweep: a fold keeps the best of the full fit's points, read from the
  // memo (its block fits' points lifted into the model's unit box, p uncertain): no fold phase runs.
  int from_pool = 0;
  for (const auto& c : r["candidates"])
    for (const auto& f : c["fold_refits"]) {
      EXPECT_EQ(f["sweeps"], 0) << c["id"];
      EXPECT_GT(f["pool_points"].get<int>(), 10) << c["id"];
      from_pool += f["start_from_pool"].get<bool>() ? 1 : 0;
    }
  EXPECT_GT(from_pool, 0);
  for (const auto& [phase, n] : r["runs_by_phase"].items())
    EXPECT_EQ(phase.find("/folds"), std::string::npos) << phase << ": " << n.dump();
  // With the fold refits on (the test settings' budget), the held-out rule alone stops every one.
  st.fold_max_evaluations = settings().fold_max_evaluations;
  const auto refit = explain(data, library(), st, analytic);
  EXPECT_EQ(refit["cause"], "none");
  for (const auto& c : refit["candidates"]) {
    EXPECT_GT(c["delta_bic"].get<double>(), 10.0) << c["id"];  // the BIC rule alone would pass it
    EXPECT_FALSE(c["beats_baseline"].get<bool>()) << c.dump(1);
  }
}

TEST(ExplainProfile, ANamedCauseHasAnIntervalExcludingNoEffect) {
  const MeasuredData data = measure({{"x.drag.enabled", true}, {"x.drag.a", 0.4}});
  const auto r = explain(data, library(), settings(), analytic);
  ASSERT_EQ(r["cause"], "drag") << r.dump(1);
  const auto& pr = r["candidates"][0]["profile"];
  ASSERT_TRUE(pr.is_object());
  EXPECT_FALSE(pr["contains_null"].get<bool>());
  // speed is linear in a: the profile is a parabola, its 95 % interval brackets 0.4 closely.
  EXPECT_LT(pr["interval_95"]["magnitude_lo"].get<double>(), 0.4);
  EXPECT_GT(pr["interval_95"]["magnitude_hi"].get<double>(), 0.4);
  EXPECT_GT(pr["interval"]["magnitude_lo"].get<double>(), 0.0);
  EXPECT_LE(pr["interval"]["magnitude_lo"].get<double>(), pr["interval_95"]["magnitude_lo"].get<double>());
}

// The drag's magnitude aliases with an uncertain r in bounce (bounce = 2 + 0.3 c + 0.3 (r + a - 0.5)):
// the truth is a = 0.4 with r = 0.1, the design's r is 0.5. The baseline (a = 0) keeps r = 0.5 and
// misses speed; the drag's fit reaches a = 0.4, r = 0.1. Its profile's no-effect point refits r
// locally from the drag's 0.1, a golden section on [0, 0.3], and stops at 0.3, short of the
// baseline's 0.5 (bounce about 2 sigma off in each experiment): a cost above the baseline's, which
// is a point of the same model. The no-effect cost is the baseline's (docs/explain.md "Profiles").
nlohmann::json ridge(const Sets& sets) {
  double r = 0.5, c = 1.0, a = 0;
  bool on = false;
  for (const auto& [path, val] : sets) {
    if (path == "x.drag.enabled") on = val.get<bool>();
    if (path == "r") r = val.get<double>();
    if (path == "c") c = val.get<double>();
    if (path == "x.drag.a") a = val.get<double>();
  }
  if (!on) a = 0;
  return {{"speed", 1 + 0.5 * c - 0.2 * a * c}, {"bounce", 2 + 0.3 * c + 0.3 * (r + a - 0.5)}, {"pitch", 1.0}};
}

TEST(ExplainProfile, TheNoEffectCostIsTheBaselinesWhenItsLocalRefitIsWorse) {
  const MeasuredData data = measure({{"x.drag.enabled", true}, {"x.drag.a", 0.4}, {"r", 0.1}}, ridge);
  ExplainSettings st = settings();
  st.uncertain = {{"r", "-", 0.0, 1.0, false, 0.5}};
  const auto r = explain(data, {cand("drag", "a", 0, 1)}, st, ridge);
  ASSERT_EQ(r["cause"], "drag") << r.dump(1);
  EXPECT_NEAR(r["baseline"]["calibrated"]["r"].get<double>(), 0.5, 0.05);  // the noise moves it
  const auto& c = r["candidates"][0];
  EXPECT_NEAR(c["params"]["r"].get<double>(), 0.1, 0.02) << c.dump(1);
  const auto& pr = c["profile"];
  ASSERT_TRUE(pr.is_object()) << c.dump(1);
  const double base = r["baseline"]["cost"].get<double>();
  EXPECT_GT(pr["null_refit_cost"].get<double>(), base + 5.0) << pr.dump(1);
  EXPECT_TRUE(pr["null_cost_from_baseline"].get<bool>());
  EXPECT_EQ(pr["null_cost"].get<double>(), base);
  for (const auto& pt : pr["points"])
    if (pt["no_effect"].get<bool>()) EXPECT_EQ(pt["cost"].get<double>(), base);
  // The baseline's starts are reported like a candidate's: one, the scan of r kept the design's 0.5.
  ASSERT_EQ(r["baseline"]["starts"].size(), 1u) << r["baseline"].dump(1);
  EXPECT_EQ(r["baseline"]["starts"][0]["label"], "design");
  EXPECT_EQ(r["baseline"]["starts"][0]["start"]["r"].get<double>(), 0.5);
  EXPECT_EQ(r["baseline"]["starts"][0]["train_cost"].get<double>(), base);
  EXPECT_GT(r["baseline"]["evaluations"].get<int>(), 0);
}

// The analytic model with two more candidates. `combo`: its magnitude m acts on nothing, its other
// two parameters act as the drag (k) and the delay (j) do. With both hidden it fits best, and its
// profile over m contains no effect (m changes no cost): it beats the baseline and is never named.
// `quad`: speed - 0.2 (a c^2 + o), a drag of the wrong shape. At c = 1, 2, 3 its two parameters
// fit a drag's -0.08 c nearly as well (chi-square about 1 more, BIC about 3 more with its second
// parameter's ln 9: within ambiguity_bic 6 of the drag), but a parabola through two of the three
// points misses the third by 1 to 2.4 sigma: held-out chi-square 16.1 more than the drag's, 1.52
// paired standard errors (SE 10.59: 7.44 the measurement's, 7.54 the fold picks'; 2.16 SE
// before the picks' noise was counted, 2026-12-25; 12.3 and 1.92 SE before the folds' refits
// started from the full fit's best point for the fold, 2026-12-24). With holdout_sd 1.25
// (ComboCase) it fails the rivals' held-out rule only; with 2.5 it is a rival (ExplainHeldOut
// below).
nlohmann::json with_combo(const Sets& sets);
nlohmann::json with_combo(const Sets& sets) {
  nlohmann::json out = analytic(sets);
  bool on = false, quad = false;
  double c = 1.0, k = 0, j = 0, a = 0, o = 0;
  for (const auto& [path, val] : sets) {
    if (path == "x.combo.enabled") on = val.get<bool>();
    if (path == "x.quad.enabled") quad = val.get<bool>();
    if (path == "c") c = val.get<double>();
    if (path == "x.combo.k") k = val.get<double>();
    if (path == "x.combo.j") j = val.get<double>();
    if (path == "x.quad.a") a = val.get<double>();
    if (path == "x.quad.o") o = val.get<double>();
  }
  if (on) {
    out["speed"] = out["speed"].get<double>() - 0.2 * k * c;
    out["bounce"] = out["bounce"].get<double>() + 0.1 * j * c * c;
  }
  if (quad) out["speed"] = out["speed"].get<double>() - 0.2 * (a * c * c + o);
  return out;
}

// The drag (0.4) and the delay (0.3) hidden at once, and the library with the twin, combo and quad.
struct ComboCase {
  MeasuredData data =
      measure({{"x.drag.enabled", true}, {"x.drag.a", 0.4}, {"x.delay.enabled", true}, {"x.delay.b", 0.3}}, with_combo);
  std::vector<Candidate> lib;
  ExplainSettings st = settings();
  ComboCase() {
    st.holdout_sd = 1.25;  // quad 1.52 paired SE worse than the drag held out: not a rival
    lib = library(/*with_twin=*/true);
    Candidate combo = cand("combo", "m", 0, 1);
    combo.params.push_back({"x.combo.k", "-", 0, 1, false});
    combo.params.push_back({"x.combo.j", "-", 0, 1, false});
    lib.push_back(combo);
    Candidate quad = cand("quad", "a", 0, 1);
    quad.params.push_back({"x.quad.o", "-", -1, 1, false});
    lib.push_back(quad);
    for (double c : {1.0, 3.0, 5.0}) st.proposals.push_back({{"c", c}});
  }
};

// The profiles' exact cut (docs/explain.md "Profiles"): only the fits that could be the best eligible
// fit or its rival are profiled, and the answer is the one of profiling every fit that beats the
// baseline. On the combo case combo (both effects) fits best, the drag, its twin (alike at c = 1, 2,
// 3) and quad next, the delay far behind, so several fits beat the baseline. The lowest, combo, is
// profiled and excluded (no effect in its interval); the window moves to the drag, whose rival the
// twin is profiled too; the fits beyond the window are skipped, and they are exactly those the
// all-profiles report puts at least ambiguity_bic above the best eligible fit (the delay) or worse
// on held-out cost by more than holdout_sd paired standard errors (quad), each with its rule's reason.
TEST(ExplainProfile, OnlyTheFitsThatCouldBeNamedOrRivalsAreProfiledAndTheAnswerIsUnchanged) {
  ComboCase k;
  ExplainSettings st = k.st;
  st.jobs = 2;  // the rounds' profiles in parallel
  const auto lazy = explain(k.data, k.lib, st, with_combo);
  st.profile_every_fit = true;
  st.jobs = 1;
  const auto every = explain(k.data, k.lib, st, with_combo);

  // The all-profiles answer: combo beats the baseline, is lowest and is excluded by its profile.
  std::map<std::string, nlohmann::ordered_json> all;
  for (const auto& c : every["candidates"]) all[c["id"].get<std::string>()] = c;
  ASSERT_EQ(all.size(), 6u);
  ASSERT_TRUE(all["combo"]["beats_baseline"].get<bool>()) << all["combo"].dump(1);
  ASSERT_TRUE(all["combo"]["profile"]["contains_null"].get<bool>()) << all["combo"]["profile"].dump(1);
  ASSERT_EQ(every["cause"], "ambiguous") << every.dump(1);
  // Its best eligible fit and which fits lie beyond that fit's window, by the rivals' rule.
  std::vector<std::string> ranked;
  for (const auto& [id, c] : all)
    if (c["beats_baseline"] == true) ranked.push_back(id);
  std::stable_sort(ranked.begin(), ranked.end(), [&](const std::string& a, const std::string& b) {
    return all[a]["bic"].get<double>() < all[b]["bic"].get<double>();
  });
  ASSERT_GE(ranked.size(), 5u) << "combo, the drag, its twin, quad and the delay beat the baseline";
  EXPECT_EQ(ranked[0], "combo");
  std::string best;
  for (const std::string& id : ranked)
    if (best.empty() && all[id]["named_eligible"] == true) best = id;
  ASSERT_FALSE(best.empty());
  const double ambiguity = every["criteria"]["ambiguity_bic"].get<double>();
  std::map<std::string, std::string> outside;  // id -> the rule that puts it outside the window
  bool after_best = false;
  for (const std::string& id : ranked) {
    if (after_best) {
      if (all[id]["bic"].get<double>() - all[best]["bic"].get<double>() >= ambiguity)
        outside[id] = "bic ";
      else {
        const auto& pb = all[id]["holdout_paired_best"];
        EXPECT_EQ(pb["best"], best) << id << ": paired with another fit than the best eligible";
        if (pb["difference"].get<double>() >
            std::max(every["criteria"]["holdout_sd"].get<double>() * pb["se"].get<double>(),
                     every["criteria"]["holdout_floor"].get<double>()))
          outside[id] = "held-out cost ";
      }
    }
    after_best = after_best || id == best;
  }
  EXPECT_EQ(outside["delay"], "bic ") << "the delay explains less than the drag by far";
  EXPECT_EQ(outside["quad"], "held-out cost ") << "quad fits like the drag and predicts worse: " << all["quad"].dump(1);

  // The lazy report skips exactly those, and profiles the rest that beat the baseline, combo included.
  std::map<std::string, std::string> skipped;
  for (const auto& c : lazy["candidates"]) {
    const std::string id = c["id"].get<std::string>();
    if (c.contains("profile_skipped")) {
      const std::string why = c["profile_skipped"].get<std::string>();
      skipped[id] = why.rfind("bic ", 0) == 0 ? "bic " : why.rfind("held-out cost ", 0) == 0 ? "held-out cost " : why;
      EXPECT_TRUE(c["profile"].is_null()) << id;
      EXPECT_TRUE(c["named_eligible"].is_null()) << id;
      EXPECT_NE(why.find("(" + best + "): cannot be named or a rival"), std::string::npos) << why;
      EXPECT_EQ(why.find("finished"), std::string::npos) << "the report is complete: " << why;
    } else if (c["beats_baseline"] == true) {
      EXPECT_EQ(c["profile"].dump(), all[id]["profile"].dump()) << id;
      EXPECT_EQ(c["named_eligible"], all[id]["named_eligible"]) << id;
      if (id == "combo") {  // its own k and j stay free at no effect: not the baseline's model
        EXPECT_FALSE(c["profile"]["null_cost_from_baseline"].get<bool>());
        EXPECT_EQ(c["profile"]["null_cost"], c["profile"]["null_refit_cost"]);
      }
    }
    // Every other field is the all-profiles report's.
    nlohmann::ordered_json a = c, b = all[id];
    for (const char* key : {"profile", "named_eligible", "profile_skipped"}) {
      a.erase(key);
      b.erase(key);
    }
    EXPECT_EQ(a.dump(), b.dump()) << id;
  }
  EXPECT_EQ(skipped, outside);
  EXPECT_EQ(lazy["multi_start"]["profiles_skipped"].get<long>(), static_cast<long>(outside.size()));
  EXPECT_EQ(lazy["multi_start"]["profiled"].get<long>(), static_cast<long>(ranked.size() - outside.size()));
  EXPECT_EQ(every["multi_start"]["profiles_skipped"], 0);
  // The cause, the rivals and everything decided from them are the same.
  for (const char* key : {"cause", "ambiguous", "separating_experiment", "extended_sets", "extended_residuals", "gain",
                          "nuisance_shift", "baseline", "detection_limits"})
    EXPECT_EQ(lazy[key].dump(), every[key].dump()) << key;
  EXPECT_LT(lazy["multi_start"]["profile_runs"].get<long>(), every["multi_start"]["profile_runs"].get<long>());
  EXPECT_LT(lazy["runs"].get<long>(), every["runs"].get<long>());
}

// The rounds under the time limit (docs/explain.md "Profiles"): a profile the limit stops ends the
// rounds, and the fits not yet settled are unfinished, none skipped. The combo case is run once
// (one job: the runs in a fixed order) with every run recorded, then again with a limit of 1 ms and
// every run journaled but those of combo's profile at half its fitted magnitude: all the fits are
// read back (served after the limit), the first round's profile of combo needs a new run and stops,
// and every later profile is journaled. Rounds that went on would finish them and settle on the
// drag, skipping the delay and quad as "cannot be named or a rival" with combo not settled.
TEST(ExplainProfile, TheTimeLimitStopsTheRoundsAndLeavesTheFitsNotSettledUnfinished) {
  ComboCase k;
  ExplainSettings st = k.st;
  std::map<std::string, nlohmann::json> recorded;
  st.on_run = [&](const std::string& key, const nlohmann::json& s, bool) { recorded.emplace(key, s); };
  const auto full = explain(k.data, k.lib, st, with_combo);
  ASSERT_EQ(full["cause"], "ambiguous");
  std::map<std::string, nlohmann::ordered_json> by_id;
  for (const auto& c : full["candidates"]) by_id[c["id"].get<std::string>()] = c;
  ASSERT_TRUE(by_id["combo"]["profile"].is_object()) << "the premise: combo is profiled first";
  double half = std::numeric_limits<double>::infinity();  // combo's lowest profile point but no effect
  for (const auto& pt : by_id["combo"]["profile"]["points"])
    if (pt["no_effect"] == false) half = std::min(half, pt["value"].get<double>());
  ASSERT_TRUE(std::isfinite(half));
  std::map<std::string, nlohmann::json> journal;
  int left_out = 0;
  for (const auto& [key, s] : recorded) {
    bool at_half = false;
    for (const auto& pv : nlohmann::json::parse(key))
      at_half = at_half || (pv[0] == "x.combo.m" && std::abs(pv[1].get<double>() - half) <= 1e-12 * half);
    if (at_half)
      ++left_out;
    else
      journal.emplace(key, s);
  }
  ASSERT_GE(left_out, 1) << "the premise: combo's profile ran at half its magnitude";
  ExplainSettings limited = k.st;
  limited.journaled = std::make_shared<const std::map<std::string, nlohmann::json>>(journal);
  limited.max_time_s = 0.001;
  const auto r = explain(k.data, k.lib, limited, with_combo);
  EXPECT_EQ(r["cause"], "incomplete") << r.dump(1);
  EXPECT_TRUE(r["time_limit_reached"].get<bool>());
  EXPECT_EQ(r["multi_start"]["profiles_skipped"], 0);
  // The rounds stopped with fits that beat the baseline unprofiled (the drag among them): the
  // finished fits alone would say "none", which is not what the data say; no provisional cause.
  EXPECT_TRUE(r["provisional_cause"].is_null()) << r["provisional_cause"].dump();
  std::set<std::string> unfinished, beat;
  for (const auto& id : r["incomplete_candidates"]) unfinished.insert(id.get<std::string>());
  for (const auto& [id, c] : by_id)
    if (c["beats_baseline"] == true) beat.insert(id);
  EXPECT_TRUE(unfinished.count("combo")) << r.dump(1);
  for (const auto& c : r["candidates"]) {
    const std::string id = c["id"].get<std::string>();
    EXPECT_FALSE(c.contains("profile_skipped")) << c.dump(1);
    // A fit that beats the baseline is profiled (with the full run's profile) or unfinished.
    if (beat.count(id) && !unfinished.count(id)) {
      EXPECT_EQ(c["profile"].dump(), by_id[id]["profile"].dump()) << id;
    }
  }
  for (const char* id : {"delay", "quad"}) EXPECT_TRUE(unfinished.count(id)) << id << ": " << r.dump(1);
  // Everything before the profiles was read back: the fits are the full run's.
  EXPECT_EQ(r["multi_start"]["fit_runs"], full["multi_start"]["fit_runs"]);

  // A fit stopped before its profile (offset's runs not journaled; it does not beat the baseline):
  // the rounds settle on the drag as before, and the skips say that the drag is only the best of
  // the finished fits. Quad, skipped by the held-out rule, is not the drag's rival, but a fit not
  // finished (of unknown BIC) could have been named with quad as its rival; the delay, by the BIC
  // rule, can be neither whatever the fit not finished gives.
  ASSERT_FALSE(by_id["offset"]["beats_baseline"].get<bool>());
  std::map<std::string, nlohmann::json> no_offset;
  for (const auto& [key, s] : recorded)
    if (key.find("x.offset.enabled") == std::string::npos) no_offset.emplace(key, s);
  limited.journaled = std::make_shared<const std::map<std::string, nlohmann::json>>(no_offset);
  const auto f = explain(k.data, k.lib, limited, with_combo);
  EXPECT_EQ(f["cause"], "incomplete") << f.dump(1);
  EXPECT_EQ(f["provisional_cause"], "ambiguous");
  ASSERT_EQ(f["incomplete_candidates"].size(), 1u);
  EXPECT_EQ(f["incomplete_candidates"][0], "offset");
  std::map<std::string, std::string> why;
  for (const auto& c : f["candidates"])
    if (c.contains("profile_skipped")) why[c["id"].get<std::string>()] = c["profile_skipped"].get<std::string>();
  ASSERT_EQ(why.size(), 2u) << f.dump(1);
  EXPECT_EQ(why["quad"].rfind("held-out cost ", 0), 0u) << why["quad"];
  EXPECT_NE(why["quad"].find("above the best eligible finished fit's"), std::string::npos) << why["quad"];
  EXPECT_EQ(why["quad"].find("cannot be named or a rival"), std::string::npos) << why["quad"];
  EXPECT_NE(why["quad"].find("cannot be named or be drag's rival; it could be the rival of a fit not finished"),
            std::string::npos)
      << why["quad"];
  EXPECT_EQ(why["delay"].rfind("bic ", 0), 0u) << why["delay"];
  EXPECT_NE(why["delay"].find("(drag): cannot be named or a rival, whatever the fits not finished would give"),
            std::string::npos)
      << why["delay"];
}

// The held-out rule's paired difference (docs/explain.md step 4) by hand: za = (1, 2, 0, -1), zb =
// (0, 1, 1, -1): d = za^2 - zb^2 = (1, 3, -1, 0), sum 3; za - zb = (1, 1, -1, 0), se = 2 sqrt(3);
// the sample se: d's mean 0.75, squared deviations 0.0625 + 5.0625 + 3.0625 + 0.5625 = 8.75,
// sqrt(4 x 8.75 / 3).
TEST(ExplainHeldOut, ThePairedDifferenceAndItsStandardErrorsByHand) {
  const PairedDifference p = paired_difference({1, 2, 0, -1}, {0, 1, 1, -1});
  EXPECT_DOUBLE_EQ(p.difference, 3.0);
  EXPECT_DOUBLE_EQ(p.se, 2.0 * std::sqrt(3.0));
  EXPECT_DOUBLE_EQ(p.sample_se, std::sqrt(4.0 * 8.75 / 3.0));
  const PairedDifference same = paired_difference({0.5, -2}, {0.5, -2});  // one model twice: no noise in D
  EXPECT_EQ(same.difference, 0.0);
  EXPECT_EQ(same.se, 0.0);
  EXPECT_THROW(paired_difference({1, 2}, {1, 2, 3}), std::invalid_argument);
  EXPECT_THROW(paired_difference({1}, {1}), std::invalid_argument);
}

// The spread of a fold's held-out cost over the points its refit could have picked (docs/explain.md
// "Fold refits: the pick's noise"), by hand. Two points 2 apart in training cost: weights 1 and e^-1,
// variance w1 w2 (h1 - h2)^2 / (w1 + w2)^2 = 100 e^-1 / (1 + e^-1)^2 = 19.66, Kish (1 + e^-1)^2 /
// (1 + e^-2) = 1.648. Equal training costs: the plain (population) variance. A point 60 out in
// training cost counts for nothing; one point: no spread.
TEST(ExplainHeldOut, ThePickVarianceByHand) {
  const double e1 = std::exp(-1.0);
  const PickVariance two = pick_variance({5, 7}, {10, 20});
  EXPECT_NEAR(two.variance, 100 * e1 / ((1 + e1) * (1 + e1)), 1e-12);
  EXPECT_NEAR(two.effective_points, (1 + e1) * (1 + e1) / (1 + e1 * e1), 1e-12);
  EXPECT_NEAR(pick_variance({7, 5}, {20, 10}).variance, two.variance, 1e-12) << "the order does not matter";
  EXPECT_NEAR(pick_variance({2000, 2002}, {10, 20}).variance, two.variance, 1e-12) << "weights relative to c_min";
  const PickVariance flat = pick_variance({3, 3, 3}, {1, 2, 3});
  EXPECT_NEAR(flat.variance, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(flat.effective_points, 3.0, 1e-12);
  EXPECT_LT(pick_variance({3, 63}, {1, 1001}).variance, 1e-6) << "a point far out in training cost";
  const PickVariance one = pick_variance({4}, {9});
  EXPECT_EQ(one.variance, 0.0);
  EXPECT_EQ(one.effective_points, 1.0);
  EXPECT_THROW(pick_variance({}, {}), std::invalid_argument);
  EXPECT_THROW(pick_variance({1, 2}, {1}), std::invalid_argument);
  EXPECT_THROW(pick_variance({1, std::nan("")}, {1, 2}), std::invalid_argument);
}

// The held-out need of a linear model (docs/explain.md "Detection limits"): G = holdout_sd SE at
// D = G, SE = sqrt(4 G + V). No pick noise: 4 holdout_sd^2 = 16; V = 48: 8 + sqrt(64 + 192) = 24
// (sqrt(4 * 24 + 48) = 12, 2 * 12 = 24).
TEST(ExplainHeldOut, TheHeldOutNeedSolvesTheRuleAtItsEdge) {
  EXPECT_DOUBLE_EQ(holdout_need(2.0, 0.0), 16.0);
  EXPECT_DOUBLE_EQ(holdout_need(2.0, 48.0), 24.0);
  EXPECT_DOUBLE_EQ(holdout_need(0.0, 48.0), 0.0);
  for (double v : {0.0, 3.0, 1e4}) {
    const double g = holdout_need(1.5, v);
    EXPECT_NEAR(g, 1.5 * std::sqrt(4 * g + v), 1e-9 * g) << v;
  }
  EXPECT_THROW(holdout_need(2.0, -1.0), std::invalid_argument);
  EXPECT_THROW(holdout_need(-2.0, 1.0), std::invalid_argument);
  EXPECT_THROW(holdout_need(2.0, std::nan("")), std::invalid_argument);
}

// The rule's SE adds the two models' pick variances to the measurement's: measurement 12 (the
// pairs above), picks 3 + 4.
TEST(ExplainHeldOut, ThePickVariancesAddToTheMeasurementVariance) {
  const std::vector<double> za{1, 2, 0, -1}, zb{0, 1, 1, -1};
  const PairedDifference p = paired_difference(za, zb, 3.0, 4.0);
  EXPECT_DOUBLE_EQ(p.difference, 3.0);
  EXPECT_DOUBLE_EQ(p.measurement_se, 2.0 * std::sqrt(3.0));
  EXPECT_DOUBLE_EQ(p.pick_se, std::sqrt(7.0));
  EXPECT_DOUBLE_EQ(p.se, std::sqrt(12.0 + 7.0));
  EXPECT_DOUBLE_EQ(paired_difference(za, zb).se, 2.0 * std::sqrt(3.0)) << "no pick variance: the measurement's";
  EXPECT_THROW(paired_difference(za, zb, -1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(paired_difference(za, zb, 0.0, std::nan("")), std::invalid_argument);
  EXPECT_THROW(paired_difference(za, zb, std::numeric_limits<double>::infinity(), 0.0), std::invalid_argument);
}

// Every model's held-out z-scores, in the order of holdout_observations: their squares add up to its
// held-out cost, and holdout_paired_baseline is paired_difference(baseline, it).
TEST(ExplainHeldOut, TheReportCarriesEveryModelsHeldOutZScores) {
  const MeasuredData data = measure({{"x.drag.enabled", true}, {"x.drag.a", 0.4}});
  const auto r = explain(data, library(), settings(), analytic);
  ASSERT_EQ(r["holdout_observations"].size(), 9u);
  EXPECT_EQ(r["holdout_observations"][4].dump(), R"(["c2","bounce"])");
  EXPECT_EQ(
      r["criteria"]["holdout_rule"],
      "paired: D > max(holdout_sd SE, floor), SE = sqrt(4 sum (za_i - zb_i)^2 + va + vb), va, vb the models' fold "
      "picks' held-out cost variances, floor = 2 folds kFoldSweepTol (0.1)");
  EXPECT_NEAR(r["criteria"]["holdout_floor"].get<double>(), 2.0 * r["criteria"]["folds"].get<double>() * 0.1, 1e-12);
  const std::vector<double> zb = r["baseline"]["holdout_z"].get<std::vector<double>>();
  ASSERT_EQ(zb.size(), 9u);
  // A model's pick variance is its folds' added up; each fold's from 1 to all of its points.
  const auto pick_var = [](const nlohmann::ordered_json& m) {
    double sum = 0;
    for (const auto& f : m["fold_refits"]) {
      const double sd = f["holdout_pick_sd"].get<double>();
      EXPECT_GE(sd, 0.0);
      sum += sd * sd;
      EXPECT_GE(f["pick_effective_points"].get<double>(), 1.0 - 1e-12) << f.dump();
      EXPECT_LE(f["pick_effective_points"].get<double>(), f["pick_points"].get<double>() + 1e-12) << f.dump();
    }
    EXPECT_NEAR(m["holdout_pick_var"].get<double>(), sum, 1e-9 * (1 + sum)) << m.dump();
    return m["holdout_pick_var"].get<double>();
  };
  const double vb = pick_var(r["baseline"]);
  int with_pick = 0;
  for (const auto& c : r["candidates"]) {
    const std::vector<double> z = c["holdout_z"].get<std::vector<double>>();
    const double v = pick_var(c);
    ASSERT_EQ(z.size(), 9u);
    double sum = 0;
    for (double zi : z) sum += zi * zi;
    EXPECT_NEAR(sum, c["holdout_cost"].get<double>(), 1e-9);
    // The report's paired statistics against the baseline, computed here by hand from holdout_z.
    double d = 0, dz2 = 0;
    const double pick = vb + v;
    std::vector<double> di;
    for (std::size_t i = 0; i < z.size(); ++i) {
      di.push_back(zb[i] * zb[i] - z[i] * z[i]);
      d += di.back();
      dz2 += (zb[i] - z[i]) * (zb[i] - z[i]);
    }
    with_pick += pick > 0;
    const double se = std::sqrt(4 * dz2 + pick);
    double ss = 0;
    for (double dd : di) ss += (dd - d / 9.0) * (dd - d / 9.0);
    const auto& pb = c["holdout_paired_baseline"];
    const double tol = 1e-9 * (1.0 + std::abs(d));
    EXPECT_NEAR(pb["difference"].get<double>(), d, tol) << c["id"];
    EXPECT_NEAR(pb["difference"].get<double>(), r["baseline"]["holdout_cost"].get<double>() - sum, tol) << c["id"];
    EXPECT_NEAR(pb["measurement_se"].get<double>(), 2.0 * std::sqrt(dz2), 1e-9) << c["id"];
    EXPECT_NEAR(pb["pick_se"].get<double>(), std::sqrt(pick), 1e-9) << c["id"];
    EXPECT_NEAR(pb["se"].get<double>(), se, 1e-9) << c["id"];
    EXPECT_NEAR(pb["sample_se"].get<double>(), std::sqrt(9.0 * ss / 8.0), 1e-9) << c["id"];
    if (se > 0)
      EXPECT_NEAR(pb["ratio"].get<double>(), d / se, 1e-9) << c["id"];
    else
      EXPECT_TRUE(pb["ratio"].is_null()) << c["id"];
  }
  // The fold refits' pools hold points of near-equal training cost whose held-out predictions
  // differ: the picks' variance is not zero everywhere.
  EXPECT_GT(with_pick, 0);
  // The drag's gain, 214.5 over 9 observations seen in 3 (speed): 7.4 measurement SE. The sample SE
  // (125.4) also counts the spread of the gain over the observations, and would not pass it.
  const auto& drag = r["candidates"][0]["holdout_paired_baseline"];
  EXPECT_GT(drag["ratio"].get<double>(), 2.0);
  EXPECT_LT(drag["difference"].get<double>() / drag["sample_se"].get<double>(), 2.0);
  EXPECT_EQ(r["cause"], "drag");
}

// Where the old margin and the paired rule disagree: with holdout_sd 2.5, quad (the combo case) is
// 16.1 worse than the drag held out, beyond the old margin 2 sqrt(2 n) = 8.49 (not a rival then) but
// within 2.5 paired standard errors (SE 10.59: 7.44 the measurement's, 7.54 the fold picks'): a
// rival now, and the answer lists it.
TEST(ExplainHeldOut, AFitWorseThanTheOldMarginButWithinTheNoiseIsARival) {
  ComboCase k;
  k.st.holdout_sd = 2.5;
  const auto r = explain(k.data, k.lib, k.st, with_combo);
  ASSERT_EQ(r["cause"], "ambiguous") << r.dump(1);
  std::set<std::string> listed;
  for (const auto& id : r["ambiguous"]) listed.insert(id.get<std::string>());
  EXPECT_EQ(listed, (std::set<std::string>{"drag", "twin", "quad"}));
  const auto& quad = r["candidates"][5];
  ASSERT_EQ(quad["id"], "quad");
  const auto& pb = quad["holdout_paired_best"];
  EXPECT_EQ(pb["best"], "drag");
  EXPECT_GT(pb["difference"].get<double>(), 2.0 * std::sqrt(2.0 * 9.0)) << "beyond the old margin";
  EXPECT_LT(pb["difference"].get<double>(), 2.5 * pb["se"].get<double>()) << "within the noise";
  EXPECT_GT(pb["ratio"].get<double>(), ComboCase().st.holdout_sd) << "so ComboCase's holdout_sd keeps it out";
  // Measured 2026-12-25: pins the fold picks' variances end to end (their inputs: each point's fold
  // training and held-out costs, every fold counted).
  EXPECT_NEAR(pb["measurement_se"].get<double>(), 7.442, 0.01) << pb.dump();
  EXPECT_NEAR(pb["pick_se"].get<double>(), 7.535, 0.01) << pb.dump();
}

// The floor: two near-identical models differ by many SE for a tiny D. A gain of 0.3 with SE 0.01
// (30 SE) is below what 3 fold refits resolve, 2 x 3 x kFoldSweepTol = 0.6: not a gain; the
// same with D 0.7 is; a large SE still decides when it is above the floor.
TEST(ExplainHeldOut, ATinyDifferenceBelowTheFloorIsNotAGainHowEverManySE) {
  EXPECT_DOUBLE_EQ(holdout_floor(3), 0.6);
  EXPECT_DOUBLE_EQ(holdout_floor(5), 1.0);
  PairedDifference p;
  p.difference = 0.3;
  p.se = 0.01;
  EXPECT_GT(p.difference / p.se, 2.0 * 10) << "many SE";
  EXPECT_FALSE(holdout_gain(p, 2.0, holdout_floor(3)));
  EXPECT_TRUE(holdout_gain(p, 2.0, 0.0)) << "without the floor the noise SE alone would pass it";
  p.difference = 0.7;
  EXPECT_TRUE(holdout_gain(p, 2.0, holdout_floor(3)));
  p.difference = 5.0;
  p.se = 3.0;
  EXPECT_FALSE(holdout_gain(p, 2.0, holdout_floor(3))) << "5 < 2 SE = 6";
  // From z-scores: two models that differ by 0.01 sigma in one observation, at z 15 there.
  const std::vector<double> za{15.0, 0.5, -0.3}, zb{14.99, 0.5, -0.3};
  const PairedDifference q = paired_difference(za, zb);
  EXPECT_NEAR(q.difference, 0.2999, 1e-9);
  EXPECT_NEAR(q.se, 0.02, 1e-12);
  EXPECT_FALSE(holdout_gain(q, 2.0, holdout_floor(3)));
}

// q 1.4 (nothing hidden) moves speed exactly as a drag of 0.4 does at c = 1, 2, 3: the shift of q
// and the drag fit alike, so the answer is ambiguous between them, and c = 5 separates them.
TEST(ExplainNuisance, AShiftThatFitsLikeACandidateMakesItAmbiguous) {
  const MeasuredData data = measure({{"q", 1.4}});
  ExplainSettings st = settings();
  st.nuisance_shifts.push_back({"q", "-", 0.5, 1.5, false, 1.0});
  for (double c : {1.0, 3.0, 5.0}) st.proposals.push_back({{"c", c}});
  const auto r = explain(data, library(), st, analytic);
  ASSERT_EQ(r["cause"], "ambiguous") << r.dump(1);
  std::vector<std::string> ids;
  for (const auto& id : r["ambiguous"]) ids.push_back(id.get<std::string>());
  EXPECT_EQ(ids.size(), 2u);
  EXPECT_NE(std::find(ids.begin(), ids.end(), "drag"), ids.end());
  EXPECT_NE(std::find(ids.begin(), ids.end(), "shift:q"), ids.end());
  EXPECT_EQ(r["separating_experiment"]["conditions"]["c"], 5.0);
  ASSERT_EQ(r["nuisance_shifts"].size(), 1u);
  EXPECT_NEAR(r["nuisance_shifts"][0]["params"]["q"].get<double>(), 1.4, 0.04);
  EXPECT_TRUE(r["extended_sets"].empty()) << "an ambiguous answer extends nothing";
}

// Measured at c = 1, 2, 5, the drag cannot mimic q (h(5) = 0): the shift alone explains the data,
// the answer is none (no missing physics) and the report names the shift.
TEST(ExplainNuisance, AShiftThatFitsBestAnswersNoneAndSaysSo) {
  const MeasuredData data = measure({{"q", 1.4}}, analytic, {1.0, 2.0, 5.0});
  ExplainSettings st = settings();
  st.nuisance_shifts.push_back({"q", "-", 0.5, 1.5, false, 1.0});
  const auto r = explain(data, library(), st, analytic);
  EXPECT_EQ(r["cause"], "none") << r.dump(1);
  ASSERT_TRUE(r["nuisance_shift"].is_object()) << r.dump(1);
  EXPECT_EQ(r["nuisance_shift"]["id"], "shift:q");
  EXPECT_NEAR(r["nuisance_shift"]["params"]["q"].get<double>(), 1.4, 0.04);
  EXPECT_TRUE(r["nuisance_shifts"][0]["beats_baseline"].get<bool>());
  EXPECT_TRUE(r["extended_sets"].empty()) << "a shift is no missing physics: the design is not extended";
}

TEST(Explain, RefusesANegativeOrNonFiniteTimeLimit) {
  const MeasuredData data = measure({});
  for (double t : {-1.0, std::numeric_limits<double>::infinity(), std::nan("")}) {
    ExplainSettings st = settings();
    st.max_time_s = t;
    EXPECT_THROW(explain(data, library(), st, analytic), InputError) << t;
  }
}

TEST(Explain, RefusesASingleExperiment) {
  MeasuredData data = measure({});
  data.experiments.resize(1);
  EXPECT_THROW(explain(data, library(), settings(), analytic), InputError);
}

// The run journal's hooks (docs/explain.md "Journal and resume"): a report minus what depends on
// the invocation (wall times; how many runs were read back or simulated).
nlohmann::ordered_json invocation_free(nlohmann::ordered_json r) {
  for (const char* k : {"elapsed_s", "run_seconds_by_phase", "runs_journaled", "runs_simulated"}) r.erase(k);
  return r;
}

// The analytic model, refusing (as the simulator refuses a point it cannot run) every drag above
// 0.9: the journal must carry refusals too.
nlohmann::json refusing(const Sets& sets) {
  for (const auto& [p, v] : sets)
    if (p == "x.drag.a" && v.get<double>() > 0.9) throw InputError("model", p, "refused above 0.9");
  return analytic(sets);
}

struct Recorder {  // an in-memory journal: what on_run was given
  std::mutex mu;
  std::map<std::string, nlohmann::json> runs;
  int duplicates = 0;
  void hook(ExplainSettings& st) {
    st.on_run = [this](const std::string& key, const nlohmann::json& s, bool refused) {
      std::lock_guard<std::mutex> lock(mu);
      EXPECT_EQ(refused, s.value("status", "") == "refused");
      if (!runs.emplace(key, s).second) ++duplicates;
    };
  }
};

ExplainSettings journal_settings() {
  ExplainSettings st = settings();
  st.uncertain.push_back({"p", "-", 0.8, 1.2, false, 1.0});
  for (double c : {1.0, 4.0}) st.proposals.push_back({{"c", c}});
  st.jobs = 2;
  return st;
}

// Every simulated point reaches on_run once; given all of them back, an explain simulates nothing
// and reports the same, its runs (and runs_by_phase, refused_runs) counted as if simulated.
TEST(ExplainJournal, EveryRunIsRecordedOnceAndAFullJournalSimulatesNothing) {
  const MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}});
  ExplainSettings st = journal_settings();
  Recorder rec;
  rec.hook(st);
  const auto a = explain(data, library(), st, refusing);
  ASSERT_GT(a["refused_runs"].get<long>(), 0) << "the premise: some points are refused";
  EXPECT_EQ(rec.duplicates, 0);
  EXPECT_EQ(static_cast<long>(rec.runs.size()), a["runs"].get<long>());
  EXPECT_EQ(a["runs_journaled"], 0);
  EXPECT_EQ(a["runs_simulated"], a["runs"]);
  ExplainSettings again = journal_settings();
  again.journaled = std::make_shared<const std::map<std::string, nlohmann::json>>(rec.runs);
  std::atomic<int> calls{0};
  const SummaryFn counted = [&](const Sets& s) {
    ++calls;
    return refusing(s);
  };
  const auto b = explain(data, library(), again, counted);
  EXPECT_EQ(calls.load(), 0);
  EXPECT_EQ(b["runs_journaled"], a["runs"]);
  EXPECT_EQ(b["runs_simulated"], 0);
  EXPECT_EQ(invocation_free(a).dump(), invocation_free(b).dump());
  EXPECT_EQ(a["cause"], "offset");
}

// An explain that dies after K simulations (the model throws: nothing after it is recorded) and is
// rerun with what it recorded reports what an uninterrupted one does, simulating only the rest; so
// does one stopped by its time limit. Neither resumed run simulates a recorded point again.
TEST(ExplainJournal, AnInterruptedRunResumedReportsWhatAnUninterruptedOneDoes) {
  const MeasuredData data = measure({{"x.offset.enabled", true}, {"x.offset.d", -0.3}});
  const auto full = explain(data, library(), journal_settings(), refusing);
  const long runs = full["runs"].get<long>();
  ASSERT_GT(runs, 100);
  const auto resume = [&](const std::map<std::string, nlohmann::json>& recorded) {
    ExplainSettings st = journal_settings();
    st.journaled = std::make_shared<const std::map<std::string, nlohmann::json>>(recorded);
    std::mutex mu;
    int again = 0, calls = 0;
    const SummaryFn counted = [&](const Sets& s) {
      {
        std::lock_guard<std::mutex> lock(mu);
        ++calls;
      }
      return refusing(s);
    };
    st.on_run = [&](const std::string& key, const nlohmann::json&, bool) {
      std::lock_guard<std::mutex> lock(mu);
      again += static_cast<int>(recorded.count(key));
    };
    const auto r = explain(data, library(), st, counted);
    EXPECT_EQ(again, 0) << "a recorded point was simulated again";
    EXPECT_EQ(r["runs_journaled"].get<long>(), static_cast<long>(recorded.size()));
    EXPECT_EQ(r["runs_simulated"].get<long>(), runs - static_cast<long>(recorded.size()));
    EXPECT_EQ(r["runs_simulated"].get<long>(), calls);
    EXPECT_EQ(invocation_free(r).dump(), invocation_free(full).dump());
  };
  {  // a crash after 40 simulations
    ExplainSettings st = journal_settings();
    Recorder rec;
    rec.hook(st);
    std::atomic<int> calls{0};
    const SummaryFn dies = [&](const Sets& s) {
      if (++calls > 40) throw std::runtime_error("killed");
      return refusing(s);
    };
    EXPECT_THROW(explain(data, library(), st, dies), std::runtime_error);
    ASSERT_GE(rec.runs.size(), 39u);
    ASSERT_LE(rec.runs.size(), 40u);
    resume(rec.runs);
  }
  {  // the time limit, at 10 ms a run: the whole explain sleeps runs * 10 ms / 2 threads, at least
     // twice the limit (the premise below), so no machine is fast enough to finish before it
    ExplainSettings st = journal_settings();
    st.max_time_s = 0.1;
    ASSERT_GT(runs * 0.010 / st.jobs, 2 * st.max_time_s) << "the premise: the limit stops the explain";
    Recorder rec;
    rec.hook(st);
    const SummaryFn slow = [](const Sets& s) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      return refusing(s);
    };
    const auto stopped = explain(data, library(), st, slow);
    ASSERT_EQ(stopped["cause"], "incomplete");
    ASSERT_GT(rec.runs.size(), 0u);
    ASSERT_LT(static_cast<long>(rec.runs.size()), runs);
    resume(rec.runs);
  }
}

}  // namespace
}  // namespace sprawl::identify
