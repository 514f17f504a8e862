// Kill and resume: a killed optimization started again replays its journal and ends exactly as an
// uninterrupted one (optimize/optimizer.h, optimize/journal.h).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/errors.h"
#include "core/error.h"
#include "optimize/journal.h"
#include "optimize/optimizer.h"
#include "optimize/surrogate.h"
#include "optimize_test_util.h"

namespace sprawl::opt {
namespace {

using nlohmann::json;
using testing::analytic;
using testing::count_lines;
using testing::CountingEvaluator;
using testing::failing;
using testing::first_stalled_row;
using ::testing::HasSubstr;
using testing::quadratic_spec;
using testing::quiet_in;
using testing::read_file;
using testing::ScratchDir;
using ::testing::StartsWith;

// Runs the optimization in a child process that SIGKILLs itself when the evaluator is called
// for the (kill_after + 1)-th time, so exactly kill_after points were journaled (with jobs = 1).
void run_and_kill(const Spec& spec, const doe::Evaluator& evaluate, const Options& options, int kill_after) {
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::atomic<int> calls{0};
    const doe::Evaluator killing = [&](const doe::RunRequest& r) {
      if (++calls > kill_after) ::raise(SIGKILL);
      return evaluate(r);
    };
    try {
      optimize(spec, killing, options);
    } catch (...) {
      ::_exit(4);
    }
    ::_exit(3);  // finished before the kill: the test's budget is too small
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  ASSERT_EQ(WTERMSIG(status), SIGKILL);
}

struct ResumeCase {
  std::string algorithm;
  int max_evaluations;
  int kill_after;
  int jobs;
  int surrogate = 0;  // SCREEN+ only: points proposed by the surrogate (optimize/surrogate.h)
  int clusters = 0;   // its surrogate_clusters
  int stall = 0;      // its surrogate_stall
  int edge = 0;       // SCREEN+ only: points of the edge phase, after the surrogate's
};

void PrintTo(const ResumeCase& c, std::ostream* os) {
  *os << c.algorithm << ", kill after " << c.kill_after << ", jobs " << c.jobs;
}

json resume_spec(const ResumeCase& c) {
  json spec = quadratic_spec(c.algorithm, c.max_evaluations);
  spec["objective"] = {{"maximize", "s"}};
  spec["constraints"] = {{{"response", "g"}, {"max", 0.5}}, {{"response", "stable"}, {"equals", true}}};
  spec["variables"][0]["couple"] = {{"hip.damping", {{"scale", 0.0046}}}};
  if (c.algorithm.rfind("MULTISTART", 0) == 0) spec["starts"] = 4;
  if (c.algorithm.rfind("SCREEN", 0) == 0) {
    spec["screen"] = 30;
    spec["refine"] = 3;
    if (c.surrogate > 0) spec["surrogate"] = c.surrogate;
    if (c.clusters > 0) spec["surrogate_clusters"] = c.clusters;
    if (c.stall > 0) spec["surrogate_stall"] = c.stall;
    if (c.edge > 0) spec["edge"] = c.edge;
  }
  return spec;
}

class Resume : public ::testing::TestWithParam<ResumeCase> {};

TEST_P(Resume, ResumedRunEqualsUninterruptedRun) {
  const ResumeCase& c = GetParam();
  ScratchDir whole_dir, killed_dir;
  const Spec spec = parse_spec(resume_spec(c), whole_dir / "opt.json", nullptr);

  CountingEvaluator whole_count(failing);
  const Result whole = optimize(spec, whole_count.as_evaluator(), quiet_in(whole_dir.str(), c.jobs));
  ASSERT_GT(whole.simulated, c.kill_after) << "the kill would come after the end";
  ASSERT_EQ(whole_count.total(), whole.simulated);

  run_and_kill(spec, failing, quiet_in(killed_dir.str(), c.jobs), c.kill_after);
  const int journaled = count_lines(killed_dir / "evaluations.jsonl") - 1;
  if (c.jobs == 1) {
    EXPECT_EQ(journaled, c.kill_after);
  } else {
    EXPECT_LE(journaled, c.kill_after);  // another thread may have been between evaluating and journaling
    EXPECT_GT(journaled, 0);
  }
  EXPECT_FALSE(std::filesystem::exists(killed_dir / "history.json"));
  // The last point the killed run journaled (its values by variable path).
  const std::string killed_text = read_file(killed_dir / "evaluations.jsonl");
  const std::size_t last_start = killed_text.rfind('\n', killed_text.size() - 2) + 1;
  const json last_point = json::parse(killed_text.substr(last_start))["point"];

  CountingEvaluator resumed_count(failing);
  const Result resumed = optimize(spec, resumed_count.as_evaluator(), quiet_in(killed_dir.str(), c.jobs));
  EXPECT_EQ(resumed.simulated, whole.simulated - journaled);
  EXPECT_EQ(resumed_count.total(), whole.simulated - journaled);
  EXPECT_EQ(resumed.replayed, journaled);
  EXPECT_EQ(resumed_count.max_per_point(), 1);
  EXPECT_EQ(resumed.best_point, whole.best_point);
  EXPECT_EQ(resumed.best_objective, whole.best_objective);
  EXPECT_EQ(resumed.nlopt_code, whole.nlopt_code);
  EXPECT_EQ(resumed.stop_reason, whole.stop_reason);
  EXPECT_EQ(resumed.history, whole.history);
  EXPECT_EQ(read_file(killed_dir / "history.json"), read_file(whole_dir / "history.json"));
  EXPECT_EQ(read_file(killed_dir / "history.csv"), read_file(whole_dir / "history.csv"));
  EXPECT_EQ(read_file(killed_dir / "best.json"), read_file(whole_dir / "best.json"));
  EXPECT_EQ(count_lines(killed_dir / "evaluations.jsonl"), 1 + whole.simulated);
  if (c.edge > 0) {
    // The kill fell inside the edge phase, which spent its whole budget: the killed journal's last
    // point is an edge row (start -3) of the whole run's history.
    EXPECT_EQ(whole.edge_points, c.edge);
    const int edge_from = 30 + c.surrogate;
    EXPECT_EQ(whole.history["rows"][static_cast<std::size_t>(edge_from)]["start"], -3);
    int matched = 0;
    for (const auto& row : whole.history["rows"]) {
      bool same = true;
      for (const auto& v : spec.variables) same = same && row[v.path].dump() == last_point[v.path].dump();
      if (!same) continue;
      ++matched;
      EXPECT_EQ(row["start"], -3) << row.dump();
    }
    EXPECT_GE(matched, 1) << "the killed journal's last point " << last_point.dump() << " is in no history row";
  }
  if (c.stall > 0) {
    // The stall branch fired: the same search without surrogate_stall parts from this one exactly
    // at the first local row where the stall condition holds, inside the surrogate phase.
    json plain_json = resume_spec(c);
    plain_json.erase("surrogate_stall");
    ScratchDir plain_dir;
    const Result plain =
        optimize(parse_spec(plain_json, plain_dir / "opt.json", nullptr), failing, quiet_in(plain_dir.str(), c.jobs));
    const auto& a = plain.history["rows"];
    const auto& b = whole.history["rows"];
    const std::size_t screen = 30, end = screen + static_cast<std::size_t>(c.surrogate);
    const std::size_t w = static_cast<std::size_t>(c.stall);
    const std::size_t from = screen + static_cast<std::size_t>(local_third_start(c.surrogate)) + w;
    ASSERT_GE(a.size(), end);
    ASSERT_GE(b.size(), end);
    std::size_t first = end;
    for (std::size_t i = 0; i < end && first == end; ++i)
      if (a[i] != b[i]) first = i;
    EXPECT_LT(first, end) << "the stall rule never fired";
    EXPECT_EQ(first, first_stalled_row(b, from, end, w));
  }
}

INSTANTIATE_TEST_SUITE_P(Algorithms, Resume,
                         ::testing::Values(ResumeCase{"GN_CRS2_LM", 120, 40, 1},  // random: nlopt_srand
                                           ResumeCase{"GN_ISRES", 150, 70, 1},    // random, native constraints
                                           ResumeCase{"GN_DIRECT_L", 100, 30, 1}, ResumeCase{"LN_COBYLA", 100, 12, 1},
                                           ResumeCase{"LN_SBPLX", 100, 25, 1},
                                           ResumeCase{"MULTISTART:LN_SBPLX", 120, 33, 1},
                                           ResumeCase{"MULTISTART:LN_BOBYQA", 120, 33, 2},
                                           ResumeCase{"SCREEN+LN_COBYLA", 90, 12, 1},  // killed in the screen
                                           ResumeCase{"SCREEN+LN_COBYLA", 90, 50, 1},  // in the refinement
                                           ResumeCase{"SCREEN+LN_COBYLA", 90, 45, 2},
                                           ResumeCase{"SCREEN+LN_COBYLA", 90, 40, 1, 30},     // in the surrogate phase
                                           ResumeCase{"SCREEN+LN_COBYLA", 90, 70, 2, 30},     // after it
                                           ResumeCase{"SCREEN+LN_COBYLA", 90, 55, 1, 30, 2},  // in its local third
                                           ResumeCase{"SCREEN+LN_COBYLA", 90, 57, 1, 30, 2, 3},       // stall, local
                                           ResumeCase{"SCREEN+LN_COBYLA", 90, 66, 1, 30, 2, 3, 12}),  // in the edge
                         [](const ::testing::TestParamInfo<ResumeCase>& p) {
                           std::string s = p.param.algorithm + (p.param.surrogate ? "_gp" : "") +
                                           (p.param.clusters ? "_c" + std::to_string(p.param.clusters) : "") +
                                           (p.param.stall ? "_w" + std::to_string(p.param.stall) : "") +
                                           (p.param.edge ? "_e" + std::to_string(p.param.edge) : "") + "_jobs" +
                                           std::to_string(p.param.jobs);
                           for (char& ch : s)
                             if (ch == ':' || ch == '+') ch = '_';
                           return s + "_kill" + std::to_string(p.param.kill_after);
                         });

TEST(Resume, TornLastLineIsDroppedAndTwoKillsStillGiveTheSameRun) {
  const ResumeCase c{"GN_CRS2_LM", 120, 0, 1};
  ScratchDir whole_dir, killed_dir;
  const Spec spec = parse_spec(resume_spec(c), whole_dir / "opt.json", nullptr);
  const Result whole = optimize(spec, failing, quiet_in(whole_dir.str()));

  run_and_kill(spec, failing, quiet_in(killed_dir.str()), 20);
  // A kill in the middle of a write leaves part of a line.
  {
    std::FILE* f = std::fopen((killed_dir / "evaluations.jsonl").c_str(), "ab");
    ASSERT_TRUE(f);
    std::fputs("{\"key\":\"0x1.8p-2,0x1p-1\",\"point\":{\"x\":0.3", f);
    std::fclose(f);
  }
  run_and_kill(spec, failing, quiet_in(killed_dir.str()), 30);  // resumes, then dies again
  EXPECT_EQ(count_lines(killed_dir / "evaluations.jsonl"), 1 + 20 + 30);

  CountingEvaluator count(failing);
  const Result resumed = optimize(spec, count.as_evaluator(), quiet_in(killed_dir.str()));
  EXPECT_EQ(resumed.simulated, whole.simulated - 50);
  EXPECT_EQ(resumed.replayed, 50);
  EXPECT_EQ(read_file(killed_dir / "history.json"), read_file(whole_dir / "history.json"));
  EXPECT_EQ(read_file(killed_dir / "best.json"), read_file(whole_dir / "best.json"));
}

TEST(Resume, RaisingTheBudgetContinuesTheSearch) {
  json spec = quadratic_spec("GN_DIRECT_L", 50);
  ScratchDir dir, fresh_dir;
  const Result first = optimize(parse_spec(spec, dir / "opt.json", nullptr), analytic, quiet_in(dir.str()));
  EXPECT_EQ(first.points, 50);
  spec["max_evaluations"] = 80;
  const Spec bigger = parse_spec(spec, dir / "opt.json", nullptr);
  const Result more = optimize(bigger, analytic, quiet_in(dir.str()));
  EXPECT_EQ(more.replayed, 50);
  EXPECT_EQ(more.simulated, 30);
  const Result fresh = optimize(bigger, analytic, quiet_in(fresh_dir.str()));
  EXPECT_EQ(more.history, fresh.history);
  EXPECT_EQ(more.best_point, fresh.best_point);
}

// ---- the journal refuses what is not its own ----

TEST(Journal, ChangedSpecIsRefused) {
  ScratchDir dir;
  json spec = quadratic_spec("LN_SBPLX", 30);
  optimize(parse_spec(spec, dir / "opt.json", nullptr), analytic, quiet_in(dir.str()));
  const std::string journal = read_file(dir / "evaluations.jsonl");

  spec["variables"][0]["bounds"] = {-1.0, 0.9};
  CountingEvaluator count;
  const std::string changed_spec = test::error_of(
      [&] { optimize(parse_spec(spec, dir / "opt.json", nullptr), count.as_evaluator(), quiet_in(dir.str())); });
  EXPECT_THAT(changed_spec, StartsWith(dir / "evaluations.jsonl" + ": key 'hash': "));
  EXPECT_THAT(changed_spec, HasSubstr("different optimize spec"));
  EXPECT_EQ(count.total(), 0);
  EXPECT_EQ(read_file(dir / "evaluations.jsonl"), journal);  // untouched

  // Other changes that alter the search are refused too; the name is not one of them.
  for (const auto& [key, value] : std::vector<std::pair<std::string, json>>{
           {"seed", 4}, {"algorithm", "LN_COBYLA"}, {"xtol_rel", 1e-3}, {"simulation", {{"duration", 2.0}}}}) {
    json changed = quadratic_spec("LN_SBPLX", 30);
    changed[key] = value;
    EXPECT_THROW(optimize(parse_spec(changed, dir / "opt.json", nullptr), analytic, quiet_in(dir.str())), InputError)
        << key;
  }
  json renamed = quadratic_spec("LN_SBPLX", 30);
  renamed["name"] = "renamed";
  EXPECT_NO_THROW(optimize(parse_spec(renamed, dir / "opt.json", nullptr), analytic, quiet_in(dir.str())));
}

TEST(Journal, ChangedBaseDesignIsRefused) {
  ScratchDir dir;
  testing::write_file(dir / "design.json", "{\"hip\": {\"stiffness\": 0.1}}");
  json spec = quadratic_spec("LN_SBPLX", 20);
  spec["base"] = {{"design", "design.json"}};
  const Spec s = parse_spec(spec, dir / "opt.json", nullptr);
  EXPECT_EQ(s.base_design, dir / "design.json");
  optimize(s, analytic, quiet_in(dir.str()));
  testing::write_file(dir / "design.json", "{\"hip\": {\"stiffness\": 0.2}}");
  EXPECT_THROW(optimize(parse_spec(spec, dir / "opt.json", nullptr), analytic, quiet_in(dir.str())), InputError);
}

TEST(Journal, DamagedOrForeignJournalIsRefused) {
  ScratchDir dir;
  const Spec s = parse_spec(quadratic_spec("LN_SBPLX", 20), dir / "opt.json", nullptr);
  optimize(s, analytic, quiet_in(dir.str()));
  const std::string journal = read_file(dir / "evaluations.jsonl");
  // A bad line that is not the last one.
  const std::size_t second = journal.find('\n') + 1;
  testing::write_file(dir / "evaluations.jsonl", journal.substr(0, second) + "garbage\n" + journal.substr(second));
  EXPECT_THAT(test::error_of([&] { optimize(s, analytic, quiet_in(dir.str())); }),
              StartsWith(dir / "evaluations.jsonl" + ": key 'line 2': "));
  // A line repeated.
  const std::size_t third = journal.find('\n', second) + 1;
  testing::write_file(dir / "evaluations.jsonl", journal + journal.substr(second, third - second));
  EXPECT_THROW(optimize(s, analytic, quiet_in(dir.str())), InputError);
  // Not an optimize journal at all (e.g. the DOE's).
  testing::write_file(dir / "evaluations.jsonl", "{\"journal\": \"sprawl-doe\", \"version\": 1, \"hash\": \"x\"}\n");
  EXPECT_THAT(test::error_of([&] { optimize(s, analytic, quiet_in(dir.str())); }),
              StartsWith(dir / "evaluations.jsonl" + ": key 'line 1': "));
}

TEST(Journal, SecondProcessOnTheSameDirectoryIsRefused) {
  ScratchDir dir;
  const Spec s = parse_spec(quadratic_spec("LN_SBPLX", 20), dir / "opt.json", nullptr);
  EvaluationJournal holder(dir / "evaluations.jsonl", s, true);
  EXPECT_THAT(test::error_of([&] { optimize(s, analytic, quiet_in(dir.str())); }), HasSubstr("locked"));
}

TEST(Options, NegativeJobsIsAnInputError) {
  ScratchDir dir;
  const Spec s = parse_spec(quadratic_spec("LN_SBPLX", 20), dir / "opt.json", nullptr);
  EXPECT_THROW(optimize(s, analytic, quiet_in(dir.str(), -1)), InputError);
}

}  // namespace
}  // namespace sprawl::opt
