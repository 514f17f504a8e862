// The study runner: every run of a study, on every core, journaled so that it survives a crash.
//
// run_study(study, evaluate, options):
//   1. opens DIR/runs.jsonl (doe/journal.h): refuses another study's journal, drops a torn
//      last line, and takes the runs already in it as done;
//   2. runs the others through an executor (doe/executor.h): by default `jobs` std::threads
//      (0: std::thread::hardware_concurrency()) that pull run indices from an atomic counter,
//      or options.executor (e.g. mpi/'s, which spreads them over MPI ranks whose workers
//      compute run_record(study, evaluate, i) themselves); each run is one fresh call of the evaluator
//      with make_request(study, index) (doe/study.h), whose seed depends only on the study
//      seed and the run index, never on scheduling;
//   3. appends each finished run to the journal (fflush + fsync) before counting it as done;
//   4. writes DIR/results.json, DIR/results.csv and DIR/timing.json (doe/results.h).
// Killed at any moment and started again, it does exactly the runs not yet journaled, and the
// tables it writes are byte-identical to those of an uninterrupted run.
//
// A run never stops the study. Its row gets one of these statuses:
//   ok         the evaluator said ok and every response is a finite number, a bool or null;
//   unstable   the evaluator said so (e.g. the robot nose-dived or flipped);
//   timeout    the evaluator said the run exceeded its time limit (the runner cannot stop a
//              thread, so the time limit is the evaluator's to enforce);
//   failed     the evaluator said so, threw, returned an unknown status, or said ok but left
//              out a response or gave one that is not a number, bool or null;
//   nonfinite  the evaluator said so, or said ok but a response is NaN or infinite.
// Non-finite response values are stored as null; failure_reason says what happened ("" for ok).
//
// Progress (done/total, failures so far, ETA) goes to stderr when it is a terminal and
// `quiet` is false; notes (resuming, a dropped torn line) go to stderr unless `quiet`. Memory: the study's design
// matrix and one record per run; requests are built when a worker takes them.
#pragma once

#include <cstddef>
#include <functional>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "doe/study.h"

namespace sprawl::doe {

struct RunRecord {
  std::string status = "ok";  // ok | unstable | failed | timeout | nonfinite
  std::string failure_reason;
  nlohmann::ordered_json responses;  // name -> value (number, bool or null)
};

// Computes one run. May throw (the run becomes a failed row); must be thread-safe.
using Evaluator = std::function<RunRecord(const RunRequest&)>;

class RunExecutor;  // doe/executor.h

struct RunOptions {
  int jobs = 0;                     // worker threads; 0: one per hardware thread
  bool quiet = false;               // no progress or notes on stderr
  std::string out_dir;              // "" = the current directory
  RunExecutor* executor = nullptr;  // who computes the runs; nullptr: a ThreadExecutor(jobs)
};

void run_study(const Study& study, const Evaluator& evaluate, const RunOptions& options);

// One run, computed and checked: make_request(study, run_index), one call of the evaluator (a
// throw becomes a failed record), the status and response checks above, the wall time. Returns
// the run's journal line (JSON text, keys as in doe/journal.h). What every executor computes,
// wherever it runs.
std::string run_record(const Study& study, const Evaluator& evaluate, std::size_t run_index);

// "doe: 12/40 runs, 1 failed, ETA 1m23s"; eta_s < 0 means not yet known.
std::string progress_line(std::size_t done, std::size_t total, std::size_t failed, double eta_s);

// The output folder of a study or search, created if missing, after checking `jobs` (>= 0,
// 0 = one per core); InputError naming the folder or the value otherwise. Shared with optimize/.
std::filesystem::path prepare_out_dir(const std::string& out_dir, int jobs);

// One of the run statuses above (ok, unstable, failed, timeout, nonfinite).
bool known_status(const std::string& status);
// "a, b, c": names for a failure reason.
std::string joined(const std::vector<std::string>& names);

}  // namespace sprawl::doe
