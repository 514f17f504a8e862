#include "mpi/pool.h"

#include <mpi.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <list>
#include <memory>
#include <stdexcept>

namespace sprawl::mpi {

namespace {

enum Tag : int { kHello = 101, kTask = 102, kResult = 103, kStop = 104 };
constexpr auto kPoll = std::chrono::milliseconds(1);

std::atomic<bool> g_pool_made{false};

int world_size() {
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

// Non-blocking sends whose buffers live until they complete: two ranks sending large messages
// to each other at once never deadlock.
class Outbox {
 public:
  void send(std::string text, int dest, int tag) {
    auto& e = pending_.emplace_back();
    e.text = std::make_unique<std::string>(std::move(text));
    MPI_Isend(e.text->data(), static_cast<int>(e.text->size()), MPI_CHAR, dest, tag, MPI_COMM_WORLD, &e.request);
    prune();
  }
  void prune() {
    for (auto it = pending_.begin(); it != pending_.end();) {
      int flag = 0;
      MPI_Test(&it->request, &flag, MPI_STATUS_IGNORE);
      it = flag ? pending_.erase(it) : std::next(it);
    }
  }
  void drain() {
    for (auto& e : pending_) MPI_Wait(&e.request, MPI_STATUS_IGNORE);
    pending_.clear();
  }

 private:
  struct Entry {
    std::unique_ptr<std::string> text;
    MPI_Request request;
  };
  std::list<Entry> pending_;
};

// One message from `source` (or any), if there is one: tag, source, text.
bool receive(int source, int& tag, int& from, std::string& text) {
  int flag = 0;
  MPI_Status st;
  MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
  if (!flag) return false;
  int count = 0;
  MPI_Get_count(&st, MPI_CHAR, &count);
  text.assign(static_cast<std::size_t>(count), '\0');
  MPI_Recv(text.data(), count, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  tag = st.MPI_TAG;
  from = st.MPI_SOURCE;
  return true;
}

// "ID\nTEXT" -> ID, TEXT
std::uint64_t split_id(const std::string& msg, std::string& rest) {
  const auto nl = msg.find('\n');
  if (nl == std::string::npos) throw std::runtime_error("mpi: malformed message (no id)");
  rest = msg.substr(nl + 1);
  return std::stoull(msg.substr(0, nl));
}

Outbox g_outbox;  // of the dispatcher thread (rank 0) or of serve()'s thread (workers)

}  // namespace

Pool::Pool(int local_jobs) : local_jobs_(std::max(0, local_jobs)), ranks_(world_size()) {
  g_pool_made = true;
  free_.assign(static_cast<std::size_t>(ranks_), 0);
  dispatcher_ = std::thread([this] { dispatch(); });
  for (int t = 0; t < local_jobs_; ++t) locals_.emplace_back([this] { local_worker(); });
}

Pool::~Pool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    queue_.clear();
  }
  cv_.notify_all();
  for (auto& t : locals_) t.join();
  dispatcher_.join();
}

void Pool::submit(Task task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(task));
  }
  cv_.notify_all();
}

std::size_t Pool::cancel(std::uint64_t batch) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t before = queue_.size();
  queue_.erase(std::remove_if(queue_.begin(), queue_.end(), [&](const Task& t) { return t.batch == batch; }),
               queue_.end());
  return before - queue_.size();
}

void Pool::local_worker() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    Task t = std::move(queue_.front());
    queue_.pop_front();
    ++local_busy_;
    lock.unlock();
    t.done(t.local());
    lock.lock();
    --local_busy_;
    cv_.notify_all();
  }
}

bool Pool::poll_one() {
  int tag = 0, from = 0;
  std::string msg;
  if (!receive(MPI_ANY_SOURCE, tag, from, msg)) return false;
  const auto r = static_cast<std::size_t>(from);
  if (tag == kHello) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_[r] += std::max(1, std::atoi(msg.c_str()));
  } else if (tag == kResult) {
    std::string result;
    const std::uint64_t id = split_id(msg, result);
    std::function<void(std::string)> done;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto it = in_flight_.find(id);
      if (it == in_flight_.end()) throw std::runtime_error("mpi: a result for a task never sent");
      done = std::move(it->second);
      in_flight_.erase(it);
      ++free_[r];
    }
    done(std::move(result));
  }
  return true;
}

