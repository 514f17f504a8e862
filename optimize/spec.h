// An optimize spec: one JSON file that says what to search, what to maximize and what must hold
// (docs/architecture.md, "Optimize spec").
//
//   {"name": "fastest_stable",                          optional; default: the file's stem
//    "description": "...",                              optional, free text
//    "base": {"design": "../designs/outdoor_sprawl.json",   optional; relative to the spec file
//             "set": {"gait.stride_period": 0.13}},     optional; path -> value for every run
//    "variables": [{"path": "hip.stiffness", "bounds": [0.05, 0.25],     required, >= 1
//                   "unit": "N*m/rad",                  optional, free text [""]
//                   "integer": false,                   optional [false], see "Integer variables"
//                   "start": 0.1,                       optional, inside bounds [midpoint];
//                                                       not with MULTISTART (it draws its own)
//                   "couple": {"hip.damping": {"scale": 0.0046}}}],
//                                                       optional, as a study factor's: path =
//                                                       scale * this variable (rounded if integer)
//    "objective": {"maximize": "speed"},                or {"minimize": NAME}; [maximize "speed"]
//    "constraints": [{"response": "period1", "equals": true},           true | false | number
//                    {"response": "speed_min", "min": 0.1},
//                    {"response": "delta_pitch", "max": 5.0, "tolerance": 0.0}],
//    "algorithm": "LN_SBPLX",                           see kAlgorithms; or "MULTISTART:<LN_...>"
//    "starts": 4,                                       MULTISTART only, required there, >= 1
//    "screen": 60, "refine": 3, "refine_step": 0.05,    SCREEN+<LN_...> only, see "SCREEN"
//    "refine_from": "mixed",                            [60, 3, 0.05, "mixed"]
//    "surrogate": 90,                                   SCREEN+ only: model-proposed points [0]
//    "surrogate_clusters": 2,                           with surrogate: local points' clusters [0]
//    "surrogate_stall": 10,                             with surrogate: local turns given back when stalled [0]
//    "edge": 20,                                        SCREEN+ only: points bracketing the feasibility edge [0]
//    "max_evaluations": 150,                            distinct points simulated, >= 1 [100]
//    "max_time_s": 0,                                   wall time of one process, 0 = none [0]
//    "ftol_rel": 0, "xtol_rel": 1e-4,                   NLopt stopping tolerances, 0 = off [0, 1e-4]
//    "seed": 1,                                         integer >= 0 [1]
//    "simulation": {"duration": 3.0},                   key k becomes path simulation.k
//    "uncertainty": {...},                              optional: robust design (optimize/uncertainty.h)
//    "compare": {"hip.stiffness": 0.09, ...}}           optional, with uncertainty: a point (every
//                                                       variable, inside its bounds) re-evaluated
//                                                       on the fresh samples beside the optimum
//
// Robust design. With an "uncertainty" section every candidate is its nominal run plus one run
// per sample (optimize/uncertainty.h), and the objective may name a statistic over the samples:
//   "objective": {"maximize": "speed", "statistic": "mean"}            the mean over the samples
//   "objective": {"maximize": "speed", "statistic": "quantile", "q": 0.1}   the 10 % quantile
// (maximize only: a sample that did not run ok counts 0); without "statistic" the objective is the
// nominal run's. The response "stable_fraction" (in [0, 1]) may be constrained, e.g.
// {"response": "stable_fraction", "min": 0.9}; other constraints apply to the nominal run.
// With "confidence": c (0 < c < 1; "min" only, at most one such constraint) the constraint holds
// when the one-sided Clopper-Pearson lower bound at level c of the stable fraction, k stable of
// N samples (the record's "stable_fraction_lower", optimize/uncertainty.h), is >= min: picking the
// fastest candidate whose *sample* fraction passes is a winner's curse (docs/optimize.md). A c for
// which even N of N stable cannot reach min ((1 - c)^(1/N) < min - tolerance) is refused, naming
// the samples it would need. The re-evaluation on fresh samples still reports the plain fraction
// against min. The key is absent from the canonical spec without it, so older hashes hold.
// A per-candidate bound still does not cover the many candidates a search tries; the
// uncertainty section's "validation_samples" (optimize/uncertainty.h, "Validation") checks the
// chosen point on independent samples by the same rule, and needs a stable_fraction "min"
// constraint (refused otherwise); a c that M of M validation samples cannot meet is refused too.
// Spec::objective is then the statistic's response name ("speed_mean", "speed_q0.1") and
// Spec::response the response it is taken of ("speed"). A spec without the section reads, runs
// and hashes exactly as before.
//
// Constraints. Each names one response of the run summary and exactly one of
//   "equals": true/false   the response must be that bool;   violation 0 or 1
//   "equals": x            the response must be the number x; violation |v - x|
//   "min": x               v >= x;                           violation max(0, x - v)
//   "max": x               v <= x;                           violation max(0, v - x)
// plus an optional "tolerance" >= 0 [0]: the constraint holds when its violation <= tolerance
// (NLopt's constraint tolerance for COBYLA and ISRES). "status_ok" is implied: a run whose status
// is not ok is infeasible; {"response": "status_ok", "equals": true} may be written and is
// the implied constraint, anything else about status_ok is an error. A response the run does not
// return, or of the wrong type (a bool where a number is needed, or the reverse), makes the run
// failed, hence infeasible (optimize/optimizer.h).
//
// SCREEN. "SCREEN+<local>" (local: LN_BOBYQA, LN_COBYLA, LN_NELDERMEAD, LN_SBPLX) first simulates
// a seeded space-filling screen of `screen` points (a maximin Latin hypercube, optimize/optimizer.h),
// then runs `refine` local searches, started from the best screen points (feasible ones by score,
// then, if fewer are feasible, those that ran by their total constraint violation: refine_from
// "feasible"; the fastest that ran, feasible or not: "objective"; the two alternately, the best
// feasible first: "mixed"), with an initial step of refine_step x each variable's range (0:
// NLopt's default, a quarter of the range or less). Pair it with a constraint on a continuous
// response (period1_residual <= 0.05, core/metrics.h's period1_tol, exactly the period1 verdict)
// rather than the boolean, so that a search started from an infeasible point sees a slope.
// The screen is part of max_evaluations (at least `screen`); the local searches share what it leaves.
// "surrogate": M > 0 puts M points between the screen and the local searches, each proposed by
// Gaussian-process models of the objective and of feasibility fitted to every point so far
// (constrained expected improvement, optimize/surrogate.h); the local searches then start from
// the best points of the screen and the surrogate together. max_evaluations must hold screen +
// surrogate. 0 (the default) leaves the key out of the canonical spec, so the hash of a spec
// without it is unchanged. "surrogate_clusters": k in 1..5 (optimize/surrogate.h kLocalCentres)
// splits the surrogate's local points (its last third) over the k best distinct clusters: the
// point proposed when n points of the surrogate phase exist looks only around centre n mod k
// (0: the best feasible point's); 0 (the default, absent from the canonical spec) looks around
// every centre at once, so that one cluster's unexplored spread can take the whole local budget.
// "surrogate_stall": W in 0..L-1 (and at most optimize/surrogate.h kMaxStall), L = M -
// local_third_start(M) the length of the surrogate's local third for "surrogate" M (the least n
// with n >= (1 - 1/3) M in double arithmetic: 1 - 1/3 rounds above 2/3, so for many multiples
// of 3, e.g. M = 30 or 120, that is 2 M / 3 + 1; M = 120 gives L = 39). A W >= L is rejected: the rule acts only
// after the third's first W points, so it would never fire, yet W would change the spec's hash.
// In the surrogate's local third, a point whose last W points
// (of the screen and the surrogate) did not raise the best feasible score is proposed as in the
// global phase instead (every candidate, the latent EI); 0 (the default, absent from the
// canonical spec) keeps every local point local.
// "edge": E > 0 puts E points after the surrogate's (after the screen's without one) and before
// the local searches: bisections of segments from the best feasible point b towards infeasible
// points near it (optimize/optimizer.h, 2c), for an optimum that sits on the feasibility boundary
// with the objective rising towards the infeasible side. max_evaluations must hold screen +
// surrogate + edge; 0 (the default) leaves the key out of the canonical spec, so older hashes hold.
// Why: the stable period-1 region of the outdoor robot is patchy, and a local method started in
// one pocket stays there; the screen looks everywhere first. The defaults (screen, refine,
// refine_step, refine_from) are those measured best without a surrogate on the two outdoor
// designs over seeds 1..5 (docs/optimize.md, bench/optimize_seeds.py): 60 / 3 / 0.05 / mixed
// beat the grid's best period-1 speed in 4 of 5 seeds on the first-estimate design and 1 of 5
// on the calibrated one. The shipped outdoor spec now uses screen 30 + surrogate 120 instead
// (docs/optimize.md: the table per seed); surrogate stays 0 by default so that every spec
// without the key runs and hashes as before.
//
// Integer variables. NLopt searches a continuous interval [lo, hi]; the evaluation rounds the
// coordinate to the nearest integer (halves away from zero) and clamps it to
// [ceil(lo), floor(hi)], which must hold at least one integer. The point's key, seed, history
// row and every coupled path use the rounded value, so points that round alike are one point
// (simulated once, the others served from the cache). Local methods see the resulting plateaus
// as a flat function and may stop at once; the global ones (GN_DIRECT_L, GN_CRS2_LM, GN_ISRES)
// suit integer variables better.
//
// Defaults are chosen for an expensive simulation: the budget (max_evaluations) is the main
// stopping criterion; xtol_rel = 1e-4 stops a local search that has converged in the variables;
// ftol_rel is off, since on a simulated (possibly noisy) objective a relative-change test
// fires by chance; set it when the objective is smooth.
// The default algorithm, GN_DIRECT_L, is global and deterministic (no seed needed to repeat it).
//
// The reader is doe's (doe/spec_reader.h): "base", "simulation", numbers, integers, paths and
// "couple" are read and checked exactly as in a study file.
//
// Validation happens entirely in load_spec, before any run: every key is known, every value has
// its type and range, every path (variables, couple, base.set, simulation.*) is accepted by the
// PathValidator, no path is set twice, and the base design file is read (its bytes go into the
// hash). Errors are InputErrors naming the file and the key, e.g.
// "opt.json: key 'variables[0].bounds': got [1,0], expected [lo, hi] with lo < hi".
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "doe/study.h"
#include "optimize/uncertainty.h"

