#include "doe/progress.h"

#include <unistd.h>

namespace sprawl::doe {

ProgressPrinter::Mode ProgressPrinter::mode_for(bool quiet, std::FILE* out) {
  if (quiet) return Mode::off;
  return ::isatty(::fileno(out)) ? Mode::terminal : Mode::log;
}

ProgressPrinter::ProgressPrinter(Mode mode, std::FILE* out, std::chrono::milliseconds terminal_interval,
                                 std::chrono::milliseconds log_interval)
    : mode_(mode),
      out_(out),
      interval_(mode == Mode::terminal ? terminal_interval : log_interval),
      last_(Clock::now()) {
  // On a terminal the first line is due at once; in a log only after a full interval.
  if (mode == Mode::terminal) last_ -= terminal_interval;
}

bool ProgressPrinter::due() const { return mode_ != Mode::off && !finished_ && Clock::now() - last_ >= interval_; }

void ProgressPrinter::print(const std::string& line) {
  if (mode_ == Mode::off || finished_) return;
  if (mode_ == Mode::terminal)
    std::fprintf(out_, "\r%s\033[K", line.c_str());
  else
    std::fprintf(out_, "%s\n", line.c_str());
  std::fflush(out_);
  last_ = Clock::now();
  printed_ = true;
}

void ProgressPrinter::finish(const std::string& line) {
  if (mode_ == Mode::off || finished_) return;
  if (mode_ == Mode::log && !printed_) {
    finished_ = true;
    return;
  }
  print(line);
  if (mode_ == Mode::terminal) std::fprintf(out_, "\n");
  std::fflush(out_);
  finished_ = true;
}

}  // namespace sprawl::doe
