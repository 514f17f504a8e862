// DOE studies and optimizations over MPI ranks: what `mpirun -np N sprawl doe|optimize ...`
// runs. Every rank parses the same command line and study (or spec) and builds the same
// evaluator; rank 0 owns the journal, the tables and stdout/stderr; the other ranks only compute.
//
//   Session in main():  MPI_Init_thread (SERIALIZED) when the process was started by an MPI
//                       launcher (mpirun, srun: OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_RANK is
//                       set), so that a plain `sprawl ...` of the MPI build is one process.
//   run_study:          rank 0: doe::run_study with an Executor (below), so journal, resume,
//                       hash check and tables are the single-process runner's, byte for byte;
//                       other ranks: serve run indices with doe::run_record until rank 0 is done.
//   optimize:           rank 0: opt::optimize with an evaluator that sends each request to the
//                       pool (the MULTISTART searches run as threads on rank 0, one per slot of
//                       the job, and each evaluation goes to a free slot); other ranks: serve.
//   distribute:         the same for any verb whose work is calls of one function (text in, text
//                       out) from threads of rank 0: `sprawl calibrate` (distribute_evaluator:
//                       the calibration's runs) and `sprawl explain` (its summary function). The
//                       verb runs on rank 0 with `slots` threads, each call going to a free slot.
// Rank 0 computes too, on `jobs` threads (like every other rank); its dispatcher thread sleeps
// while it waits. `jobs` = 0: one thread per hardware thread of that rank's node.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "doe/executor.h"
#include "doe/runner.h"
#include "optimize/optimizer.h"

namespace sprawl::mpi {

class Pool;

// Started by a launcher: MPI is initialized; otherwise everything below sees one rank.
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  // The exit code of main: on rank 0, workers still waiting for work are released first.
  int finish(int code);

 private:
  bool initialized_ = false;
};

int rank();        // 0 without MPI
int size();        // 1 without MPI
bool is_worker();  // rank() != 0

// The doe::RunExecutor over a Pool: every index is a task "INDEX"; the worker ranks compute
// run_record themselves from their own copy of the study.
class Executor : public doe::RunExecutor {
 public:
  Executor(Pool& pool, int jobs_per_rank) : pool_(pool), jobs_(jobs_per_rank) {}
  void run(const std::vector<std::size_t>& indices, const doe::RunTask& task, const doe::RunDone& on_done) override;
  std::string describe() const override;

 private:
  Pool& pool_;
  int jobs_;
};

// Threads per rank for `jobs` (0: hardware threads).
int threads_per_rank(int jobs);

// All ranks call these with the same arguments. Rank 0 returns what the single-process call
// returns (run_study: true); the others return when rank 0 is done (false / nullopt).
bool run_study(const doe::Study& study, const doe::Evaluator& evaluate, doe::RunOptions options);
std::optional<opt::Result> optimize(const opt::Spec& spec, const doe::Evaluator& evaluate, opt::Options options);

// A computation as text: what a task carries out to a rank and back.
using TextFn = std::function<std::string(const std::string&)>;

// All ranks call this with the same `jobs` and an equivalent `compute`. Worker ranks serve
// `compute` on threads_per_rank(jobs) threads until rank 0 is done, and return false. Rank 0
// calls body(remote, slots) and returns true: remote(text) is compute(text) on a free slot of some
// rank (rank 0's own threads included); it may be called from any thread, blocks until the answer,
// and rethrows what compute threw there (an InputError as an InputError with its file and key, any
// other exception as std::runtime_error with its what()). slots = size() * threads_per_rank(jobs):
// run body on that many threads to keep every slot busy.
bool distribute(int jobs, const TextFn& compute, const std::function<void(const TextFn& remote, int slots)>& body);

// distribute() for a doe::Evaluator: body gets an evaluator that runs each request on a free slot.
bool distribute_evaluator(int jobs, const doe::Evaluator& evaluate,
                          const std::function<void(const doe::Evaluator& remote, int slots)>& body);

// The wire format of an evaluation (JSON text): a RunRequest out; a RunRecord, or {"error": what}
// (with "input_error": {file, key} for an InputError) when the evaluator threw, back. Exposed for
// tests.
std::string request_text(const doe::RunRequest& request);
doe::RunRequest request_from_text(const std::string& text);
std::string evaluate_to_text(const doe::Evaluator& evaluate, const doe::RunRequest& request);
// Throws InputError for {"error", "input_error"}, std::runtime_error for {"error"}.
doe::RunRecord record_from_text(const std::string& text);

}  // namespace sprawl::mpi