namespace sprawl::opt {

// The algorithms a spec may name (NLopt names without the NLOPT_ prefix).
// (GN_AGS is not offered: NLopt 2.7.1's AGS refuses the vector constraint used here with
// NLOPT_INVALID_ARGS, measured on the outdoor spec; docs/optimize.md.)
inline const std::vector<std::string> kAlgorithms = {"GN_DIRECT_L", "GN_CRS2_LM",    "GN_ISRES", "LN_BOBYQA",
                                                     "LN_COBYLA",   "LN_NELDERMEAD", "LN_SBPLX"};
// Those that take constraints natively (the others get the barrier of optimize/optimizer.h).
inline const std::vector<std::string> kConstrainedAlgorithms = {"GN_ISRES", "LN_COBYLA"};

// SCREEN+<local> defaults (see "SCREEN" above; chosen by measurement, docs/optimize.md).
inline constexpr int kDefaultScreen = 60;
inline constexpr int kDefaultRefine = 3;
inline constexpr double kDefaultRefineStep = 0.05;
inline constexpr const char* kDefaultRefineFrom = "mixed";

struct Variable {
  std::string path;
  double lo = 0, hi = 0;  // bounds; integer variables take values in [ceil(lo), floor(hi)]
  bool integer = false;
  std::string unit;
  bool has_start = false;
  double start = 0;                   // x0 of a single (non-MULTISTART) search; the midpoint unless given
  std::vector<doe::Coupling> couple;  // paths set to scale * this variable, sorted by path
};

struct Constraint {
  enum class Kind { equals_bool, equals_number, min, max };
  std::string response;
  Kind kind = Kind::min;
  bool target_bool = true;  // equals_bool
  double bound = 0;         // equals_number target, min or max
  double tolerance = 0;     // holds when violation <= tolerance
  double confidence = 0;    // stable_fraction only: > 0 constrains its lower confidence bound
  std::string label;        // "period1==true", "g<=0.5", "speed_min>=0.1", "strides==10"

