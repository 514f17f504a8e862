// The explain workflow (docs/explain.md): from measured data to the missing physics.
//
//   1. residuals of the design against every observation (z-scores);
//   2. the design's uncertain parameters calibrated within their bounds (so that a parameter
//      error is not blamed on missing physics; each is also scanned alone first);
//   3. each candidate extension fitted (its parameters and the uncertain ones, NLopt BOBYQA from
//      the best point of a coarse scan), with its training cost, held-out cost (k-fold over
//      experiments) and BIC, from several starts (the calibrated values, the design's own values), and each nuisance
//      shift (one more design parameter refitted, no missing physics) the same way;
//   4. the cause named by documented thresholds (BIC, held-out cost, and a profile over the
//      magnitude that must exclude its no-effect value), or `none` (possibly with the nuisance
//      shift that explains the data), or `ambiguous` with the experiment that would separate the
//      rivals (candidates or shifts);
//   5. the extended design's overrides; 6. the gain on held-out data.
//
// Pure: the caller passes a function from parameter overrides to a run summary, so this is
// tested on analytic models in microseconds and the CLI wires the simulator in.
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "identify/measured.h"

namespace sprawl::identify {

using Sets = std::vector<std::pair<std::string, nlohmann::json>>;
// One run: the design with `sets` applied (uncertain parameters, a candidate's parameters, an
// experiment's conditions, in that order) -> its summary (metric name -> number; a metric the
// run could not produce is null or absent). Must be thread-safe and deterministic, and sets of
// distinct paths, none inside another, must commute (runs are memoized by the sets sorted by path;
// docs/explain.md "Speed").
using SummaryFn = std::function<nlohmann::json(const Sets& sets)>;

struct FitParam {
  std::string path;
  std::string unit;
  double lo = 0, hi = 1;                                    // bounds
  bool log_scale = false;                                   // search in log(value)
  double start = std::numeric_limits<double>::quiet_NaN();  // first guess (NaN = mid-range)
};

struct Coupled {  // path = factor * value of `of` (a FitParam path)
  std::string path, of;
  double factor = 1;
};

struct Candidate {
  std::string id;
  std::string description;
  std::vector<FitParam> params;
  Sets fixed;  // set with every evaluation, e.g. extensions.<id>.enabled = true
  std::vector<Coupled> coupled;
  // The value of the first parameter (the effect's magnitude) at which the candidate changes
  // nothing against the baseline: 0 for a drag or a delay, 1 for a ratio, +infinity for a
  // stiffness (a rigid part), or the design's own value when the design already enables the
  // candidate. The detection limit is the smallest departure from it the data could detect
  // (docs/explain.md "Detection limits"); NaN = unknown (no limit is computed).
  double baseline_value = 0;
};

struct ExplainSettings {
  std::vector<FitParam> uncertain;  // the design's uncertain parameters (step 2)
  int folds = 0;                    // k of the k-fold held-out cost; 0 = leave one out (at most 5)
  int scan_points = 9;              // coarse scan of a candidate's first parameter before BOBYQA
  // The baseline's calibration scans each uncertain parameter alone from the design's values and
  // fits locally from each scan's best (docs/explain.md "The baseline's calibration: a scan
  // first"); false: one local fit from the design's values (the rule for one parameter until
  // 2026-12-25), which the tests of later stages use to set up a calibration stuck where it started.
  bool baseline_scan = true;
  // Starts of each candidate's joint fit (docs/explain.md "Several starts"), the best kept: 1. the
  // uncertain parameters at their calibrated values, the magnitude at the scan's best; 2. the
  // uncertain parameters at their own values before the calibration (FitParam::start), the
  // magnitude at a scan made there; 3+. the calibrated values with the magnitude at the first
  // scan's other local minima, then its other points, by cost (two grid steps apart). A start
  // identical to an earlier one is skipped. 1 = the single start of before.
  int starts = 2;
  // Nuisance shifts (docs/explain.md "Nuisance shifts"): design parameters, each refitted alone
  // (with the uncertain ones) as a rival explanation without missing physics, id "shift:<path>",
  // its no-effect value FitParam::start (the design's). A shift that fits best answers `none` with
  // `nuisance_shift`; one that fits like a candidate makes the answer `ambiguous`.
  std::vector<FitParam> nuisance_shifts;
  int max_evaluations = 20;  // cost evaluations of one fit (on all experiments)
  // A fold's refit (docs/explain.md "Fold refits"), the same rule for every model whatever its
  // number of free parameters: from the point of the full fit's (scans, starts, descents) of lowest
  // training cost of the fold, sweeps of coordinate descent, each parameter by golden section with
  // at most this many cost evaluations (per parameter per sweep; below 3 no sweep, the fold keeps
  // that start), up to 3 sweeps while one lowers the fold's training cost by > 0.1.
  int fold_max_evaluations = 6;
  // Threads simulating at once: candidates are fitted in parallel, and a cost evaluation shares its
  // experiments with the threads left idle (docs/explain.md "Speed").
  int jobs = 1;
  // Wall-clock limit of the whole explain [s], 0 = none. It is checked before every new
  // simulation (a run under way is never cut short; memoized points are still served): once it
  // has passed, the fits under way stop, and the report says `complete: false`,
  // `time_limit_reached: true`, names the candidates not finished, and claims no cause
  // (`cause: "incomplete"`; `provisional_cause` is what the finished ones alone would say). A run
  // stopped by time is not reproducible (it depends on the machine's speed).
  double max_time_s = 0;
  // Selection thresholds (docs/explain.md): a cause must beat the baseline's BIC by at least
  // `bic_min` (Kass & Raftery's "very strong") and its held-out cost by more than `holdout_sd`
  // standard errors of their paired difference (paired_difference below: the noise of a
  // difference of two models' held-out costs on the same observations); a rival within
  // `ambiguity_bic` of the best BIC that the best does not beat so on held-out cost makes the
  // answer ambiguous.
  // Profiles (docs/explain.md "Profiles"): a fit that beats the baseline is profiled over its
  // magnitude (the cost with the magnitude held at 0, 0.5, 0.8, 1.25 and 2 times the fitted
  // departure and everything else refitted); it is named (or a rival) only when the no-effect
  // value's profile cost is above the lowest by at least bic_min + k ln n, the margin the BIC rule
  // asks of it against the baseline: a candidate whose interval at that level contains the
  // no-effect value is not named (its gain came from refitting the uncertain parameters).
  // Profiled lazily in BIC order, an exact cut: only the fits that could be the best eligible fit
  // or its rival (within ambiguity_bic of it and its held-out cost not worse by more than the
  // paired rule's margin, holdout_gain in explain.cpp); the
  // others are reported with `profile: null` and `profile_skipped` (the reason). A profile the
  // time limit stops ends the rounds: the fits not yet settled are unfinished, none skipped.
  double bic_min = 10.0;
  double holdout_sd = 2.0;
  double ambiguity_bic = 6.0;
  // Profile every fit that beats the baseline (the behaviour before the lazy cut; the reference its
  // exactness is tested against): the same answer, more runs. Reported as
  // `multi_start.profile_every_fit`; not a CLI flag.
  bool profile_every_fit = false;
  // Experiments proposed to separate ambiguous candidates: condition sets tried on each rival's
  // fitted model (empty = the measured experiments' conditions).
  // The same proposals are ranked, for each candidate not detected, by the detection limit they
  // would give (docs/explain.md "The next experiment").
  std::vector<Sets> proposals;
  // Detection limits: the first probe of a candidate's magnitude is this fraction of its bounds'
  // range away from its baseline_value (of the decades for a log-scale parameter; the stiffest
  // bound for a baseline at infinity); an uncertain parameter's probe is half of it.
  double probe_fraction = 0.1;
  // The run journal (docs/explain.md "Journal and resume"), owned by the caller: the memo starts
  // with `journaled` (memo key -> summary, a refused point as {"status": "refused",
  // "failure_reason"}), and every point simulated here goes to `on_run` (its memo key, the
  // summary, refused or not) before it is served. A journaled point is served like a memoized one
  // (also after the time limit) and counted in `runs` and `runs_by_phase` where it is first used,
  // as if it had been simulated there, so that a resumed explain reports what an uninterrupted one
  // does; `runs_journaled` counts them. on_run is called from worker threads (it must be
  // thread-safe); what it throws ends the explain.
  std::shared_ptr<const std::map<std::string, nlohmann::json>> journaled;
  std::function<void(const std::string& key, const nlohmann::json& summary, bool refused)> on_run;
};

using ExplainProgress = std::function<void(const std::string& line)>;

// The paired difference of two models' held-out costs on the same observations (docs/explain.md
// step 4, "The held-out rule"), from their held-out z-scores za, zb (each observation held out
// once, by a fold that did not fit it): difference = sum_i (za_i^2 - zb_i^2). Its standard error
// under the measurement noise *conditional on the fold predictions*: treating an observation's
// held-out predictions as fixed, za_i^2 - zb_i^2 = (za_i - zb_i)(za_i + zb_i) is linear in its noise
// eps_i (unit variance in z) with slope -2 (za_i - zb_i), so measurement_se = 2 sqrt(sum_i (za_i -
// zb_i)^2). That is exact only when the predictions do not use the held-out observation, i.e. when
// the fold refit converged: a refit that did not move leaves the full fit's prediction, whose residual
// is the observation's own training residual (in the 2026-12-24 reruns 220 of 297 fold refits did
// not move). It ignores the predictions' own variance from the training noise (the pick variances
// below estimate the part the fold refits' picks give it) and the correlation
// that shared training noise gives the two models' predictions, and treats an experiment's
// observables as independent; with kMissingZ terms (a metric missing) no Gaussian claim applies.
// sample_se = sqrt(n) sd(d_i) (sample sd, n - 1), Vuong's (1989) paired statistic and the
// "one standard error" of cross-validation, which treats the d_i as draws of one distribution and
// so also counts the spread of their means (an effect seen in a few observations): reported, not
// used (docs/explain.md, "The held-out rule, measured"). Throws std::invalid_argument for sizes
// that differ or fewer than 2 observations.
//
// With the two models' pick variances (pick_var_a, pick_var_b: each model's fold refits' picks'
// variances of their held-out costs added up over the folds, docs/explain.md "Fold refits: the
// pick's noise"; chi-square units squared) the rule's se adds them as independent of each other
// and of the measurement noise: se = sqrt(measurement_se^2 + pick_se^2), pick_se^2 = pick_var_a +
// pick_var_b.
struct PairedDifference {
  double difference = 0;      // sum_i (za_i^2 - zb_i^2)
  double measurement_se = 0;  // 2 sqrt(sum_i (za_i - zb_i)^2): the measurement noise's
  double pick_se = 0;         // sqrt(pick_var_a + pick_var_b): the fold picks'
  double se = 0;              // sqrt(measurement_se^2 + pick_se^2): the rule's
  double sample_se = 0;       // sqrt(n) sd(za_i^2 - zb_i^2)
};
// Throws std::invalid_argument also for a pick variance negative or not finite.
PairedDifference paired_difference(const std::vector<double>& za, const std::vector<double>& zb, double pick_var_a = 0,
                                   double pick_var_b = 0);

// The spread of a fold's held-out cost over the points its refit could have picked
// (docs/explain.md "Fold refits: the pick's noise"): each point j (its fold training chi-square
// c_j and held-out cost h_j) weighted by the fold's training likelihood w_j = exp(-(c_j - c_min) / 2),
// variance = sum w_j (h_j - hbar)^2 / sum w_j about the weighted mean hbar (no small-sample
// correction: with few effective points it is too small, and a correction would let a point far
// out in training cost with a tiny weight set it), effective_points = (sum w)^2 / sum w^2 (Kish).
// Throws std::invalid_argument for no points, sizes that differ or a cost not finite.
struct PickVariance {
  double variance = 0, effective_points = 1;
};
PickVariance pick_variance(const std::vector<double>& train_costs, const std::vector<double>& holdout_costs);

// The chi-square drop G at which a linear model's held-out gain D = G passes the paired rule, D >
// holdout_sd SE with SE = sqrt(4 G + pick_var) (measurement part 2 sqrt(G), docs/explain.md
// "Detection limits"; pick_var the two models' pick variances): G = 2 h^2 + sqrt(4 h^4 + h^2 pick_var),
// h = holdout_sd; 4 h^2 with no pick noise. Throws std::invalid_argument for a negative or non-finite
// argument.
double holdout_need(double holdout_sd, double pick_var);

// The held-out rule's floor in chi-square units, an estimate of what the fold refits resolve: a
// fold's refit stops when a sweep lowers its training cost by at most kFoldSweepTol (0.1), so a
// difference of two models' held-out costs, each a sum over n_folds folds, is taken as resolved to
// no better than 2 n_folds kFoldSweepTol (0.6 for 3 folds). Not a bound: a refit also stops after
// kFoldMaxSweeps sweeps while still improving, or never sweeps (fewer than 3 evaluations per
// parameter), and the tolerance limits the last sweep's drop in training cost, not the distance to
// the optimum nor the held-out cost (an unmoved refit's bias is not bounded by it).
double holdout_floor(std::size_t n_folds);

// The one paired-difference decision (beats-baseline and the rivals' rule): the first model's
// held-out cost is lower by D = p.difference > max(holdout_sd p.se, min_difference), min_difference
// being holdout_floor(n_folds).
bool holdout_gain(const PairedDifference& p, double holdout_sd, double min_difference);

// The report of docs/architecture.md "Explain report": baseline {cost, residuals, calibrated, holdout_cost,
// holdout_z, bic}, holdout_observations (the order of every holdout_z: [experiment id, observable]),
// candidates [{id, params, train_cost, holdout_cost, holdout_z, holdout_paired_baseline, holdout_paired_best,
// bic, ...}], cause, ambiguous,
// separating_experiment, extended_sets, extended_residuals, gain {holdout_cost_before, holdout_cost_after, reduction},
// runs, runs_by_phase (phase -> simulations; they add up to runs), runs_journaled (of runs, the
// points read back from ExplainSettings::journaled), runs_simulated (runs - runs_journaled), run_seconds_by_phase
// (phase -> seconds spent in its simulations, summed over threads: not reproducible), refused_runs, first_refusal,
// complete, time_limit_s, time_limit_reached, incomplete_candidates, elapsed_s. Every candidate also has
// `detection_limit` (the smallest magnitude the experiments and sigmas would detect by the rules above, linearized, the
// held-out need with the fits' pick variances measured on these data; or
// null with `detection_limit_reason`) and, when it is neither the cause nor ambiguous, `next_experiment` (the proposal
// that lowers that limit most); `detection_limits` sums up their rule and runs. Every fitted candidate has `starts`
// (label, start, train_cost, evaluations, best), as the baseline has (with its evaluations), and, when it beats the
// baseline, `profile` (points, null_cost: the lower of null_refit_cost and the baseline's cost when the no-effect model
// is the baseline's, null_cost_from_baseline, interval at the naming level, interval_95, contains_null) and
// `named_eligible`, or, when no profile of it could change the answer,
// `profile: null`, `named_eligible: null` and `profile_skipped` (why); the nuisance shifts are in `nuisance_shifts`
// (same fields, no limits), the best one in `nuisance_shift` when it alone explains the data; `multi_start` has the
// starts setting, the fit and profile runs and the fits profiled and skipped. When the time limit stops the baseline's
// own calibration, the report has only the baseline's counts, `cause: "incomplete"`, every candidate in
// `incomplete_candidates`, empty `extended_sets` and a null `gain`.
nlohmann::ordered_json explain(const MeasuredData& data, const std::vector<Candidate>& candidates,
                               const ExplainSettings& settings, const SummaryFn& run,
                               const ExplainProgress& progress = {});

}  // namespace sprawl::identify
