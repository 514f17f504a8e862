// The MPI work pool: rank 0 hands out tasks to the worker threads of every rank, on request.
//
// Protocol (MPI_COMM_WORLD, all messages are char strings):
//   worker -> 0  kHello   "J"             the worker has J threads (J free slots)
//   0 -> worker  kTask    "ID\nTEXT"      compute TEXT (one slot of that rank becomes busy)
//   worker -> 0  kResult  "ID\nRESULT"    the answer to task ID (its slot is free again)
//   0 -> worker  kStop    ""              no more work: the worker returns from serve()
// Dynamic scheduling: a task goes to a free slot as soon as one exists, in submission order,
// so ranks that drew cheap runs (a nose dive ends early) simply ask for more.
//
// Rank 0 computes too: `local_jobs` threads of rank 0 take tasks from the same queue and run the
// task's local closure (the same computation as the workers' function). The MPI calls are all
// made by one dispatcher thread (MPI_THREAD_SERIALIZED is enough). Idle waiting is a poll
// (MPI_Iprobe, then a 1 ms sleep on a condition variable), not Open MPI's busy-waiting
// blocking receive, so an idle master or worker costs no core on an oversubscribed node.
//
// Failure: a rank that dies takes its slots' tasks with it; Open MPI's mpirun (like srun) then
// ends the whole job. Nothing here tries to survive that: the DOE journal on rank 0 keeps every
// run that came back, and a resumed study computes the rest.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace sprawl::mpi {

struct Task {
  std::string text;                       // what a worker rank gets
  std::function<std::string()> local;     // the same computation, on rank 0 (must not throw)
  std::function<void(std::string)> done;  // the answer; called on a pool thread (must not throw)
  std::uint64_t batch = 0;                // for cancel()
};

// Rank 0 only, in a job of size() > 1.
class Pool {
 public:
  explicit Pool(int local_jobs);
  ~Pool();  // waits for tasks under way, sends kStop to every worker
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  void submit(Task task);
  std::uint64_t new_batch() { return ++batches_; }
  // Drops the tasks of `batch` not yet handed out (their `done` is never called); returns how many.
  std::size_t cancel(std::uint64_t batch);
  int local_jobs() const { return local_jobs_; }

 private:
  void dispatch();
  void local_worker();
  bool poll_one();  // one message received and handled

  int local_jobs_;
  int ranks_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Task> queue_;
  std::map<std::uint64_t, std::function<void(std::string)>> in_flight_;  // id -> done
  std::vector<int> free_;                                                // free slots per rank (index 0 unused)
  std::uint64_t next_id_ = 0, batches_ = 0;
  int local_busy_ = 0;
  bool stopping_ = false;
  std::thread dispatcher_;
  std::vector<std::thread> locals_;
};

// Worker ranks: computes the tasks rank 0 sends on `jobs` threads with `compute` (text in,
// result out; must not throw) until rank 0 says stop.
// For tests: SPRAWL_MPI_TEST_DIE_AFTER=N makes rank 1 kill itself (SIGKILL) when it receives a
// task after having sent N results: a rank dying with a run in hand.
void serve(int jobs, const std::function<std::string(const std::string&)>& compute);

// Rank 0, when no Pool was made (it failed before): tells every worker to stop waiting.
void release_workers();

}  // namespace sprawl::mpi
