// The evaluation journal DIR/evaluations.jsonl: what makes an optimization survive a crash.
// It follows the discipline of the DOE run journal (doe/journal.h):
//
// Line 1 is a header {"journal": "sprawl-optimize", "version": 1, "spec": NAME, "hash": HASH}
// (HASH = Spec::hash, optimize/spec.h). Every further line is one simulated point:
// {"key", "point", "seed", "status", "failure_reason", "responses", "wall_time_s"}, where "key"
// is the canonical point (optimize/optimizer.h) and "point" maps variable paths to the values run.
// A robust design's validation of a candidate (optimize/uncertainty.h, "Validation") is a line of
// the same shape whose key is "validation:" + the candidate's key, with "validation_of" its key.
// A line is written with one fwrite, then fflush and fsync, before its value is handed to NLopt,
// so a point is either wholly in the file or not at all.
//
// Opening an existing journal:
//   - a header with another hash is refused (InputError): another spec (or base design) wrote it;
//   - a kill (even kill -9) can only tear the last line: it is dropped and the file truncated
//     after the last whole line, so that point is simulated again; any other bad line is refused;
//   - a key seen twice is refused (the optimizer never writes one twice).
// The file is held under an exclusive flock() while open: a second process optimizing into the
// same directory is refused; the kernel drops the lock when the holder dies.
#pragma once

#include <cstdio>
#include <map>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "doe/jsonl_journal.h"
#include "optimize/spec.h"

namespace sprawl::opt {

class EvaluationJournal {
 public:
  // Opens or creates the journal of `spec` at `path`; a note on stderr about a dropped torn line
  // unless `quiet`.
  EvaluationJournal(const std::string& path, const Spec& spec, bool quiet);
  ~EvaluationJournal();
  EvaluationJournal(const EvaluationJournal&) = delete;
  EvaluationJournal& operator=(const EvaluationJournal&) = delete;

  // The records read back from the file, by key.
  const std::map<std::string, nlohmann::ordered_json>& records() const { return records_; }

  // Appends one line (a JSON object without line breaks) and makes it durable. Thread-safe.
  void append(const std::string& line);

 private:
  bool accept_record(const std::string& line, std::size_t line_no, bool last);

  std::string path_;
  std::map<std::string, nlohmann::ordered_json> records_;
  std::mutex mutex_;
  doe::JsonlJournal jsonl_;  // last: opening it reads the records through accept_record
};

}  // namespace sprawl::opt
