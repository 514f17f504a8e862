#include "mpi/distributed.h"

#include <mpi.h>

#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "core/error.h"
#include "mpi/pool.h"

namespace sprawl::mpi {

using nlohmann::ordered_json;

namespace {

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

bool mpi_ready() {
  int init = 0, fin = 0;
  MPI_Initialized(&init);
  MPI_Finalized(&fin);
  return init && !fin;
}

}  // namespace

Session::Session(int& argc, char**& argv) {
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
  initialized_ = true;
  if (provided < MPI_THREAD_SERIALIZED) {
    std::fprintf(stderr, "sprawl: error: the MPI library gives no MPI_THREAD_SERIALIZED support\n");
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
}

Session::~Session() {
  if (initialized_ && mpi_ready()) MPI_Finalize();
}

int Session::finish(int code) {
  if (initialized_ && mpi_ready() && rank() == 0 && size() > 1) release_workers();
  return code;
}

int rank() {
  if (!mpi_ready()) return 0;
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int size() {
  if (!mpi_ready()) return 1;
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

bool is_worker() { return rank() != 0; }

int threads_per_rank(int jobs) {
  return jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void Executor::run(const std::vector<std::size_t>& indices, const doe::RunTask& task, const doe::RunDone& on_done) {
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<std::pair<std::size_t, std::string>> done;
  const std::uint64_t batch = pool_.new_batch();
  for (std::size_t i : indices)
    pool_.submit(Task{std::to_string(i), [&task, i] { return task(i); },
                      [&, i](std::string record) {
                        std::lock_guard<std::mutex> lock(mutex);
                        done.emplace_back(i, std::move(record));
                        cv.notify_all();
                      },
                      batch});
  std::size_t remaining = indices.size();
  std::exception_ptr error;
  std::unique_lock<std::mutex> lock(mutex);
  while (remaining > 0) {
    cv.wait(lock, [&] { return !done.empty(); });
    auto [i, record] = std::move(done.front());
    done.pop_front();
    --remaining;
    if (error) continue;  // draining the runs under way after a failure
    lock.unlock();
    try {
      on_done(i, record);
    } catch (...) {
      error = std::current_exception();
      remaining -= pool_.cancel(batch);
    }
    lock.lock();
  }
  if (error) std::rethrow_exception(error);
}

std::string Executor::describe() const {
  return std::to_string(size()) + " ranks x " + std::to_string(jobs_) + (jobs_ == 1 ? " thread" : " threads");
}

bool run_study(const doe::Study& study, const doe::Evaluator& evaluate, doe::RunOptions options) {
  const int jobs = threads_per_rank(options.jobs);
  if (is_worker()) {
    serve(jobs, [&](const std::string& text) { return doe::run_record(study, evaluate, std::stoul(text)); });
    return false;
  }
  Pool pool(jobs);
  Executor executor(pool, jobs);
  options.executor = &executor;
  doe::run_study(study, evaluate, options);
  return true;
}

std::string request_text(const doe::RunRequest& r) {
  return ordered_json{
      {"run_index", r.run_index}, {"replicate", r.replicate}, {"seed", r.seed}, {"set", r.set}, {"factors", r.factors}}
      .dump(-1, ' ', false, ordered_json::error_handler_t::replace);
}

doe::RunRequest request_from_text(const std::string& text) {
  const ordered_json j = ordered_json::parse(text);
  doe::RunRequest r;
  r.run_index = j.at("run_index").get<int>();
  r.replicate = j.at("replicate").get<int>();
  r.seed = j.at("seed").get<std::uint64_t>();
  r.set = j.at("set");
  r.factors = j.at("factors");
  return r;
}

namespace {

struct NonStandard {};  // rethrown as a non-standard exception, as the local evaluator would

// What an exception becomes on the wire, as a JSON object.
ordered_json error_json(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const InputError& e) {
    return {{"error", e.what()}, {"input_error", {{"file", e.file()}, {"key", e.key()}}}};
  } catch (const std::exception& e) {
    return {{"error", e.what()}};
  } catch (...) {
    return {{"error_nonstandard", true}};
  }
}

// Rethrows the exception of an error object (error_json); returns when `j` is not one.
void rethrow_error(const ordered_json& j) {
  if (j.contains("input_error")) {
    // InputError composes "FILE: key 'KEY': MESSAGE"; rebuilt from its parts, what() is the same.
    const std::string file = j["input_error"].at("file").get<std::string>();
    const std::string key = j["input_error"].at("key").get<std::string>();
    std::string message = j.at("error").get<std::string>();
    const std::string prefix = (file.empty() ? "" : file + ": ") + (key.empty() ? "" : "key '" + key + "': ");
    if (message.rfind(prefix, 0) == 0) message = message.substr(prefix.size());
    throw InputError(file, key, message);
  }
  if (j.contains("error")) throw std::runtime_error(j["error"].get<std::string>());
  if (j.contains("error_nonstandard")) throw NonStandard{};
}

std::string dump(const ordered_json& j) { return j.dump(-1, ' ', false, ordered_json::error_handler_t::replace); }

// compute(text) as {"answer": text} or an error object: never throws.
std::string guarded(const TextFn& compute, const std::string& text) {
  try {
    return dump(ordered_json{{"answer", compute(text)}});
  } catch (...) {
    return dump(error_json(std::current_exception()));
  }
}

}  // namespace

std::string evaluate_to_text(const doe::Evaluator& evaluate, const doe::RunRequest& request) {
  ordered_json out;
  try {
    const doe::RunRecord rec = evaluate(request);
    out = {{"status", rec.status}, {"failure_reason", rec.failure_reason}, {"responses", rec.responses}};
  } catch (...) {
    out = error_json(std::current_exception());
  }
  return dump(out);
}

doe::RunRecord record_from_text(const std::string& text) {
  const ordered_json j = ordered_json::parse(text);
  rethrow_error(j);
  doe::RunRecord rec;
  rec.status = j.at("status").get<std::string>();
  rec.failure_reason = j.at("failure_reason").get<std::string>();
  rec.responses = j.at("responses");
  return rec;
}

bool distribute(int jobs, const TextFn& compute, const std::function<void(const TextFn& remote, int slots)>& body) {
  const int threads = threads_per_rank(jobs);
  if (is_worker()) {
    serve(threads, [&compute](const std::string& text) { return guarded(compute, text); });
    return false;
  }
  Pool pool(threads);
  const TextFn remote = [&pool, &compute](const std::string& text) {
    std::promise<std::string> answer;
    std::future<std::string> f = answer.get_future();
    pool.submit(Task{text, [&compute, text] { return guarded(compute, text); },
                     [&answer](std::string a) { answer.set_value(std::move(a)); }, 0});
    const ordered_json j = ordered_json::parse(f.get());
    rethrow_error(j);
    return j.at("answer").get<std::string>();
  };
  body(remote, size() * threads);
  return true;
}

bool distribute_evaluator(int jobs, const doe::Evaluator& evaluate,
                          const std::function<void(const doe::Evaluator& remote, int slots)>& body) {
  const TextFn compute = [&evaluate](const std::string& text) {
    return evaluate_to_text(evaluate, request_from_text(text));
  };
  return distribute(jobs, compute, [&body](const TextFn& remote, int slots) {
    body([&remote](const doe::RunRequest& request) { return record_from_text(remote(request_text(request))); }, slots);
  });
}

std::optional<opt::Result> optimize(const opt::Spec& spec, const doe::Evaluator& evaluate, opt::Options options) {
  std::optional<opt::Result> result;
  // One search thread per slot of the job: each waits on one evaluation at a time.
  distribute_evaluator(options.jobs, evaluate, [&](const doe::Evaluator& remote, int slots) {
    options.jobs = slots;
    result = opt::optimize(spec, remote, options);
  });
  return result;
}

}  // namespace sprawl::mpi
