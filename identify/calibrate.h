// Calibration as a verb of the engine (`sprawl calibrate SPEC --out DIR`, docs/calibration.md,
// stage 4): one design scored on Table 2 and Fig. 4 at once, searched by a seeded Latin
// hypercube per model variant and a bounded Nelder-Mead from the best points. No physics here:
// the CLI (apps/calibrate_command.cpp) passes the simulator as a doe::Evaluator.
//
// The cost J of one candidate (every term dimensionless; weights from the spec's "weights"):
//
//   J = misfit_t3 + shape + level + period1 + failed
//
//   misfit_t3 = sum_k ((m_k - value_k) / sigma_k)^2 over the observations of the spec's
//               "table2" experiment (data/measured/paper_table2.json, experiment table2_model:
//               the paper's Table 2 model column, six metrics, 30 % sigmas), m_k of the run at
//               the experiment's gait.stride_period (130 ms): identify/measured.h's misfit().
//               100 when that reference run fails (no Table 2 metrics to score).
//   shape     = sum_{T in in_band} (max(0, v_T - (1 - d) v_ref) / s_v)^2
//                 Fig. 4 / T2a, "peaking near 130 ms" with a significant effect of the period:
//                 the band's edges (shape_periods.in_band, 100 and 160 ms) run at least
//                 d = weights.band_drop (5 %) slower than the reference; s_v =
//                 weights.speed_scale (0.01 m/s, the stride-to-stride speed scatter);
//             + sum_{T in out_of_band} (max(0, v_T - v_band) / s_v)^2
//                 T2a, the optimum inside the band: no period outside it (out_of_band, 80, 90,
//                 180 ms) runs faster than v_band = max(v_ref, v_T for ok band runs).
//               A shape run that fails adds nothing here (Fig. 4's robot and model both stop at
//               the ends); an in-band failure is counted in `failed`.
//   level     = (max(0, v_min - v_ref) / s_v)^2, v_min = weights.speed_min (0.42 m/s): T2b, the
//               robot's speed range starts at 0.42 m/s (paper, Sec. 4).
//   period1   = w_p1 * max(0, ln(r_ref / r_max)), w_p1 = weights.period1 (3), r_max =
//               weights.period1_margin (0.025, half of core/metrics.h's period-1 threshold 0.05,
//               the margin stage 3 used so that perturbed and longer runs stay period-1), r_ref
//               the reference run's period1_residual (floored at 1e-12); +inf if it is missing.
//   failed    = 1000 per run that is not "ok" among the reference and the in-band runs (nose
//               dive, flip, stall, a dt beyond the friction's stability limit, ...).
//   When the reference run fails, shape, level and period1 are 0 (they need v_ref).
//
// Optional terms (issue 17, "not a knife edge"; each 0 and absent from the result unless its spec
// key is given, so a spec without them keeps its hash, its runs and its J):
//   no_failure   = weights.no_failure (default 1000, as `failed`) per run that is not "ok" among
//                  the runs at shape_periods.no_failure (periods outside the reference and the band,
//                  e.g. the 90-200 ms: Fig. 4's model runs there). A period also listed in
//                  out_of_band reuses that run; the others are extra runs that only count here.
//   band_period1 = weights.band_period1 * sum over the (up to) two in_band periods nearest the
//                  reference (ties: the first listed) of c(r_T), for the ok runs there (a failed one
//                  is already in `failed`): the gait stays period-1 on either side of 130 ms, so a
//                  small change of the design does not move an irregular run's speed (the rounding
//                  target) and Fig. 4's band speeds are those of settled gaits.
//   robust       = robustness.weight * (1/K) sum_k c(r_k): K = robustness.samples perturbed copies
//                  of the point, each run at the reference period; copy k moves every parameter i
//                  by robustness.relative * u_ki * |x_i| (by relative * u_ki * (hi - lo) where x_i
//                  = 0), clamped to the bounds, u_ki uniform in [-1, 1] from splitmix64 seeded with
//                  doe::run_seed(robustness.seed, k), the i-th draw: the same u for every point
//                  (common random numbers), so J stays a deterministic function of the point. It is
//                  the issue's +-5 % neighbourhood target, seen by the search at K runs per point
//                  (coarsely: every parameter moves at once, not one at a time as the target
//                  counts; docs/calibration.md "Paper damping, v2"). `score` (--score) has no
//                  point to perturb: it leaves the term out.
//                  With robustness.mode "one_at_a_time" (docs/calibration.md "Paper damping, v3")
//                  the K = 2P copies are instead the one-at-a-time neighbours themselves:
//                  copy k = 2i + s moves parameter i alone, by -relative (s = 0) or +relative
//                  (s = 1) x |x_i| (x range where x_i = 0; never below 0 when the lower bound is >= 0:
//                  the scenario refuses a negative drag), not clamped to the bounds (they are the
//                  search's, not the robot's); examples/calibration_sensitivity.py counts the same
//                  neighbours (it reads them from result.json's robust_runs). Mode "random" (the
//                  default) is the K seeded perturbations above.
//   c(r)         = max(0, ln(min(r, 100 m) / m)), m = weights.period1_margin: the period-1 term's
//                  log shortfall, capped at ln 100 (a residual 100 m is already fully irregular);
//                  a failed run, or one without a finite residual, gives the cap ln 100 (robust).
// Speeds v are the runs' `speed` (m/s, steady mean, core/metrics.h). The period-1 criterion
// itself is core/metrics.h's and is not changed here.
//
// Spec (data/calibration/joint.json; unknown keys are refused):
//   name, description       text
//   base                    {"design": FILE, "set": {PATH: VALUE}, "duration": S (default 5)}
//   simulation              {KEY: VALUE} (optional, as in studies: path simulation.KEY)
//   parameters              [{"path", "unit" (optional), "bounds": [LO, HI]}], common to all variants
//   variants                [{"name", "set" (optional), "parameters" (optional)}], at least one
//   table2                  {"measured": FILE, "experiment": ID}
//   shape_periods           {"in_band": [T...], "out_of_band": [T...], "no_failure": [T...] (optional;
//                           not the reference or an in-band period, no repeats)} (s, > 0)
//   weights                 {speed_scale, speed_min, period1, period1_margin, band_drop,
//                           no_failure (optional, > 0), band_period1 (optional, >= 0)}
//   robustness              {"mode": "random" (default) | "one_at_a_time", "relative" in (0, 1),
//                           "weight" >= 0, random only: "samples" in [1, 1000], "seed"} (optional; a
//                           "mode" of "random" is left out of the hash, so old specs keep theirs)
//   lhs                     {"samples" >= 1 (>= 0 with refine.start_points), "seed"}
//   refine                  {"starts" >= 1, "max_evaluations" >= 1, "initial_step" in (0, 1),
//                           "start_points": [{"variant": NAME (optional with one variant),
//                           "x": {PATH: VALUE} (every parameter of the variant, inside its bounds)}]
//                           (optional: extra Nelder-Mead starts, run before the LHS's best)}
//
// Runs: a run is the base design with base.set, simulation.*, simulation.duration = duration,
// the variant's set, the point's values and gait.stride_period = T, in that order. Its key is
// that whole set (canonical JSON) and its seed is FNV-1a 64 of the key (doe/seed.h; the request's
// run_index is always 0): a run's
// result depends only on its key, never on --jobs or the order the runs finish. Runs go through
// doe::parallel_for and are journaled to DIR/runs.jsonl (doe/jsonl_journal.h: fsync per line,
// flock, a torn last line dropped); the header carries the spec hash (doe::study_hash over the
// spec without name/description, the base design's bytes and the measured file's bytes), so a
// journal of another spec is refused. A restart reads the journal back and runs only what is
// missing; the result is the same byte for byte.
//
// Search: per variant v (index vi), a Latin hypercube doe::latin_hypercube(samples, k, seed =
// doe::run_seed(lhs.seed, vi)) over the variant's parameters (common then own), scaled to
// bounds; the refine.starts best points of each variant start a bounded Nelder-Mead (NLopt
// LN_NELDERMEAD in unit coordinates [0,1]^k, initial step refine.initial_step, at most
// refine.max_evaluations evaluations, xtol_abs 1e-3, ftol_abs 0.05), one start after another.
// The start_points (in the spec's order) start a Nelder-Mead each before the LHS's best points do.
// The best refined point (ties: the first) is the result.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "identify/measured.h"
#include "doe/runner.h"
#include "doe/spec_reader.h"

