#include "doe/runner.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <stdexcept>

#include "core/error.h"
#include "doe/executor.h"
#include "doe/journal.h"
#include "doe/progress.h"
#include "doe/results.h"

namespace sprawl::doe {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

struct Outcome {
  std::string status, reason;
  ordered_json responses = ordered_json::object();
};

// Keeps the study's responses from what the evaluator returned and decides the final status.
Outcome check_outcome(const RunRecord& r, const std::vector<Response>& wanted) {
  Outcome o{r.status, r.failure_reason};
  if (!known_status(r.status)) {
    o.status = "failed";
    o.reason = "evaluator returned unknown status '" + r.status + "'" +
               (r.failure_reason.empty() ? "" : ": " + r.failure_reason);
  }
  const bool object = r.responses.is_object();
  std::vector<std::string> missing, nonfinite, mistyped;
  for (const auto& resp : wanted) {
    ordered_json& v = o.responses[resp.name];  // null unless a valid value is returned
    if (!object || !r.responses.contains(resp.name)) {
      missing.push_back(resp.name);
      continue;
    }
    const ordered_json& got = r.responses[resp.name];
    if (got.is_number() && !std::isfinite(got.get<double>()))
      nonfinite.push_back(resp.name);
    else if (got.is_number() || got.is_boolean() || got.is_null())
      v = got;
    else
      mistyped.push_back(resp.name);
  }
  if (o.status == "ok" && !(missing.empty() && mistyped.empty())) {
    o.status = "failed";
    o.reason = missing.empty() ? "" : "evaluator returned no value for: " + joined(missing);
    if (!mistyped.empty())
      o.reason += (o.reason.empty() ? "" : "; ") + ("not a number, bool or null: " + joined(mistyped));
  } else if (o.status == "ok" && !nonfinite.empty()) {
    o.status = "nonfinite";
    o.reason = "non-finite value of: " + joined(nonfinite);
  }
  if (o.status == "ok")
    o.reason.clear();
  else if (o.reason.empty())
    o.reason = "evaluator gave no reason";
  return o;
}

// The journal line of one finished run (keys in the order of journal.h), with the status and
// response checks of runner.h applied to what the evaluator returned.
ordered_json journal_record(const RunRequest& request, const RunRecord& returned,
                            const std::vector<Response>& responses, double wall_time_s) {
  Outcome o = check_outcome(returned, responses);
  return {{"run_index", request.run_index},
          {"replicate", request.replicate},
          {"seed", request.seed},
          {"factors", request.factors},
          {"status", o.status},
          {"failure_reason", o.reason},
          {"responses", o.responses},
          {"wall_time_s", wall_time_s}};
}

RunRecord evaluate_safely(const Evaluator& evaluate, const RunRequest& request) {
  RunRecord failed;
  failed.status = "failed";
  try {
    return evaluate(request);
  } catch (const std::exception& e) {
    failed.failure_reason = std::string("evaluator threw: ") + e.what();
  } catch (...) {
    failed.failure_reason = "evaluator threw a non-standard exception";
  }
  return failed;
}

// Progress of the runs (doe/progress.h: in place on a terminal, a line every 10 s in a log).
class Progress {
 public:
  Progress(std::size_t total, std::size_t done, std::size_t failed, ProgressPrinter::Mode mode)
      : total_(total), done_(done), failed_(failed), printer_(mode), start_(Clock::now()) {}

  void finished(bool failed) {
    ++done_;
    ++session_done_;
    if (failed) ++failed_;
    if (done_ < total_ && !printer_.due()) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double eta = elapsed / static_cast<double>(session_done_) * static_cast<double>(total_ - done_);
    const std::string line = progress_line(done_, total_, failed_, eta);
    if (done_ == total_)
      printer_.finish(line);
    else
      printer_.print(line);
  }

 private:
  std::size_t total_, done_, failed_, session_done_ = 0;
  ProgressPrinter printer_;
  Clock::time_point start_;
};

}  // namespace

std::string progress_line(std::size_t done, std::size_t total, std::size_t failed, double eta_s) {
  std::string eta = "--";
  if (eta_s >= 0) {
    const long s = std::lround(eta_s);
    eta = (s >= 3600 ? std::to_string(s / 3600) + "h" : "") + (s >= 60 ? std::to_string(s / 60 % 60) + "m" : "") +
          std::to_string(s % 60) + "s";
  }
  return "doe: " + std::to_string(done) + "/" + std::to_string(total) + " runs, " + std::to_string(failed) +
         " failed, ETA " + eta;
}

std::filesystem::path prepare_out_dir(const std::string& out_dir, int jobs) {
  if (jobs < 0) throw InputError("", "jobs", "got " + std::to_string(jobs) + ", expected >= 0 (0: one per core)");
  const std::filesystem::path dir = out_dir.empty() ? "." : out_dir;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir.string(), "", "cannot create the output directory: " + ec.message());
  return dir;
}

void run_study(const Study& study, const Evaluator& evaluate, const RunOptions& options) {
  const std::filesystem::path dir = prepare_out_dir(options.out_dir, options.jobs);

  Journal journal((dir / "runs.jsonl").string(), study, options.quiet);
  std::vector<std::size_t> pending;
  std::size_t failed = 0;
  for (std::size_t i = 0; i < journal.records().size(); ++i) {
    const json& r = journal.records()[i];
    if (r.is_null())
      pending.push_back(i);
    else if (r["status"] != "ok")
      ++failed;
  }
  const std::size_t done = study.runs() - pending.size();
  if (!options.quiet && done > 0)
    std::fprintf(stderr, "doe: resuming '%s': %zu of %zu runs already in the journal\n", study.name.c_str(), done,
                 study.runs());

  Progress progress(study.runs(), done, failed, ProgressPrinter::mode_for(options.quiet));
  ThreadExecutor threads(options.jobs);
  RunExecutor& executor = options.executor ? *options.executor : threads;
  executor.run(
      pending, [&](std::size_t index) { return run_record(study, evaluate, index); },
      [&](std::size_t index, const std::string& line) {
        // The record may come from another process: check it is this run's before journaling.
        json record;
        try {
          record = json::parse(line);
        } catch (const json::parse_error& e) {
          throw std::runtime_error("run " + std::to_string(index) +
                                   ": the executor returned a malformed record: " + e.what());
        }
        if (!record.is_object() || record.value("run_index", json()) != json(index) || !record.contains("status"))
          throw std::runtime_error("run " + std::to_string(index) + ": the executor returned another run's record");
        // The table is built from the journal's bytes read back, whether or not the study resumed.
        journal.append(line);
        journal.records()[index] = std::move(record);
        progress.finished(journal.records()[index]["status"] != "ok");
      });
  write_tables(dir.string(), study, journal.records());
}

std::string run_record(const Study& study, const Evaluator& evaluate, std::size_t run_index) {
  const RunRequest request = make_request(study, run_index);
  const auto start = Clock::now();
  const RunRecord returned = evaluate_safely(evaluate, request);
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  return journal_record(request, returned, study.responses, wall).dump();
}

bool known_status(const std::string& s) {
  return s == "ok" || s == "unstable" || s == "failed" || s == "timeout" || s == "nonfinite";
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace sprawl::doe