  // The response whose value is constrained: stable_fraction_lower for a confidence bound.
  std::string measured() const { return confidence > 0 ? kStableFractionLower : response; }
};

// Every variable's couplings in one list, with the variable each follows.
struct Coupling : doe::Coupling {
  std::string of;    // the variable's path
  int variable = 0;  // index of `of` in Spec::variables
};

struct Spec {
  std::string file;  // the spec file, for messages
  std::string name;
  std::string base_design;                                             // resolved path ("" = none: the CLI's defaults)
  nlohmann::ordered_json base_set = nlohmann::ordered_json::object();  // path -> value, sorted
  nlohmann::ordered_json simulation = nlohmann::ordered_json::object();  // key -> value, sorted
  std::vector<Variable> variables;
  std::string objective = "speed";  // the response NLopt optimizes (a statistic's name, see "Robust design")
  bool maximize = true;
  std::string response = "speed";         // the run's response it is computed from (= objective without a statistic)
  std::string statistic;                  // "" (the nominal run's value), "mean" or "quantile"
  double q = 0;                           // the quantile's level, in (0, 1)
  Uncertainty uncertainty;                // enabled: robust design
  std::vector<double> compare;            // a point to re-evaluate beside the optimum (empty: none)
  std::vector<Constraint> constraints;    // without the implied status_ok
  std::vector<Coupling> couple;           // sorted by path
  std::string algorithm = "GN_DIRECT_L";  // as written: "LN_SBPLX" or "MULTISTART:LN_SBPLX"
  std::string nlopt_algorithm;            // the NLopt algorithm of each search: "LN_SBPLX"
  bool multistart = false;
  int starts = 1;
  bool screened = false;        // "SCREEN+<local>": a space-filling screen, then local searches from its best
  int screen = kDefaultScreen;  // screen points (part of max_evaluations)
  int refine = kDefaultRefine;  // local searches, from the best screen points
  int surrogate = 0;            // points proposed by the surrogate after the screen (optimize/surrogate.h; 0: none)
  int surrogate_clusters = 0;   // its local points cycle over this many clusters, one per point (0: all at once)
  int surrogate_stall = 0;      // a local proposal is global when the last this many points did not improve (0: off)
  int edge = 0;                 // points bisecting segments from the best feasible point to infeasible ones (0: none)
  double refine_step = kDefaultRefineStep;       // their initial step, fraction of each range (0: NLopt's)
  std::string refine_from = kDefaultRefineFrom;  // which screen points: "feasible", "objective", "mixed"
  int max_evaluations = 100;
  double max_time_s = 0;
  double ftol_rel = 0, xtol_rel = 1e-4;
  std::uint64_t seed = 1;
  nlohmann::ordered_json canonical;  // the spec with defaults filled in: "the spec as run"
  std::string hash;                  // 16 hex digits, see spec_hash

