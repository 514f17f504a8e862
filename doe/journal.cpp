#include "doe/journal.h"

#include "core/error.h"

namespace sprawl::doe {

namespace {

using nlohmann::json;

// 2: the signed speed (2026-12-24). Older journals are refused (journal_header_hash).
constexpr int kJournalVersion = 2;

std::string header_line(const Study& study) {
  nlohmann::ordered_json h = {{"journal", "sprawl-doe"},
                              {"version", kJournalVersion},
                              {"study", study.name},
                              {"hash", study.hash},
                              {"runs", study.runs()}};
  return h.dump();
}

// The header of an existing journal; InputError if it is not ours or belongs to another study.
void check_header(const std::string& path, const std::string& line, const Study& study) {
  const std::string hash = journal_header_hash(path, line, "doe", kJournalVersion);
  if (hash != study.hash)
    throw InputError(path, "hash",
                     "this journal was written by a different study (journal hash " + hash + ", study '" + study.file +
                         "' hash " + study.hash +
                         "): the study, its base design or its matrix CSV changed (or the journal "
                         "predates the units given to the speed_cv, period1_residual and grf_* responses). "
                         "Use another output directory, or delete the journal to start over");
}

}  // namespace

Journal::Journal(const std::string& path, const Study& study, bool quiet)
    : path_(path),
      records_(study.runs()),
      jsonl_(path,
             {"doe", "another process is running this study in the same directory (the journal is locked)",
              "its run will be redone"},
             {[&](const std::string& line) { check_header(path, line, study); },
              [this](const std::string& line, std::size_t line_no, bool last) {
                return accept_record(line, line_no, last);
              },
              [&] { return header_line(study); }},
             quiet) {}

Journal::~Journal() = default;  // closing the file releases the flock

// Stores a run line; false if it is torn (only allowed on the last line).
bool Journal::accept_record(const std::string& line, std::size_t line_no, bool last) {
  const json r = json::parse(line, nullptr, false);
  const bool shaped = r.is_object() && r.contains("run_index") && r["run_index"].is_number_unsigned() &&
                      r.contains("status") && r.contains("responses");
  const std::string key = "line " + std::to_string(line_no);
  if (!shaped) {
    if (last) return false;
    throw InputError(path_, key, "not a run record, and not the last line: the journal is damaged");
  }
  const std::size_t index = r["run_index"].get<std::size_t>();
  if (index >= records_.size())
    throw InputError(path_, key,
                     "run " + std::to_string(index) + " is outside this study's " + std::to_string(records_.size()) +
                         " runs: the journal is damaged");
  if (!records_[index].is_null())
    throw InputError(path_, key, "run " + std::to_string(index) + " appears twice: the journal is damaged");
  records_[index] = r;
  return true;
}

}  // namespace sprawl::doe
