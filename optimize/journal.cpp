#include "optimize/journal.h"

#include "core/error.h"

namespace sprawl::opt {

namespace {

using nlohmann::json;

// 2: the signed speed (2026-12-24). Older journals are refused (doe::journal_header_hash).
constexpr int kJournalVersion = 2;

std::string header_line(const Spec& spec) {
  nlohmann::ordered_json h = {
      {"journal", "sprawl-optimize"}, {"version", kJournalVersion}, {"spec", spec.name}, {"hash", spec.hash}};
  return h.dump();
}

void check_header(const std::string& path, const std::string& line, const Spec& spec) {
  const std::string hash = doe::journal_header_hash(path, line, "optimize", kJournalVersion);
  if (hash != spec.hash)
    throw InputError(path, "hash",
                     "this journal was written by a different optimize spec (journal hash " + hash + ", spec '" +
                         spec.file + "' hash " + spec.hash +
                         "): the spec or its base design changed. Use another output directory, or delete the "
                         "journal to start over");
}

}  // namespace

EvaluationJournal::EvaluationJournal(const std::string& path, const Spec& spec, bool quiet)
    : path_(path),
      jsonl_(path,
             {"optimize", "another process is optimizing into the same directory (the journal is locked)",
              "its point will be simulated again"},
             {[&](const std::string& line) { check_header(path, line, spec); },
              [this](const std::string& line, std::size_t line_no, bool last) {
                return accept_record(line, line_no, last);
              },
              [&] { return header_line(spec); }},
             quiet) {}

EvaluationJournal::~EvaluationJournal() = default;  // closing the file releases the flock

bool EvaluationJournal::accept_record(const std::string& line, std::size_t line_no, bool last) {
  const nlohmann::ordered_json r = nlohmann::ordered_json::parse(line, nullptr, false);
  const bool shaped = r.is_object() && r.contains("key") && r["key"].is_string() && r.contains("status") &&
                      r["status"].is_string() && r.contains("failure_reason") && r["failure_reason"].is_string() &&
                      r.contains("responses") && r.contains("seed") && r["seed"].is_number_unsigned();
  const std::string key = "line " + std::to_string(line_no);
  if (!shaped) {
    if (last) return false;
    throw InputError(path_, key, "not an evaluation record, and not the last line: the journal is damaged");
  }
  const std::string point = r["key"].get<std::string>();
  if (!records_.emplace(point, r).second)
    throw InputError(path_, key, "point " + point + " appears twice: the journal is damaged");
  return true;
}

void EvaluationJournal::append(const std::string& line) {
  std::lock_guard<std::mutex> lock(mutex_);
  jsonl_.append(line);
}

}  // namespace sprawl::opt
