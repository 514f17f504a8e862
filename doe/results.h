// Result tables of a study, written when every run is in the journal.
//
// DIR/results.json
//   {"schema_version": 1,
//    "study": {...the canonical study (doe/study.h)..., "hash": HASH, "design_summary": {...}},
//    "columns": [{"name", "unit", "role": "factor" | "response" | "meta"}, ...],
//    "rows": [{"run_index", "replicate", <factor paths>..., "seed", "status", "failure_reason",
//              <responses>...}, ...]}            one row per run, sorted by run_index
// DIR/results.csv   the same columns and rows, flat (header = column names; null = empty field)
// DIR/timing.json   {"schema_version": 1, "study_hash", "total_wall_time_s",
//                    "runs": [{"run_index", "wall_time_s"}, ...]}
//
// Wall time lives only in the journal and timing.json, never in results.json or results.csv.
// That is the choice that makes the guarantee simple: the same study (and seed) gives
// byte-identical results.json and results.csv whatever the number of jobs and however often it
// was interrupted and resumed, so a user diffing two tables sees no differences at all.
// Byte identity holds because every value in a table is the value read back from the journal
// line, which nlohmann::json prints in a round-trip-exact form, in a fixed column order.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "doe/study.h"

namespace sprawl::doe {

constexpr int kResultsSchemaVersion = 1;

// `records`: one journal record per run (doe/journal.h), indexed by run_index.
nlohmann::ordered_json results_json(const Study& study, const std::vector<nlohmann::json>& records);
std::string results_csv(const nlohmann::ordered_json& results);
nlohmann::ordered_json timing_json(const Study& study, const std::vector<nlohmann::json>& records);

// Writes the three files, each to a temporary name first and then renamed over the old one, so
// a crash while writing never leaves a half table.
void write_tables(const std::string& dir, const Study& study, const std::vector<nlohmann::json>& records);

// Writes `bytes` to a temporary file beside `path`, fsyncs it and renames it into place, so a
// reader never sees a half-written table. Throws std::runtime_error on failure.
void write_atomically(const std::string& path, const std::string& bytes);

}  // namespace sprawl::doe
