// A study: one JSON file that says which design points to simulate (docs/architecture.md, "Study file").
//
//   {"name": "battery",                                    optional; default: the file's stem
//    "description": "...",                                 optional, free text
//    "base": {"design": "../designs/outdoor_sprawl.json",  optional; relative to the study file
//             "set": {"gait.stride_period": 0.13}},        optional; path -> value for every run
//    "factors": [{"path": "battery.mass", "unit": "kg", "levels": [0.02, 0.06, 0.10]},
//                {"path": "battery.x", "unit": "m", "range": [-0.10, 0.03], "count": 5,
//                 "scale": "linear"},                      "linear" (default) or "log"
//                {"path": "hip.stiffness", "unit": "N*m/rad", "levels": [0.05, 0.1],
//                 "type": "continuous",                    default: continuous for numbers,
//                                                          discrete for strings and bools
//                 "couple": {"hip.damping": {"scale": 0.0046}}}],  hip.damping = 0.0046 * value
//    "design": {"type": "full_factorial"},                 see below
//    "replicates": 1,                                      optional, >= 1
//    "seed": 1,                                            optional, integer >= 0
//    "responses": ["speed", {"name": "period1", "unit": "-"}],
//    "simulation": {"duration": 3.0, "dt": 1e-4}}          optional; key k becomes path simulation.k
//
// Design types and their keys (defaults in brackets):
//   full_factorial        every combination of every factor's levels (mixed level counts).
//   fractional_factorial  "generators": ["D=AB", "E=-AC"] or "resolution": 3|4|5...; two levels
//                         per factor; letters A, B, ... follow the factor order.
//   latin_hypercube       "samples": n, "seed" [study seed], "centered" [false].
//   central_composite     "alpha": "face" | "rotatable" | number ["face" = 1], "allow_outside"
//                         [false], "center_points" [1]; full 2^k factorial core.
//   box_behnken           "center_points" [1]; k >= 3.
//   matrix                "csv": "points.csv" (relative to the study file): a header with every
//                         factor path once, then one design point per row, in factor values.
// Coded levels map onto a continuous factor's interval [lo, hi] = [smallest, largest level]
// (the range bounds for a range): -1 -> lo, 0 -> the midpoint, +1 -> hi, linearly, or
// geometrically for "scale": "log". Latin hypercube samples spread over [lo, hi] the same way.
// Interpolated values (range levels, centers, samples) are rounded to 15 significant digits,
// so tables show -0.2 rather than -0.20000000000000004; the ends are the user's numbers exactly.
// The default face-centered CCD (alpha = 1) keeps every point inside [lo, hi]; axial points
// beyond it (alpha > 1) are refused unless "allow_outside": true, since the factor's interval
// is the user's statement of where the model may be run. Discrete factors take only their
// listed levels: a fractional factorial needs exactly two (first = low), and the designs that
// need intermediate values (LHS, CCD, Box-Behnken) refuse them. A matrix design's values must be
// inside [lo, hi] (continuous) or among the levels (discrete).
//
// Validation happens entirely in load_study, before any run: every key is known, every path is
// accepted by the PathValidator, and the design matrix is built. Errors are InputErrors naming
// the file and the key, e.g. "study.json: key 'factors[1].levels': got [], expected ...".
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "doe/spec_reader.h"  // PathValidator, Coupling

namespace sprawl::doe {

// A study's runs are capped: the journal and the table of every run are held in memory, and a
// million runs of a simulation taking seconds is already months of CPU time.
constexpr std::size_t kMaxRuns = 1'000'000;

struct Factor {
  std::string path;
  std::string unit;
  std::vector<nlohmann::json> levels;  // as listed, or expanded from range + count
  bool continuous = true;              // designs may use any value in [lo, hi]
  bool log_scale = false;              // "scale": "log": coded levels are spaced geometrically
  double lo = 0, hi = 0;               // smallest and largest level (numeric factors only)
  std::vector<Coupling> couple;

  bool numeric() const { return levels.front().is_number(); }
  // The value a fraction t of the way from lo to hi (linear or log); exactly the smallest and
  // largest listed level at t = 0 and t = 1, so two-level designs reproduce the user's numbers.
  nlohmann::json value_at(double t) const;
};

struct Response {
  std::string name;
  std::string unit;
};

struct Study {
  std::string file;  // the study file, for messages
  std::string name;
  std::string base_design;            // the base design file, resolved ("" = none: the CLI's defaults)
  nlohmann::ordered_json base_set;    // path -> value for every run, sorted by path
  nlohmann::ordered_json simulation;  // key -> value, sorted by key
  std::vector<Factor> factors;
  std::vector<std::vector<nlohmann::json>> points;  // the design matrix in factor values
  nlohmann::ordered_json design_summary;            // runs, and per type e.g. the alias structure
  int replicates = 1;
  std::uint64_t seed = 1;
  std::vector<Response> responses;
  nlohmann::json canonical;  // the study with defaults filled in and sorted keys: "the study as run"
  std::string hash;          // 16 hex digits, see study_hash

  std::size_t runs() const { return points.size() * static_cast<std::size_t>(replicates); }
};

// What one run must compute: the CLI builds the scenario from base design + `set` and simulates.
struct RunRequest {
  int run_index = 0;
  int replicate = 0;
  std::uint64_t seed = 0;
  nlohmann::ordered_json set;      // path -> value: base "set", simulation.<key>, factor values, coupled paths
  nlohmann::ordered_json factors;  // factor path -> value (the design point)
};

// Reads and validates a study file; relative paths inside it are relative to its folder.
Study load_study(const std::string& file, const PathValidator& validate);
// The same from parsed JSON; `file` names the study in messages and anchors relative paths.
Study parse_study(const nlohmann::json& spec, const std::string& file, const PathValidator& validate);

// Run r is design point r % points with replicate r / points: the whole design runs once before
// any replicate, so an interrupted study already covers the design. Its seed is
// run_seed(study.seed, r) (doe/seed.h).
RunRequest make_request(const Study& study, std::size_t run_index);
std::vector<RunRequest> expand(const Study& study);

// FNV-1a 64 of the canonical JSON without "name" and "description" (they change no run), the
// base design file's bytes and the matrix CSV's bytes. It detects a changed study, it is not
// a cryptographic hash.
std::string study_hash(const nlohmann::json& canonical, const std::string& base_design_bytes,
                       const std::string& matrix_bytes);

}  // namespace sprawl::doe
