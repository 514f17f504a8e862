// The executor interface (doe/executor.h): the thread pool runs every index once with on_done
// calls that never overlap, stops on an on_done failure, and the runner takes any executor (an
// out-of-order one, as MPI ranks finishing in any order would be) with byte-identical tables.
#include "doe/executor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <set>
#include <stdexcept>
#include <thread>

#include "doe/runner.h"
#include "doe_test_util.h"

namespace sprawl::doe {
namespace {

using nlohmann::json;
using testing::analytic;
using testing::analytic_study;
using testing::read_file;
using testing::ScratchDir;

std::vector<std::size_t> iota(std::size_t n) {
  std::vector<std::size_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i * 3;  // not 0..n-1: indices are the caller's
  return v;
}

TEST(ThreadExecutor, RunsEveryIndexOnceAndNeverOverlapsOnDone) {
  for (int jobs : {0, 1, 3, 8}) {
    ThreadExecutor ex(jobs);
    const auto indices = iota(50);
    std::atomic<int> inside{0}, overlaps{0}, tasks{0};
    std::map<std::size_t, std::string> got;
    ex.run(
        indices,
        [&](std::size_t i) {
          ++tasks;
          std::this_thread::sleep_for(std::chrono::microseconds(100 * (i % 7)));  // uneven costs
          return "r" + std::to_string(i);
        },
        [&](std::size_t i, const std::string& rec) {
          if (inside++ != 0) ++overlaps;
          EXPECT_TRUE(got.emplace(i, rec).second) << "index " << i << " done twice";
          --inside;
        });
    EXPECT_EQ(tasks, 50) << jobs;
    EXPECT_EQ(overlaps, 0) << jobs;
    ASSERT_EQ(got.size(), 50u) << jobs;
    for (std::size_t i : indices) EXPECT_EQ(got[i], "r" + std::to_string(i));
  }
}

TEST(ThreadExecutor, NothingToRunCallsNothing) {
  ThreadExecutor ex(4);
  bool called = false;
  ex.run(
      {},
      [&](std::size_t) {
        called = true;
        return std::string();
      },
      [&](std::size_t, const std::string&) { called = true; });
  EXPECT_FALSE(called);
}

TEST(ThreadExecutor, AnOnDoneFailureStopsTheRunAndIsRethrown) {
  ThreadExecutor ex(2);
  std::atomic<int> tasks{0};
  int done = 0;
  EXPECT_THROW(ex.run(
                   iota(200),
                   [&](std::size_t i) {
                     ++tasks;
                     return std::to_string(i);
                   },
                   [&](std::size_t, const std::string&) {
                     if (++done == 5) throw std::runtime_error("disk full");
                   }),
               std::runtime_error);
  EXPECT_EQ(done, 5) << "no on_done after the failure";
  EXPECT_LE(tasks, 7) << "at most the runs under way when it failed";
}

TEST(ThreadExecutor, DescribesItsThreads) {
  EXPECT_EQ(ThreadExecutor(1).describe(), "1 thread");
  EXPECT_EQ(ThreadExecutor(3).describe(), "3 threads");
}

// Computes the runs in reverse order on the calling thread, as a distributed executor whose
// workers finish in any order would deliver them.
class ReverseExecutor : public RunExecutor {
 public:
  void run(const std::vector<std::size_t>& indices, const RunTask& task, const RunDone& on_done) override {
    seen = indices;
    for (auto it = indices.rbegin(); it != indices.rend(); ++it) on_done(*it, task(*it));
  }
  std::string describe() const override { return "reverse"; }
  std::vector<std::size_t> seen;
};

TEST(Runner, TakesAnyExecutorAndWritesTheSameTables) {
  ScratchDir dir;
  const Study s = parse_study(analytic_study(), dir / "study.json", nullptr);
  run_study(s, analytic, {1, true, dir / "threads"});
  ReverseExecutor reverse;
  RunOptions options{1, true, dir / "reverse"};
  options.executor = &reverse;
  run_study(s, analytic, options);
  EXPECT_EQ(reverse.seen.size(), 40u);
  EXPECT_EQ(read_file(dir / "reverse/results.json"), read_file(dir / "threads/results.json"));
  EXPECT_EQ(read_file(dir / "reverse/results.csv"), read_file(dir / "threads/results.csv"));
  // Resumed: the executor is only handed the runs that are not in the journal.
  run_study(s, analytic, options);
  EXPECT_TRUE(reverse.seen.empty());
}

// An executor whose "remote" side got the wrong run: the runner refuses to journal it.
class WrongRunExecutor : public RunExecutor {
 public:
  void run(const std::vector<std::size_t>& indices, const RunTask& task, const RunDone& on_done) override {
    if (indices.size() >= 2) on_done(indices[0], task(indices[1]));
  }
  std::string describe() const override { return "wrong"; }
};

TEST(Runner, RefusesARecordOfAnotherRun) {
  ScratchDir dir;
  const Study s = parse_study(analytic_study(), dir / "study.json", nullptr);
  WrongRunExecutor wrong;
  RunOptions options{1, true, dir.str()};
  options.executor = &wrong;
  EXPECT_THROW(run_study(s, analytic, options), std::runtime_error);
}

TEST(Runner, RunRecordIsTheJournalLine) {
  ScratchDir dir;
  const Study s = parse_study(analytic_study(), dir / "study.json", nullptr);
  const json r = json::parse(run_record(s, analytic, 5));
  EXPECT_EQ(r["run_index"], 5);
  EXPECT_EQ(r["status"], "ok");
  EXPECT_TRUE(r.contains("wall_time_s"));
  const json failed = json::parse(run_record(
      s, [](const RunRequest&) -> RunRecord { throw std::runtime_error("boom"); }, 2));
  EXPECT_EQ(failed["status"], "failed");
  EXPECT_EQ(failed["failure_reason"], "evaluator threw: boom");
}

}  // namespace
}  // namespace sprawl::doe
