// The run journal DIR/runs.jsonl: what makes a study survive a crash.
//
// Line 1 is a header {"journal": "sprawl-doe", "version": 1, "study": NAME, "hash": HASH,
// "runs": N}; every further line is one finished run, as the runner wrote it (doe/runner.h):
// {"run_index", "replicate", "seed", "factors", "status", "failure_reason", "responses",
// "wall_time_s"}. A line is written with one fwrite, then fflush and fsync, before the run
// counts as done, so a run is either wholly in the file or not at all.
//
// Opening an existing journal:
//   - a header with another hash is refused (InputError): the journal belongs to a different
//     study (its JSON, base design or matrix CSV changed) and mixing the two would be wrong;
//   - a kill (even kill -9) can only tear the last line (no '\n', or not a JSON run record):
//     that line is dropped and the file truncated after the last whole line, so the run is
//     done again; any other bad line means the file was damaged, and is refused;
//   - a run index outside the study or seen twice is refused (the runner never writes either).
// The file is held under an exclusive flock() while open, so a second process running the
// same directory is refused rather than interleaving lines; the kernel drops the lock when the
// holder dies, so a killed run never blocks its resumption.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "doe/jsonl_journal.h"
#include "doe/study.h"

namespace sprawl::doe {

class Journal {
 public:
  // Opens or creates the journal of `study` at `path`; prints a note on stderr about a dropped
  // torn line unless `quiet`.
  Journal(const std::string& path, const Study& study, bool quiet);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  // The runs read back from the file, indexed by run_index; null where not yet done.
  std::vector<nlohmann::json>& records() { return records_; }

  // Appends one line (a JSON object without line breaks) and makes it durable.
  void append(const std::string& line) { jsonl_.append(line); }

 private:
  bool accept_record(const std::string& line, std::size_t line_no, bool last);

  std::string path_;
  std::vector<nlohmann::json> records_;
  JsonlJournal jsonl_;  // last: opening it reads the records through accept_record
};

}  // namespace sprawl::doe