namespace sprawl::identify {

struct CalParam {
  std::string path, unit;
  double lo = 0, hi = 1;
};

struct Variant {
  std::string name;
  nlohmann::ordered_json set = nlohmann::ordered_json::object();  // path -> value, sorted
  std::vector<CalParam> params;                                   // the variant's own
};

struct Weights {
  double speed_scale = 0.01, speed_min = 0.42, period1 = 3.0, period1_margin = 0.025, band_drop = 0.05;
  double no_failure = 1000.0;  // per failed run at a shape_periods.no_failure period
  double band_period1 = 0.0;   // 0: the band_period1 term is off
};

// The perturbations of the robust term (header comment); random with samples 0 = off.
struct Robustness {
  enum class Mode { Random, OneAtATime };
  Mode mode = Mode::Random;
  int samples = 0;  // random mode only
  double relative = 0.05, weight = 3.0;
  std::uint64_t seed = 0;  // random mode only
  // The number of perturbed runs per point of n parameters: samples, or 2n one at a time.
  int count(std::size_t n) const;
  // The offsets u_k (n values in [-1, 1]) of perturbation k for a point of n parameters (random).
  std::vector<double> offsets(int k, std::size_t n) const;
};

// A point of the search moved by perturbation k: random, each value by relative * u_ki * |x_i|
// (or of the range where x_i = 0), clamped to the bounds; one at a time, parameter k / 2 alone by
// (k odd ? + : -) relative * |x_i| (or of the range where x_i = 0), not clamped to the bounds
// but never below 0 where the lower bound is >= 0.
std::vector<double> perturbed(const Robustness& r, const std::vector<CalParam>& params, const std::vector<double>& x,
                              int k);

struct StartPoint {
  std::size_t variant = 0;
  std::vector<double> x;  // in the order of the variant's parameters
};

struct CalibrationSpec {
  std::string file, name, description;
  doe::spec::Base base;
  double duration = 5.0;
  std::vector<CalParam> params;  // common to every variant
  std::vector<Variant> variants;
  std::string measured_file, experiment_id;
  Experiment table2;
  double t_ref = 0.13;  // the experiment's gait.stride_period
  std::vector<double> in_band, out_of_band;
  std::vector<double> no_failure;  // shape_periods.no_failure (empty: the term is off)
  bool band_period1_on = false;    // weights.band_period1 given
  Weights weights;
  Robustness robustness;
  int lhs_samples = 1;
  std::uint64_t lhs_seed = 0;
  int refine_starts = 1, refine_max_evaluations = 1;
  double initial_step = 0.08;
  std::vector<StartPoint> start_points;
  nlohmann::json canonical;  // the spec as read (for result.json and the hash)
  std::string hash;
  // The common parameters, then the variant's own.
  std::vector<CalParam> variant_params(const Variant& v) const;
};

// Reads and checks the whole spec before any run (InputError naming the file and the key).
CalibrationSpec load_calibration_spec(const std::string& file, const doe::PathValidator& validate);
CalibrationSpec parse_calibration_spec(const nlohmann::json& spec, const std::string& file,
                                       const doe::PathValidator& validate);

// The terms of J (header comment).
struct Terms {
  double misfit_t3 = 0, shape = 0, level = 0, period1 = 0, failed = 0;
  double no_failure = 0, band_period1 = 0, robust = 0;  // the optional terms
  double J() const { return misfit_t3 + shape + level + period1 + failed + no_failure + band_period1 + robust; }
};

// J's terms from the reference run and the shape runs (in_band then out_of_band, as given).
Terms joint_cost(const Experiment& table2, const Weights& w, const doe::RunRecord& ref,
                 const std::vector<doe::RunRecord>& band, const std::vector<doe::RunRecord>& outer);

// The optional terms (header comment). c(r) of one run: the capped log period-1 shortfall.
double period1_shortfall(const Weights& w, const doe::RunRecord& run);
// `runs`: the runs at shape_periods.no_failure, in its order.
double no_failure_cost(const Weights& w, const std::vector<doe::RunRecord>& runs);
// `band`: the runs at in_band (as given), t_ref the reference period.
double band_period1_cost(const Weights& w, double t_ref, const std::vector<double>& in_band,
                         const std::vector<doe::RunRecord>& band);
// `runs`: the K perturbed runs at the reference period.
double robust_cost(const Robustness& r, const Weights& w, const std::vector<doe::RunRecord>& runs);

struct Options {
  int jobs = 1;
  bool quiet = false;
  std::string out_dir;                               // the journal DIR/runs.jsonl; "" = no journal (score)
  std::function<void(const std::string&)> progress;  // lines for stderr (nullptr: none)
};

struct Outcome {
  nlohmann::ordered_json result;    // what DIR/result.json holds
  nlohmann::ordered_json best_set;  // path -> value of the best design (at t_ref)
  std::uint64_t best_seed = 0;      // the seed of the best point's reference run
  double best_J = 0;
  std::size_t simulated = 0, journaled = 0;  // runs computed now / read back (not in result)
};

// The whole search. `evaluate` runs one request (its `set` on the spec's base design); a thrown
// InputError stops the search (bad input), any other failure must come back as a record.
Outcome calibrate(const CalibrationSpec& spec, const doe::Evaluator& evaluate, const Options& options);

// J of one design: `evaluate` runs on that design; no variant set, no parameters (base.set,
// simulation and duration still apply). No journal.
nlohmann::ordered_json score(const CalibrationSpec& spec, const doe::Evaluator& evaluate, const Options& options);

}  // namespace sprawl::identify
