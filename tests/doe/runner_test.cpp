// The runner on an analytic evaluator (no physics): determinism across jobs, failure rows,
// resume after a kill -9, torn journal lines, and refusal of another study's journal.
#include "doe/runner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "doe/journal.h"
#include "doe/seed.h"
#include "doe_test_util.h"

namespace sprawl::doe {
namespace {

using nlohmann::json;
using testing::analytic;
using testing::analytic_study;
using ::testing::HasSubstr;
using testing::kPathX;
using testing::kPathY;
using testing::read_file;
using testing::ScratchDir;
using testing::write_file;

Study study_from(const json& spec, const ScratchDir& dir) { return parse_study(spec, dir / "study.json", nullptr); }

RunOptions quiet(const std::string& out, int jobs = 2) { return {jobs, true, out}; }

std::size_t line_count(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

TEST(Runner, TablesAreByteIdenticalForOneTwoAndFourJobs) {
  ScratchDir dir;
  const Study s = study_from(analytic_study(), dir);
  for (int jobs : {1, 2, 4}) run_study(s, analytic, quiet(dir / ("j" + std::to_string(jobs)), jobs));
  const std::string json1 = read_file(dir / "j1/results.json"), csv1 = read_file(dir / "j1/results.csv");
  for (const char* other : {"j2", "j4"}) {
    EXPECT_EQ(read_file(dir / (std::string(other) + "/results.json")), json1) << other;
    EXPECT_EQ(read_file(dir / (std::string(other) + "/results.csv")), csv1) << other;
  }
  const json results = json::parse(json1);
  ASSERT_EQ(results["rows"].size(), 40u);
  EXPECT_EQ(line_count(csv1), 41u);
  for (std::size_t i = 0; i < 40; ++i) {
    const json& row = results["rows"][i];
    EXPECT_EQ(row["run_index"], i);
    EXPECT_EQ(row["seed"], run_seed(7, i));
    EXPECT_EQ(row["status"], "ok");
    EXPECT_FALSE(row.contains("wall_time_s")) << "wall time is in timing.json only";
  }
  EXPECT_EQ(results["study"]["hash"], s.hash);
  EXPECT_EQ(results["columns"][2], (json{{"name", kPathX}, {"unit", "m"}, {"role", "factor"}}));
  EXPECT_EQ(csv1.substr(0, csv1.find('\n')),
            "run_index,replicate,legs.intersection.x,legs.intersection.z,seed,status,failure_reason,speed,period1");
  const json timing = json::parse(read_file(dir / "j4/timing.json"));
  ASSERT_EQ(timing["runs"].size(), 40u);
  double total = 0;
  for (std::size_t i = 0; i < 40; ++i) {
    EXPECT_EQ(timing["runs"][i]["run_index"], i);
    total += timing["runs"][i]["wall_time_s"].get<double>();
  }
  EXPECT_DOUBLE_EQ(timing["total_wall_time_s"].get<double>(), total);
}

TEST(Runner, FailuresAreRowsAndNeverStopTheStudy) {
  ScratchDir dir;
  const Study s = study_from(analytic_study(1), dir);
  const Evaluator flaky = [](const RunRequest& r) {
    const double x = r.factors[kPathX].get<double>(), y = r.factors[kPathY].get<double>();
    const auto at = [x, y](double px, double py) { return std::abs(x - px) < 1e-12 && std::abs(y - py) < 1e-12; };
    if (x == -1.0) throw std::runtime_error("solver diverged, \"dt\" too large");
    RunRecord rec = analytic(r);
    if (x == -0.5) rec.responses["speed"] = std::numeric_limits<double>::quiet_NaN();
    if (at(0, 0.6)) rec.status = "nose_dive";
    if (at(0, 0.2)) rec.responses.erase("period1");
    if (at(0.5, 0.6)) rec = {"timeout", "over 60 s", {{"speed", nullptr}, {"period1", nullptr}}};
    if (at(0.5, 0.2)) rec = {"unstable", "flipped", {{"speed", 0.1}, {"period1", false}}};
    return rec;
  };
  run_study(s, flaky, quiet(dir.str()));
  const json rows = json::parse(read_file(dir / "results.json"))["rows"];
  ASSERT_EQ(rows.size(), 20u);
  const auto row_at = [&](double x, double y) {
    for (const auto& r : rows)
      if (std::abs(r[kPathX].get<double>() - x) < 1e-12 && std::abs(r[kPathY].get<double>() - y) < 1e-12) return r;
    return json();
  };
  EXPECT_EQ(row_at(-1, -0.2)["status"], "failed");
  EXPECT_EQ(row_at(-1, -0.2)["failure_reason"], "evaluator threw: solver diverged, \"dt\" too large");
  EXPECT_THAT(read_file(dir / "results.csv"),
              HasSubstr(",failed,\"evaluator threw: solver diverged, \"\"dt\"\" too large\",,\n"));
  EXPECT_TRUE(row_at(-1, -0.2)["speed"].is_null());
  EXPECT_EQ(row_at(-0.5, -0.2)["status"], "nonfinite");
  EXPECT_EQ(row_at(-0.5, -0.2)["failure_reason"], "non-finite value of: speed");
  EXPECT_TRUE(row_at(-0.5, -0.2)["speed"].is_null());
  EXPECT_EQ(row_at(-0.5, -0.2)["period1"], false) << "the finite responses are kept";
  EXPECT_EQ(row_at(0, 0.6)["status"], "failed");
  EXPECT_THAT(row_at(0, 0.6)["failure_reason"].get<std::string>(), HasSubstr("unknown status 'nose_dive'"));
  EXPECT_EQ(row_at(0, 0.2)["status"], "failed");
  EXPECT_EQ(row_at(0, 0.2)["failure_reason"], "evaluator returned no value for: period1");
  EXPECT_EQ(row_at(0.5, 0.6)["status"], "timeout");
  EXPECT_EQ(row_at(0.5, 0.2)["status"], "unstable");
  EXPECT_EQ(row_at(0.5, 0.2)["speed"], 0.1);
  EXPECT_EQ(row_at(1, 0.6)["status"], "ok");
  EXPECT_EQ(row_at(1, 0.6)["failure_reason"], "");
}

// Runs the study on two jobs in a child process that kills itself (SIGKILL) in its 13th evaluation.
void run_and_get_killed(const Study& s, const std::string& out) {
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::atomic<int> calls{0};
    const Evaluator dying = [&calls](const RunRequest& r) {
      if (++calls == 13) ::raise(SIGKILL);
      return analytic(r);
    };
    try {
      run_study(s, dying, quiet(out));
    } catch (...) {
    }
    ::_exit(3);  // not reached: the kill comes first
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child status " << status;
}

TEST(Runner, ResumesAfterKillNineWithNoRunLostOrRepeated) {
  ScratchDir dir;
  const Study s = study_from(analytic_study(), dir);
  run_study(s, analytic, quiet(dir / "whole"));
  run_and_get_killed(s, dir / "killed");
  EXPECT_FALSE(std::filesystem::exists(dir / "killed/results.json"));
  // When run 13 starts, at most one other run (on the second job) is unfinished; the other job
  // may even finish a few more runs before the kernel stops it: SIGKILL ends a process, not
  // a thread, at once.
  const std::size_t journaled = line_count(read_file(dir / "killed/runs.jsonl")) - 1;  // minus the header
  ASSERT_GE(journaled, 11u);
  ASSERT_LT(journaled, 40u);

  std::atomic<int> calls{0};
  run_study(
      s,
      [&calls](const RunRequest& r) {
        ++calls;
        return analytic(r);
      },
      quiet(dir / "killed"));
  EXPECT_EQ(calls, static_cast<int>(40 - journaled));
  EXPECT_EQ(line_count(read_file(dir / "killed/runs.jsonl")), 41u);
  EXPECT_EQ(read_file(dir / "killed/results.json"), read_file(dir / "whole/results.json"));
  EXPECT_EQ(read_file(dir / "killed/results.csv"), read_file(dir / "whole/results.csv"));
}

TEST(Runner, AFinishedJournalRunsNothingAgain) {
  ScratchDir dir;
  const Study s = study_from(analytic_study(), dir);
  run_study(s, analytic, quiet(dir.str()));
  const std::string before = read_file(dir / "results.json");
  std::atomic<int> calls{0};
  run_study(
      s,
      [&calls](const RunRequest& r) {
        ++calls;
        return analytic(r);
      },
      quiet(dir.str()));
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(read_file(dir / "results.json"), before);
}

class TornJournal : public ::testing::TestWithParam<std::string> {};

// The last line is replaced by its first bytes (a write cut by the kill), with or without '\n'.
TEST_P(TornJournal, LastLineIsDroppedAndItsRunRedone) {
  ScratchDir dir;
  const Study s = study_from(analytic_study(), dir);
  run_study(s, analytic, quiet(dir.str()));
  const std::string whole = read_file(dir / "results.json");
  std::string journal = read_file(dir / "runs.jsonl");
  const std::size_t last = journal.rfind('\n', journal.size() - 2) + 1;
  journal = journal.substr(0, last) + journal.substr(last, 25) + GetParam();
  write_file(dir / "runs.jsonl", journal);

  std::atomic<int> calls{0};
  run_study(
      s,
      [&calls](const RunRequest& r) {
        ++calls;
        return analytic(r);
      },
      quiet(dir.str()));
  EXPECT_EQ(calls, 1);
  const std::string repaired = read_file(dir / "runs.jsonl");
  EXPECT_EQ(line_count(repaired), 41u);
  EXPECT_EQ(repaired.back(), '\n');
  EXPECT_EQ(read_file(dir / "results.json"), whole);
}

INSTANTIATE_TEST_SUITE_P(Cut, TornJournal, ::testing::Values("", "\n"),
                         [](const ::testing::TestParamInfo<std::string>& i) {
                           return i.param.empty() ? "NoNewline" : "WithNewline";
                         });

TEST(Runner, ADamagedLineBeforeTheLastIsRefused) {
  ScratchDir dir;
  const Study s = study_from(analytic_study(), dir);
  run_study(s, analytic, quiet(dir.str()));
  std::string journal = read_file(dir / "runs.jsonl");
  const std::size_t second = journal.find('\n') + 1;
  journal.replace(second, 5, "#####");
  write_file(dir / "runs.jsonl", journal);
  try {
    run_study(s, analytic, quiet(dir.str()));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("runs.jsonl: key 'line 2': not a run record, and not the last line"));
  }
}

// A journal of version 1 (before the signed speed, 2026-12-24) holds unsigned speeds and backward
// runs marked ok: refused (InputError: exit 2 from the CLI), not resumed, and left as it is.
TEST(Runner, RefusesAJournalThatPredatesTheSignedSpeed) {
  ScratchDir dir;
  const Study s = study_from(analytic_study(), dir);
  run_study(s, analytic, quiet(dir.str()));
  std::string journal = read_file(dir / "runs.jsonl");
  const std::size_t at = journal.find("\"version\":2");
  ASSERT_LT(at, journal.find('\n')) << "line 1 names this build's version 2";
  journal.replace(at, 11, "\"version\":1");
  write_file(dir / "runs.jsonl", journal);
  try {
    run_study(s, analytic, quiet(dir.str()));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("runs.jsonl: key 'line 1': a sprawl doe journal of version 1, older than this "
                                    "build's version 2: it predates the signed speed (2026-12-24"));
    EXPECT_THAT(e.what(), HasSubstr("it must be rerun"));
  }
  EXPECT_EQ(read_file(dir / "runs.jsonl"), journal) << "the refused journal is left untouched";
}

TEST(Runner, RefusesTheJournalOfAChangedStudy) {
  ScratchDir dir;
  run_study(study_from(analytic_study(), dir), analytic, quiet(dir.str()));
  const std::string journal = read_file(dir / "runs.jsonl");
  json changed = analytic_study();
  changed["factors"][0]["count"] = 3;
  try {
    run_study(study_from(changed, dir), analytic, quiet(dir.str()));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("runs.jsonl: key 'hash': this journal was written by a different study"));
  }
  EXPECT_EQ(read_file(dir / "runs.jsonl"), journal) << "the refused journal is left untouched";
}

