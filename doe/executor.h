// Who computes a study's runs: the runner (doe/runner.h) decides which runs are pending and
// journals what comes back; an executor decides where and when each pending run is computed.
//
//   executor.run(indices, task, on_done)
//     computes task(i) for every i of `indices` exactly once, in any order, on any thread (or,
//     for an executor that has workers elsewhere, in another process that rebuilds the same
//     task from the same study: only i goes out and task(i)'s text comes back), and calls
//     on_done(i, text) for each as soon as it is known. on_done calls never overlap (they may
//     come from any thread). Returns when every index is done.
//     If on_done throws, no further task is started, the tasks under way are waited for (their
//     results dropped) and the exception is rethrown from run().
//     task(i) must not throw (the runner's task turns every evaluator failure into a record).
//
// ThreadExecutor is the single-process implementation: `jobs` std::threads pulling indices from
// an atomic counter. The MPI implementation is in mpi/ (only built with SPRAWL_WITH_MPI); doe/
// never includes MPI headers.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace sprawl::doe {

// One run: its index in, its result record (one JSON object, as journaled) out.
using RunTask = std::function<std::string(std::size_t index)>;
using RunDone = std::function<void(std::size_t index, const std::string& record)>;

class RunExecutor {
 public:
  virtual ~RunExecutor() = default;
  virtual void run(const std::vector<std::size_t>& indices, const RunTask& task, const RunDone& on_done) = 0;
  // "4 threads", "3 ranks x 2 threads": for the CLI's opening line.
  virtual std::string describe() const = 0;
};

class ThreadExecutor : public RunExecutor {
 public:
  // jobs: worker threads, 0 = one per hardware thread; never more threads than indices.
  explicit ThreadExecutor(int jobs) : jobs_(jobs) {}
  void run(const std::vector<std::size_t>& indices, const RunTask& task, const RunDone& on_done) override;
  std::string describe() const override;

 private:
  int jobs_;
};

// body(i) for i in [0, count) on a ThreadExecutor(jobs): the one thread pool of the project for
// work inside a process (Floquet map evaluations, MULTISTART searches, explain's fits). body must
// not throw: keep each index's exception (std::exception_ptr) and rethrow after, in index order.
void parallel_for(std::size_t count, int jobs, const std::function<void(std::size_t)>& body);

}  // namespace sprawl::doe
