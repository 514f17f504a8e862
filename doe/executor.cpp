#include "doe/executor.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

namespace sprawl::doe {

void ThreadExecutor::run(const std::vector<std::size_t>& indices, const RunTask& task, const RunDone& on_done) {
  const std::size_t hw = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t n =
      std::min(jobs_ > 0 ? static_cast<std::size_t>(jobs_) : hw, std::max<std::size_t>(indices.size(), 1));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;  // serializes on_done and guards error
  std::exception_ptr error;
  const auto worker = [&] {
    for (std::size_t k; !stop && (k = next++) < indices.size();) {
      const std::string record = task(indices[k]);
      std::lock_guard<std::mutex> lock(mutex);
      if (stop) return;  // on_done failed for another worker: leave its state as it is
      try {
        on_done(indices[k], record);
      } catch (...) {
        error = std::current_exception();
        stop = true;
        return;
      }
    }
  };
  std::vector<std::thread> threads;
  try {
    for (std::size_t t = 0; t < n; ++t) threads.emplace_back(worker);
  } catch (...) {  // no thread for another worker: let the started ones finish, then report
    stop = true;
    for (auto& t : threads) t.join();
    throw;
  }
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

void parallel_for(std::size_t count, int jobs, const std::function<void(std::size_t)>& body) {
  std::vector<std::size_t> indices(count);
  for (std::size_t i = 0; i < count; ++i) indices[i] = i;
  ThreadExecutor(jobs).run(
      indices,
      [&](std::size_t i) {
        body(i);
        return std::string();
      },
      [](std::size_t, const std::string&) {});
}

std::string ThreadExecutor::describe() const {
  const int n = jobs_ > 0 ? jobs_ : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::to_string(n) + (n == 1 ? " thread" : " threads");
}

}  // namespace sprawl::doe