void Pool::dispatch() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    // Hand out queued tasks to free remote slots, the rank with the most free slots first.
    while (!queue_.empty()) {
      const auto best = std::max_element(free_.begin() + 1, free_.end());
      if (best == free_.end() || *best <= 0) break;
      Task t = std::move(queue_.front());
      queue_.pop_front();
      const std::uint64_t id = next_id_++;
      in_flight_[id] = std::move(t.done);
      --*best;
      const int dest = static_cast<int>(best - free_.begin());
      lock.unlock();
      g_outbox.send(std::to_string(id) + "\n" + t.text, dest, kTask);
      lock.lock();
    }
    if (stopping_ && in_flight_.empty()) break;
    lock.unlock();
    g_outbox.prune();
    const bool got = poll_one();
    lock.lock();
    if (!got) cv_.wait_for(lock, kPoll);
  }
  lock.unlock();
  // Every worker, also one whose hello has not arrived yet (rank 0 may have done a short study
  // alone): it is waiting in serve(), or will be.
  for (int r = 1; r < ranks_; ++r) g_outbox.send("", r, kStop);
  g_outbox.drain();
}

void release_workers() {
  if (g_pool_made) return;
  g_pool_made = true;
  for (int r = 1; r < world_size(); ++r) g_outbox.send("", r, kStop);
  g_outbox.drain();
}

void serve(int jobs, const std::function<std::string(const std::string&)>& compute) {
  g_pool_made = true;  // a worker never releases anyone
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const char* die = std::getenv("SPRAWL_MPI_TEST_DIE_AFTER");
  const long die_after = (die && rank == 1) ? std::atol(die) : -1;

  std::mutex mutex;
  std::condition_variable cv;
  std::deque<std::pair<std::uint64_t, std::string>> tasks, results;
  bool stop = false;
  std::vector<std::thread> threads;
  for (int t = 0; t < std::max(1, jobs); ++t)
    threads.emplace_back([&] {
      std::unique_lock<std::mutex> lock(mutex);
      for (;;) {
        cv.wait(lock, [&] { return stop || !tasks.empty(); });
        if (stop) return;
        auto [id, text] = std::move(tasks.front());
        tasks.pop_front();
        lock.unlock();
        std::string out = compute(text);
        lock.lock();
        results.emplace_back(id, std::move(out));
        cv.notify_all();
      }
    });

  g_outbox.send(std::to_string(std::max(1, jobs)), 0, kHello);
  long sent = 0;
  std::unique_lock<std::mutex> lock(mutex);
  for (;;) {
    while (!results.empty()) {
      auto [id, out] = std::move(results.front());
      results.pop_front();
      lock.unlock();
      g_outbox.send(std::to_string(id) + "\n" + out, 0, kResult);
      ++sent;
      lock.lock();
    }
    lock.unlock();
    g_outbox.prune();
    int tag = 0, from = 0;
    std::string msg;
    const bool got = receive(0, tag, from, msg);
    lock.lock();
    if (got && tag == kStop) break;
    if (got && tag == kTask) {
      if (die_after >= 0 && sent >= die_after) ::raise(SIGKILL);  // tests only: die holding a run
      std::string text;
      const std::uint64_t id = split_id(msg, text);
      tasks.emplace_back(id, std::move(text));
      cv.notify_all();
    }
    if (!got && results.empty()) cv.wait_for(lock, kPoll);
  }
  stop = true;
  tasks.clear();
  lock.unlock();
  cv.notify_all();
  for (auto& t : threads) t.join();
  g_outbox.drain();
}

}  // namespace sprawl::mpi
