// The optimizer: NLopt (derivative-free) over the same evaluator as the DOE runner.
//
// optimize(spec, evaluate, options):
//   1. opens DIR/evaluations.jsonl (optimize/journal.h): refuses another spec's journal, drops a
//      torn last line, and loads the points already simulated into the cache;
//   2. runs one NLopt search (or, for MULTISTART, `starts` searches on `jobs` threads; for
//      SCREEN+<local>, the screen's points on `jobs` threads, then `refine` searches on them);
//   3. writes DIR/history.json, DIR/history.csv and, when a feasible point was found,
//      DIR/best.json (a stale best.json of an earlier run is removed when none was found).
//
// ---- Points, seeds, requests ----
// NLopt's x is turned into the point run: integer variables rounded (optimize/spec.h), every
// coordinate clamped to its bounds, -0 made +0. The canonical key of a point is the hex-float
// text ("%a") of each coordinate, joined by ","; it identifies the point exactly. The request is
// a doe::RunRequest with run_index = replicate = 0, factors = {variable path: value}, set = base
// set + simulation.<key> + variables + coupled paths (scale * value of `of`), and
// seed = doe::run_seed(spec seed, FNV-1a 64 of the key): the same point always gets the same
// seed, whatever the order, the start or the process that asks for it.
//
// ---- Cache and journal ----
// Every point is simulated at most once per output directory: results are cached in memory by
// key (shared by all searches, thread-safe; a point asked for by two searches at once is
// simulated by one while the other waits) and every simulated point is journaled before its
// value goes back to NLopt. The cached value is the journal line read back, so a value is the
// same bits whether it was just simulated or replayed from the journal. An evaluation that throws
// or fails is a result (a failed row), never an exception through NLopt's C frames. Only internal
// failures (the journal cannot be written) stop the optimization: NLopt is force-stopped and the
// exception rethrown after nlopt_optimize returns.
//
// ---- Resume ----
// NLopt is deterministic for a fixed seed: nlopt_srand(doe::run_seed(spec seed, start index)) in
// the thread of each search, and every value handed to NLopt depends only on the points that
// search asked for before (below). A killed optimization started again on the same directory
// therefore asks for the same points in the same order; those in the journal are served without
// simulating, and the search goes on past where it stopped. The history and best point are the
// same as those of an uninterrupted run. max_time_s is the one exception: it measures this
// process's wall time, so a run stopped by time is not reproducible.
//
// ---- Constraints ----
// A row is feasible when its status is ok, its objective is a finite number and every
// constraint's violation (optimize/spec.h) is <= its tolerance. Let score = objective when
// maximizing, -objective when minimizing; NLopt minimizes value = -score for feasible points.
//   GN_ISRES, LN_COBYLA (native): the constraints go to NLopt as one vector inequality
//     constraint c(x) <= 0 (nlopt_add_inequality_mconstraint, tolerances = the constraints'),
//     with c = v - max, min - v, |v - x| (equals number), 0/1 (equals bool), plus c = 0/1 for
//     status_ok. Objective and constraints come from the same evaluation: a constraint call at
//     the point of the request before it reuses that evaluation (one history row). A run with
//     an objective hands NLopt its true value even if infeasible; a failed run hands NLopt the
//     barrier value below and c = 1 for every constraint.
//   All others (barrier): infeasible and failed points hand NLopt a value worse than every
//     feasible point the search has seen, and worse the more they violate:
//       value = -(ref - unit * (1 + V)),
//       ref  = the lowest score among feasible points this search saw before this request
//              (none yet: among points with an objective; none of those either: 0),
//       unit = max(spread of those scores, 1e-3 * max(1, |ref|))  (none: 1),
//       V    = the sum of the point's constraint violations; for a failed run (or one without
//              an objective) V = 1 + the largest V seen so far, so a failure ranks below every
//              point that ran.
//     Why: an extreme barrier (reject infeasible points) suits the simplex and DIRECT methods,
//     which only compare values; keeping the value at the scale of the feasible ones (rather
//     than a huge constant) keeps BOBYQA's quadratic models and CRS's reflections sane, and the
//     slope in V points back toward the feasible set. Caveat: the reference moves as the search
//     goes, so a point penalized early may look better than a feasible point found later; the
//     best point is always chosen from the feasible rows of the history, never from NLopt.
//   Boolean constraints are 0/1 violations in both modes.
//
// ---- Budget ----
// max_evaluations counts distinct points (simulated, or replayed from the journal of an earlier
// process), not NLopt's calls: a repeated point is free. A search asking for a new point with its
// budget spent is force-stopped (reported as NLOPT_MAXEVAL_REACHED, which is what NLopt would
// return had it counted the same way). NLopt's own call limit is set to 50 x budget + 1000 as a
// guard against searches that only revisit cached points (integer plateaus); reaching it is
// reported as NLOPT_MAXEVAL_REACHED with stop_reason "nlopt_call_limit: ...". max_time_s is
// checked the same way, before each new point (an evaluation under way is never cut short), and
// reported as NLOPT_MAXTIME_REACHED; starts not begun by then stop at once with that code.
// MULTISTART splits the budget up front: start k gets floor(max_evaluations / starts), and the
// first max_evaluations % starts starts one more. A start counts the distinct points in its own
// sequence, including those another start simulated first (they are served from the cache), so
// each start's sequence, and the whole result, is independent of jobs and scheduling; the points
// simulated overall are at most max_evaluations (fewer when starts overlap).
// Start points: a Latin hypercube of `starts` points in the bounds (one per stratum of each
// variable, strata permuted and positions drawn by doe::SplitMix64 from the spec seed).
//
// ---- SCREEN+<local> ----
// 1. The screen: `screen` points, the maximin one of 20 Latin hypercubes drawn from the spec seed
//    (doe::latin_hypercube; the largest smallest distance between two points, in coordinates
//    normalized by the ranges; the first draw on ties). They are simulated on `jobs` threads
//    (each point's value depends only on the point, as above), then entered in the history in
//    design order as rows of start -1, step = position in the screen, by one pseudo-search whose
//    budget is `screen`. With max_time_s, points not begun by the deadline are not run and the
//    optimization ends after the screen (NLOPT_MAXTIME_REACHED).
// 2. The starts: the screen rows that ran (status ok, so with an objective), ranked two ways
//    (the earlier row on ties): by_feasible = feasible rows by score, then the others by total
//    violation; by_objective = all by score. refine_from "feasible" takes the first `refine` of
//    by_feasible, "objective" of by_objective, "mixed" alternates (by_feasible first, skipping a
//    row already taken). No row ran: no local search, NLOPT_FAILURE.
// 3. `refine` local searches (fewer if fewer rows ran), start k from the k-th chosen row, run
//    exactly like MULTISTART's starts (index k, nlopt_srand(run_seed(seed, k)), `jobs` threads),
//    with initial step refine_step x (hi - lo) per variable (nlopt_set_initial_step; 0: NLopt's).
//    Budget: the screen's distinct points S are spent; L = max_evaluations - S are split like
//    MULTISTART's (floor(L / n), the first L % n one more), and each search gets one more than
//    its share, for its start point (a screen point: served from the cache, counted in its own
//    sequence). So the points simulated are at most max_evaluations.
// 2b. With surrogate = M > 0, before the starts are chosen: M points, one at a time, each
//    proposed by optimize/surrogate.h from every point so far (the screen's and the surrogate's;
//    coordinates normalized by the ranges; the objective model takes a run's objective value
//    whatever its status, the feasibility model h = feasibility_measure below), the proposal
//    seeded by run_seed(seed ^ "model", attempt number); the last third (kLocalFraction) only
//    around the best feasible points; with surrogate_clusters = k > 0 each of those looks only
//    around cluster n mod k (n = the phase's points so far; optimize/surrogate.h propose).
//    With surrogate_stall = W > 0, a point of that local third, after its first W, is proposed as
//    a global one (cluster ignored) when the best feasible score did not rise over the last W
//    points.
//    Rows of start -2, after the screen's, step = position.
//    A proposal that lands on a point already seen (integer rounding) costs nothing and the loop
//    tries again (at most 3 M + 10 proposals). h per constraint is asinh((c - tolerance) /
//    max(|bound|, tolerance, 1e-12)) (c = NLopt's constraint value), the largest over the
//    constraints, capped to [-2, 2], forced <= 0 exactly when the row is feasible; a run that
//    did not run ok has h = 2. The starts are then ranked over the screen's and the
//    surrogate's rows together, and L = max_evaluations - (screen + surrogate points).
//    The proposals depend only on the points and values before them (no clock, no threads), so
//    the phase replays from the journal like a local search.
// 2c. With edge = E > 0, after the surrogate's points (the screen's without a surrogate): E
//    points bisecting segments b -> i from the best feasible row b to infeasible rows i near it
//    (at most 0.25 apart, normalized), those whose run returned a better score first, then those
//    that ran ok, nearest first; the midpoint, feasible and better than b, becomes b, else i; a
//    segment ends below 0.004 (normalized) or after 3 midpoints in a row that did not improve,
//    and the next starts from the best row then (run_edge in optimizer.cpp); with no target left
//    the phase ends and its unspent points go to the local searches. Rows of start -3, step = position; sequential and
//    replayed from the journal like the surrogate. The starts are then ranked over every phase's rows, and L =
//    max_evaluations - (screen + surrogate + edge points).
// Everything the local searches see is fixed by the screen's values, which are fixed by the
// points, so the result is independent of jobs and a killed run resumes to the same history
// (the screen replays from the journal first). Raising max_evaluations keeps the screen and the
// starts and lets each search go on (the hash leaves max_evaluations out). result.json's
// "screen": {"points", "feasible", "refined_rows"} says what the screen found and which rows the
// searches started from.
//
// ---- Result ----
// stop_reason starts with a keyword, then ": " and an explanation: max_evaluations, max_time_s,
// ftol_rel, xtol_rel, success (the algorithm's own test, e.g. BOBYQA's trust region), stopval,
// roundoff_limited, nlopt_call_limit, forced_stop, failure.
// The best row is the feasible row of highest score, the first one on ties; rows are in the
// order (start, step within the start), the screen's (start -1) first.
// nearest_infeasible: the infeasible row (failed, or ran but broke a constraint) closest to the
// best point, by normalized_distance (each coordinate divided by its variable's range), the
// first on ties: how far the optimum is from the nearest unstable point seen. Small (say < 0.02)
// means the optimum sits on the boundary of the feasible set, at the resolution of the search. `cached` in a row means
// the point was already asked for earlier in the same search (a repeat that cost nothing); whether another start or an
// earlier process simulated it is not part of the history, so the history is the same for every jobs and for a resumed
// run.
//
// Progress (points simulated, best objective so far and its point) goes to stderr when it is a terminal and `quiet` is
// false; notes (resuming, a dropped torn line) go to stderr unless `quiet`.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "doe/runner.h"
#include "optimize/spec.h"