TEST(Runner, AForeignFileIsNotTakenForAJournal) {
  ScratchDir dir;
  write_file(dir / "runs.jsonl", "run,speed\n0,0.5\n");
  EXPECT_THROW(run_study(study_from(analytic_study(), dir), analytic, quiet(dir.str())), InputError);
  EXPECT_EQ(read_file(dir / "runs.jsonl"), "run,speed\n0,0.5\n");
}

TEST(Runner, ASecondProcessOnTheSameJournalIsRefused) {
  ScratchDir dir;
  const Study s = study_from(analytic_study(), dir);
  const Journal first(dir / "runs.jsonl", s, true);
  EXPECT_THROW(Journal(dir / "runs.jsonl", s, true), InputError);
}

TEST(Runner, NegativeJobsIsAnInputError) {
  ScratchDir dir;
  EXPECT_THROW(run_study(study_from(analytic_study(), dir), analytic, quiet(dir.str(), -1)), InputError);
}

TEST(Progress, LineShowsDoneTotalFailuresAndEta) {
  EXPECT_EQ(progress_line(12, 40, 1, 83.4), "doe: 12/40 runs, 1 failed, ETA 1m23s");
  EXPECT_EQ(progress_line(0, 40, 0, -1), "doe: 0/40 runs, 0 failed, ETA --");
  EXPECT_EQ(progress_line(1, 2, 0, 3725), "doe: 1/2 runs, 0 failed, ETA 1h2m5s");
}

}  // namespace
}  // namespace sprawl::doe
