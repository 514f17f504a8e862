// Scenario <-> JSON, and parameter paths ("hip.stiffness", see docs/architecture.md).
//
// A design file is a JSON object whose keys are a subset of the scenario's: what it leaves out
// keeps the paper's default. Unknown keys, values of the wrong type and values outside a field's
// admissible range are errors (InputError) that name the file, the dotted key, the value and
// what was expected. Saving writes every field, so load(save(s)) == s.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/scenario.h"

namespace sprawl {

using Json = nlohmann::ordered_json;

// Reads `j` on top of `base` (defaults when omitted). `source` names the input in messages.
Scenario scenario_from_json(const Json& j, const std::string& source, const Scenario& base = Scenario{});
Json scenario_to_json(const Scenario& s);
// The value of a numeric parameter at a dotted path ("pneumatics.tau") of `s`; NaN when the path
// is not a number of the scenario.
double scenario_number(const Scenario& s, const std::string& path);

// Loads a design file. Throws InputError for a missing or malformed file, naming it.
Scenario load_scenario(const std::string& path);
void save_scenario(const Scenario& s, const std::string& path);

// One settable parameter: dotted path, unit ("-" for none, "" for strings/bools) and kind.
struct ParamInfo {
  std::string path;
  std::string unit;
  std::string kind;  // "number", "integer", "bool", "choice"
  Range range;
  std::vector<std::string> options;  // for choices
};
const std::vector<ParamInfo>& parameter_list();
const ParamInfo* find_parameter(const std::string& path);

// Levenshtein distance of a (its first 128 characters: the distance is quadratic, and a 1 MB key
// must not take seconds) and b. The nearest-name suggestion of every "unknown key" and "unknown
// metric" message uses it.
std::size_t edit_distance(const std::string& a, const std::string& b);

// Throws InputError if `path` is not a parameter; the message lists the nearest valid paths.
void check_parameter_path(const std::string& path, const std::string& source = "--set");

// Parses the text after '=' of a --set: JSON if it parses (numbers, true/false, "strings"),
// otherwise the bare text as a string. Invalid UTF-8, nesting deeper than kMaxJsonDepth and
// numbers beyond a double are an InputError naming "--set" and `key` (core/json_io.h).
Json parse_set_value(const std::string& text, const std::string& key = "");

// Applies path=value overrides in order. `source` names where they came from in messages.
Scenario apply_overrides(const Scenario& s, const std::vector<std::pair<std::string, Json>>& sets,
                         const std::string& source = "--set");

// Parses "PATH=VALUE". Throws InputError without '='.
std::pair<std::string, Json> parse_set_argument(const std::string& arg);

// Run size (docs/input_limits.md): a run integrates duration / dt steps and records
// duration * record_rate trajectory samples plus duration / stride_period strobe samples. More
// than kMaxRunSteps steps, or a recording beyond kMaxRecordBytes, is refused before the run
// with the number it would need (not a std::bad_alloc after a long wait, nor an overflowed
// step count that ends the run at once).
inline constexpr double kMaxRunSteps = 1e9;
inline constexpr double kMaxRecordBytes = 4.0 * 1024 * 1024 * 1024;  // 4 GiB
void check_run_size(const Scenario& s, const std::string& source);

// Cross-field checks the per-field ranges cannot express (mu_d <= mu_s, leg inertia larger than
// its point masses, duration long enough to analyse). Throws InputError.
void validate_scenario(const Scenario& s, const std::string& source);

}  // namespace sprawl
