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

// ---- Reading a results table back (sprawl analyze, sprawl plot): the one reader of the format ----
struct TableColumn {
  std::string name, unit, role;  // role: "factor", "response" or "meta"
};
struct ResultTable {
  std::string source;                             // the file, for messages
  std::string study, hash;                        // study.name and study.hash ("" when absent)
  std::vector<TableColumn> columns;               // in the table's order
  nlohmann::json rows = nlohmann::json::array();  // one object per run, each with "status"

  const TableColumn* find(const std::string& name) const;
  std::vector<TableColumn> with_role(const std::string& role) const;
};
// Checks the structure (an object; "columns": [{"name", "role", "unit"?}] with role one of the
// three; "rows": [{"status", ...}]) and throws InputError naming `source` and the key otherwise.
ResultTable read_result_table(const nlohmann::json& results, const std::string& source);

}  // namespace sprawl::doe
