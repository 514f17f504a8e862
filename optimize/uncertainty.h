// Robust design: an optimize spec's "uncertainty" section, its seeded samples and the robust
// statistics of one candidate (docs/optimize.md, "Robust design").
//
//   "uncertainty": {"parameters": [{"path": "contact.friction.v_t", "distribution": "uniform",
//                                   "bounds": [0.95, 1.15], "unit": "m/s"},
//                                  {"path": "pneumatics.tau", "distribution": "normal",
//                                   "mean": 0.028, "sd": 0.001, "unit": "s"}],
//                   "samples": 8,             required, >= 1
//                   "seed": 7,                optional, integer >= 0 [the spec's seed]
//                   "fresh_samples": 50}      optional, >= 1 [50]: the re-evaluation after the search
//
// Without "parameters" the list is kDefaultUncertainty: the parameters the joint calibration could
// not pin down (docs/calibration.md, data/calibration/joint_sensitivity.json; the reasons are in
// docs/optimize.md). A normal is truncated to the parameter's valid range (core/scenario_io.h's
// ParamInfo::range) when it has one: values are drawn again until one falls inside. It is refused
// when its mean is outside that range, or when more than 10 % of its mass is (the truncated
// distribution would no longer be the one written: its mean moves by 0.2 sd or more), and on an integer, bool or choice
// parameter. A uniform's bounds must lie inside the range. A path may not also be a variable, a coupled path or a
// base.set path (one value per run).
//
// Samples (common random numbers): sample i draws its values, parameter by parameter in list order,
// from doe::SplitMix64(doe::run_seed(stream, i)); the search's stream is the section's seed, the
// re-evaluation's is fresh_stream(seed), so the fresh samples are never the search's. Sample i
// does not depend on how many are drawn or on --jobs. Every candidate is evaluated on the same
// samples: its nominal run (the design point as the spec builds it) and one run per sample (the
// same request with the sample's values set, seed doe::run_seed(candidate seed, i + 1)).
//
// A candidate's record (robust_record): the nominal run's status, failure reason and responses,
// plus
//   stable_fraction    samples that are stable / samples; stable = status ok and "period1" true
//                      (core/metrics.h: period1_residual <= period1_tol, the project's one
//                      period-1 criterion; a nose dive, flip or stall is a status, so is excluded)
//   <R>_mean, <R>_q<q> the mean and the q-quantile (linear interpolation between order
//                      statistics, numpy's default) of the objective response R over the samples;
//                      a sample that did not run ok counts 0 (a robot that fell over goes nowhere)
//   samples            [{"at": {path: value}, "status", <R>, "period1_residual", "stable"}, ...]
// so the journal line of a candidate holds every sample's value and verdict. Constraints on any
// other response apply to the nominal run.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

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
  bool defaulted = false;  // the parameters are kDefaultUncertainty
  std::vector<UncertainParameter> parameters;
  int samples = 0;
  std::uint64_t seed = 1;
  int fresh_samples = 50;
};

inline constexpr int kDefaultFreshSamples = 50;

// The default list (as written in a spec; see docs/optimize.md for the reasons).
const std::vector<UncertainParameter>& default_uncertainty();

// samples[i][k]: the value of parameter k in sample i, for i in [0, n), from `stream`.
std::vector<std::vector<double>> draw_samples(const Uncertainty& u, int n, std::uint64_t stream);
// The re-evaluation's stream: never the search's (a different mix of the same seed).
std::uint64_t fresh_stream(std::uint64_t seed);

// Order statistic interpolation (numpy's "linear"): values need not be sorted; q in [0, 1].
double quantile(std::vector<double> values, double q);

// Response names of the robust statistics.
std::string mean_name(const std::string& response);
std::string quantile_name(const std::string& response, double q);  // "speed_q0.1"
inline constexpr const char* kStableFraction = "stable_fraction";

// One candidate: the nominal request and one per sample, through doe::parallel_for(jobs), summed
// up as described above. Never throws for a failing run (it becomes that sample's status).
doe::RunRecord robust_record(const Uncertainty& u, const std::vector<std::vector<double>>& samples,
                             const std::string& response, const std::string& statistic, double q,
                             const doe::Evaluator& evaluate, const doe::RunRequest& nominal, int jobs);

// The statistics of a record's samples for a report: stable fraction and the 10/50/90 % quantiles
// of `response`, with the number of samples.
nlohmann::ordered_json sample_summary(const nlohmann::ordered_json& record_responses, const std::string& response);

}  // namespace sprawl::opt
