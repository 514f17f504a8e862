// One progress printer for the long verbs (sprawl doe, sprawl optimize). On a terminal the line is
// redrawn in place ("\r...\033[K") at most every 250 ms and ends with a newline at finish(). Off a
// terminal (a log file, CI, a pipe, nohup) a whole line is appended at most every 10 s, so a log
// shows that a long study is alive and how far it is without flooding; a run shorter than the
// first interval prints nothing there (its summary says the rest), and a run that printed any line
// prints its last state at finish(). Quiet prints nothing. Not thread-safe: the caller serializes.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace sprawl::doe {

class ProgressPrinter {
 public:
  enum class Mode { off, terminal, log };
  // off when quiet, terminal when `out` is a terminal, else log.
  static Mode mode_for(bool quiet, std::FILE* out = stderr);

  explicit ProgressPrinter(Mode mode, std::FILE* out = stderr,
                           std::chrono::milliseconds terminal_interval = std::chrono::milliseconds(250),
                           std::chrono::milliseconds log_interval = std::chrono::milliseconds(10000));

  // True when a line is due: the mode's interval has passed since the last line (or the start).
  bool due() const;
  void print(const std::string& line);
  // The last state: on a terminal always (if anything was printed or `line` is the first), in a log
  // only if a line was printed before; then a newline on a terminal.
  void finish(const std::string& line);
  Mode mode() const { return mode_; }

 private:
  using Clock = std::chrono::steady_clock;
  Mode mode_;
  std::FILE* out_;
  std::chrono::milliseconds interval_;
  Clock::time_point last_;
  bool printed_ = false, finished_ = false;
};

}  // namespace sprawl::doe
