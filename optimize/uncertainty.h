// Robust design: an optimize spec's "uncertainty" section, its seeded samples and the robust
// statistics of one candidate (docs/optimize.md, "Robust design").
//
//   "uncertainty": {"parameters": [{"path": "contact.friction.v_t", "distribution": "uniform",
//                                   "bounds": [0.95, 1.15], "unit": "m/s"},
//                                  {"path": "pneumatics.tau", "distribution": "normal",
//                                   "mean": 0.028, "sd": 0.001, "unit": "s"}],
//                   "samples": 8,             required, >= 1
//                   "seed": 7,                optional, integer >= 0 [the spec's seed]
//                   "fresh_samples": 50,      optional, >= 1 [50]: the re-evaluation after the search
//                   "validation_samples": 30} optional, >= 1 [none]: the check of the chosen point
//                                             on independent samples (below); needs a stable_fraction
//                                             "min" constraint
//
// Without "parameters" the list is default_uncertainty(design): the parameters the joint calibration
// could not pin down (docs/calibration.md, data/calibration/joint_sensitivity.json; the reasons are
// in docs/optimize.md), each uniform over an interval placed around the base design's own value by
// the calibration's offsets (default_uncertainty_offsets), so the design being optimized is always inside.
// An explicit parameter whose interval (a uniform's bounds, a normal's mean +- 3 sd) excludes the
// design's value is accepted with a warning (Uncertainty::warnings: printed on stderr by `sprawl
// optimize` and listed in result.json's "warnings"). A normal is truncated to the parameter's valid range
// (core/scenario_io.h's ParamInfo::range) when it has one: values are drawn again until one falls inside. It is refused
// when its mean is outside that range, or when more than 10 % of its mass is (the truncated
// distribution would no longer be the one written: its mean moves by 0.2 sd or more), and on an integer, bool or choice
// parameter. A uniform's bounds must lie inside the range. A path may not also be a variable, a coupled path or a
// base.set path (one value per run).
//
// Samples (common random numbers): sample i draws its values, parameter by parameter in list order,
// from doe::SplitMix64(doe::run_seed(stream, i)); the search's stream is the section's seed, the
// re-evaluation's is fresh_stream(seed) and the validation's validation_stream(seed), three
// different streams, so neither the fresh nor the validation samples are ever the search's. Sample i
// does not depend on how many are drawn or on --jobs. Every candidate is evaluated on the same
// samples: its nominal run (the design point as the spec builds it) and one run per sample (the
// same request with the sample's values set, seed doe::run_seed(candidate seed, i + 1)).
//
// A candidate's record (robust_record): the nominal run's status, failure reason and responses,
// plus
//   stable_fraction    samples that are stable / samples; stable = status ok and "period1" true
//                      (core/metrics.h: period1_residual <= period1_tol, the project's one
//                      period-1 criterion; a nose dive, flip, backward run or stall is a status,
//                      so is excluded)
//   stable_fraction_lower  only when Uncertainty::confidence c > 0 (a stable_fraction constraint
//                      with "confidence", optimize/spec.h): the one-sided Clopper-Pearson lower
//                      confidence bound at level c of the stable fraction, k stable of N
//   <R>_mean, <R>_q<q> the mean and the q-quantile (linear interpolation between order
//                      statistics, numpy's default) of the objective response R over the samples;
//                      a sample that did not run ok counts 0 (a robot that fell over goes nowhere)
//   samples            [{"at": {path: value}, "status", <R>, "period1_residual", "stable"}, ...]
// so the journal line of a candidate holds every sample's value and verdict. Constraints on any
// other response apply to the nominal run.
//
// Validation (validation_samples M): a per-candidate bound does not cover the many candidates a
// search tries; the best of many shows its luck (winner's curse: a pocket of true fraction 0.88
// shows 20 of 20 with chance 0.08 per candidate, and a refinement tries a dozen). So after the
// search the feasible candidates are taken best first; each is run on the M validation samples
// (its nominal run again and one run per sample, seed doe::run_seed(candidate seed,
// kValidationSeedTag) for the nominal and run_seed of that for sample i + 1) and judged by the
// spec's stable_fraction constraints on them (the same confidence rule); the first that holds
// there is the optimum, the ones before it are recorded as failing validation (their history
// row says why). Validations are journaled (key "validation:" + the point's key) and replayed on
// resume; they run after every search, in rank order, so they are identical across --jobs. A
// validation not journaled is not started after the deadline (max_time_s): then no point is
// validated and the result says "validation incomplete".
// Family-wise: a candidate whose true stable fraction is below the bound passes one validation
// with probability at most 1 - c. Validation goes on until one passes, so any of the F feasible
// candidates could have been validated and chosen, not only the V made: the chance that the
// optimum's true fraction is below the bound is at most min(1, F (1 - c)) (Bonferroni over the
// F; V (1 - c) would count only the validations this sample path happened to make).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scenario.h"
#include "doe/runner.h"