namespace sprawl::opt {

constexpr int kHistorySchemaVersion = 1;

struct Options {
  int jobs = 0;         // MULTISTART threads; 0: one per hardware thread (at most `starts`)
  bool quiet = false;   // no progress or notes on stderr
  std::string out_dir;  // "" = the current directory
};

struct StartSummary {
  int index = 0;
  nlohmann::ordered_json x0;  // variable path -> start value
  std::string nlopt_code;     // "NLOPT_XTOL_REACHED", ...
  std::string stop_reason;
  int evaluations = 0;  // requests (history rows)
  int points = 0;       // distinct points (what its budget counts)
  int budget = 0;
};

struct Result {
  bool found = false;                     // a feasible point was evaluated
  nlohmann::ordered_json best_point;      // variable path -> value (null when !found)
  nlohmann::ordered_json best_set;        // what best.json holds: base.set + variables + coupled paths
  nlohmann::ordered_json best_responses;  // every response the evaluator returned for it
  double best_objective = 0;              // the objective response (not negated), when found
  int best_index = -1;                    // its row in the history
  std::string nlopt_code;                 // of the search that found the best point (start 0 if none): "NLOPT_..."
  std::string stop_reason;                // why it stopped; for MULTISTART, a count per reason over the starts
  int evaluations = 0;                    // history rows (requests, repeats included)
  int points = 0;                         // distinct points asked for
  int simulated = 0;                      // evaluator calls made by this process
  int replayed = 0;                       // points served from the journal of an earlier process
  std::vector<StartSummary> starts;       // one per search (one for a non-MULTISTART algorithm)
  // SCREEN+<local>: points of the screen (rows with start -1), how many feasible (not counting
  // a candidate refused by validation), and the rows
  // each local search started from (in start order).
  int screen_points = 0, screen_feasible = 0;
  std::vector<int> refined_rows;
  // Its surrogate phase (Spec::surrogate > 0): points proposed (rows with start -2), how many feasible
  // (likewise).
  int surrogate_points = 0, surrogate_feasible = 0;
  // Its edge phase (Spec::edge > 0): points bisected (rows with start -3), how many feasible
  // (likewise: refused rows not counted).
  int edge_points = 0, edge_feasible = 0;
  // The infeasible row nearest to the best point (-1: none, or no best point): the Euclidean
  // distance in coordinates scaled by each variable's range ((x - lo) / (hi - lo)), its point
  // and status ("ok" when it ran but broke a constraint; a row refused by validation: the reason).
  int nearest_infeasible_index = -1;
  double nearest_infeasible_distance = 0;
  nlohmann::ordered_json nearest_infeasible_point;
  std::string nearest_infeasible_status;
  nlohmann::ordered_json history;  // DIR/history.json's content
  // Robust design (Spec::uncertainty enabled; otherwise samples is null and the rest unset):
  // the search's samples ([{path: value}], every candidate ran on them), the best point's values,
  // and the nominal optimum of the same search: the best row for the nominal run's objective
  // (Spec::response) under the constraints other than stable_fraction.
  std::vector<double> best_values;
  nlohmann::ordered_json samples;
  bool nominal_found = false;
  int nominal_index = -1;
  double nominal_objective = 0;
  std::vector<double> nominal_values;
  nlohmann::ordered_json nominal_point;
  // With uncertainty.validation_samples: the validations made after the search (best feasible
  // first, until one holds; optimize/uncertainty.h, "Validation"): {"samples", "seed_stream",
  // "confidence", "made", "replayed", "runs", "passed", "family_wise_error_bound", "rule",
  // "candidates": [{"index", "point", "objective", "search_stable_fraction", "status" (the
  // validation run's), "stable", "samples", "stable_fraction", "stable_fraction_lower",
  // "validation_<objective>" (its objective response on the validation samples), "passed",
  // "reason"}], "draws"}; null otherwise. A
  // failed candidate is not feasible in the history (its "validation" column says why).
  // "feasible_candidates" F: the distinct points feasible on the search's samples; "status":
  // "passed", "all refused", "validation incomplete" (max_time_s passed before one passed: no
  // optimum) or "no feasible candidate"; family_wise_error_bound = min(1, F (1 - c)).
  nlohmann::ordered_json validation;
  int feasible_candidates = 0;               // F, as in validation
  bool validation_incomplete = false;        // the deadline stopped the validations before one passed
  std::vector<double> first_refused_values;  // the first candidate refused by validation (empty: none)
  int validation_runs = 0;                   // evaluator calls of the validations made by this process
                                             // (not in `simulated`; result.json's "validation_runs")
};

// Why no best point (found false): "no feasible point", "F feasible candidates, all refused by
// validation" or "F feasible candidates, validation incomplete (...)"; "" when found.
std::string not_found_text(const Result& result);

// Throws InputError for bad options (jobs < 0, an output directory that cannot be made) or a
// journal that is another spec's or locked; std::runtime_error when the journal or an output
// file cannot be written. Never throws for a failing evaluation.
Result optimize(const Spec& spec, const doe::Evaluator& evaluate, const Options& options);

// The result as JSON (for `sprawl optimize --out`): every field but `history`; a robust spec's
// adds "robust": {"samples", "nominal_optimum"}.
nlohmann::ordered_json to_json(const Result& result);

// The request of a point of values as run (see "Points, seeds, requests"), with its seed.
doe::RunRequest point_request(const Spec& spec, const std::vector<double>& values);

// Robust design, after the search: the point re-evaluated (nominal run + one per sample) on
// `samples`: {"point", "nominal_status", "nominal_<R>", "nominal_period1", "fresh": stable
// fraction and the 10/50/90 % quantiles and mean of R, "fresh_runs": every sample's run}.
nlohmann::ordered_json reevaluate(const Spec& spec, const doe::Evaluator& evaluate, const std::vector<double>& values,
                                  const std::vector<std::vector<double>>& samples, int jobs);
// The "robust" section of the command's result: uncertainty.fresh_samples new samples (the stream
// fresh_stream(uncertainty.seed), never the search's), on which the robust optimum, the nominal
// optimum and the spec's "compare" point are re-evaluated ("reevaluated": {"robust_optimum",
// "nominal_optimum", "compare", and with validation "first_refused": the first candidate refused
// by validation, the search's best before it}, each with whether it holds the stable_fraction bound), the price of
// robustness (nominal minus robust, in the fresh mean and the nominal run). Null for a spec without uncertainty.
nlohmann::ordered_json robust_report(const Spec& spec, const Result& result, const doe::Evaluator& evaluate, int jobs);

// Euclidean distance between two points of the spec's variables, each coordinate scaled by its
// range: sqrt(sum_j ((a_j - b_j) / (hi_j - lo_j))^2); 0 to sqrt(number of variables).
double normalized_distance(const Spec& spec, const std::vector<double>& a, const std::vector<double>& b);

// The canonical key of a point of values as run ("%a" of each, joined by ",").
std::string point_key(const std::vector<double>& values);

// "optimize: 37/150 points, 30 feasible, best speed = 0.4123 at (0.09, 0.06, 0.24)" (`at`: the best
// point in variable order, "" leaves it out)
std::string progress_line(int points, int budget, int feasible, const std::string& objective, bool found, double best,
                          const std::string& at = "");

}  // namespace sprawl::opt