  bool native_constraints() const;  // nlopt_algorithm is one of kConstrainedAlgorithms
};

// The design a run starts from, for a base design path as resolved ("" = none): the uncertainty's
// nominal values (the default intervals are placed on it, explicit ones checked against it).
// Without one, the file is read by load_scenario and "" is the built-in Scenario{}; the CLI passes
// its own resolver ("" = the shipped default design, apps).
using DesignResolver = std::function<Scenario(const std::string& design)>;

// Reads and validates a spec file; relative paths inside it are relative to its folder.
Spec load_spec(const std::string& file, const doe::PathValidator& validate, const DesignResolver& design = nullptr);
// The same from parsed JSON; `file` names the spec in messages and anchors relative paths.
Spec parse_spec(const nlohmann::json& spec, const std::string& file, const doe::PathValidator& validate,
                const DesignResolver& design = nullptr);

// FNV-1a 64 (doe::study_hash) of the canonical spec without "name", "description",
// "max_evaluations" and "max_time_s", and of the base design file's bytes. The left-out keys
// change no evaluation and no point NLopt asks for before it stops, so a journal stays valid
// when only they change: raising max_evaluations and running again continues the search.
std::string spec_hash(const nlohmann::ordered_json& canonical, const std::string& base_design_bytes);

}  // namespace sprawl::opt