namespace sprawl::opt {

struct UncertainParameter {
  std::string path;
  std::string distribution;  // "normal" | "uniform"
  std::string unit;
  double mean = 0, sd = 0;  // normal
  double lo = 0, hi = 0;    // uniform: its bounds; normal: the valid range it is truncated to (may be +-1e300)
  bool lo_open = false, hi_open = false;  // normal: the range's ends are excluded
  bool truncated = false;                 // normal: the range cuts a tail (more than 1e-9 of its mass)
};

struct Uncertainty {
  bool enabled = false;
  bool defaulted = false;  // the parameters are default_uncertainty(the base design)
  std::vector<UncertainParameter> parameters;
  int samples = 0;
  std::uint64_t seed = 1;
  int fresh_samples = 50;
  int validation_samples = 0;         // > 0: the chosen point must hold stable_fraction on these too
  double confidence = 0;              // > 0: records carry stable_fraction_lower at this level
  std::vector<std::string> warnings;  // explicit intervals that exclude the design's nominal value
};

inline constexpr int kDefaultFreshSamples = 50;

// The default list, relative to the design: parameter `path` is uniform over [nominal - below,
// nominal + above] (SI units), nominal the design's value. The offsets are the joint calibration's
// (data/calibration/joint_sensitivity.json: the step at which the cost profile was taken; the
// reasons, and why tau is one-sided, in docs/optimize.md).
struct DefaultUncertain {
  const char* path;
  double below, above;
  const char* unit;
};
const std::vector<DefaultUncertain>& default_uncertainty_offsets();
// The default list placed on `design`. Throws std::invalid_argument (naming the parameter) when an
// interval would leave the parameter's valid range.
std::vector<UncertainParameter> default_uncertainty(const Scenario& design);

// The interval a parameter's values are taken to span: a uniform's bounds, a normal's mean +- 3 sd.
// A warning text when it excludes `nominal` (the design's value), else "" (also for a NaN nominal).
std::string nominal_warning(const UncertainParameter& p, double nominal);

// One-sided Clopper-Pearson lower confidence bound at level c in (0, 1) of a binomial proportion,
// k successes of n (0 <= k <= n, n >= 1): the p at which P(X >= k | n, p) = 1 - c, found by
// bisection on the exact binomial tail; 0 for k = 0, (1 - c)^(1/n) for k = n.
double clopper_pearson_lower(int k, int n, double c);

// samples[i][k]: the value of parameter k in sample i, for i in [0, n), from `stream`.
std::vector<std::vector<double>> draw_samples(const Uncertainty& u, int n, std::uint64_t stream);
// The re-evaluation's stream: never the search's (a different mix of the same seed).
std::uint64_t fresh_stream(std::uint64_t seed);
// The validation's stream: neither the search's nor the fresh one.
std::uint64_t validation_stream(std::uint64_t seed);
// The tag mixed into a candidate's seed for its validation runs (never a sample index).
inline constexpr std::uint64_t kValidationSeedTag = 0x76616C6964617465ULL;  // "validate"

// Order statistic interpolation (numpy's "linear"): values need not be sorted; q in [0, 1].
double quantile(std::vector<double> values, double q);

// Response names of the robust statistics.
std::string mean_name(const std::string& response);
std::string quantile_name(const std::string& response, double q);  // "speed_q0.1"
inline constexpr const char* kStableFraction = "stable_fraction";
inline constexpr const char* kStableFractionLower = "stable_fraction_lower";

// One candidate: the nominal request and one per sample, through doe::parallel_for(jobs), summed
// up as described above. Never throws for a failing run (it becomes that sample's status).
doe::RunRecord robust_record(const Uncertainty& u, const std::vector<std::vector<double>>& samples,
                             const std::string& response, const std::string& statistic, double q,
                             const doe::Evaluator& evaluate, const doe::RunRequest& nominal, int jobs);

// How many of a record's samples ({"stable": bool} each; responses' "samples") are stable.
int stable_count(const nlohmann::ordered_json& samples);

// The samples' parameter values by path, [{path: value}], one object per sample (as drawn by
// draw_samples: row k's values in the order of u.parameters).
nlohmann::ordered_json draws_json(const Uncertainty& u, const std::vector<std::vector<double>>& samples);

// The statistics of a record's samples for a report: stable fraction and the 10/50/90 % quantiles
// of `response`, with the number of samples.
nlohmann::ordered_json sample_summary(const nlohmann::ordered_json& record_responses, const std::string& response);

}  // namespace sprawl::opt
