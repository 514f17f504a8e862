// doe/progress.h: in place on a terminal, whole lines at an interval in a log, nothing when quiet,
// and a short run silent in a log (so a log or a captured stderr of a quick run is unchanged).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "doe/progress.h"

namespace sprawl::doe {
namespace {

std::string contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  char buf[256];
  while (std::fgets(buf, sizeof buf, f)) s += buf;
  return s;
}

using std::chrono::milliseconds;

TEST(ProgressPrinter, LogModeWritesWholeLinesAtItsInterval) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ProgressPrinter p(ProgressPrinter::Mode::log, f, milliseconds(250), milliseconds(30));
  EXPECT_FALSE(p.due()) << "a log's first line waits a full interval";
  std::this_thread::sleep_for(milliseconds(40));
  ASSERT_TRUE(p.due());
  p.print("doe: 1/3 runs");
  EXPECT_FALSE(p.due());
  p.finish("doe: 3/3 runs");
  EXPECT_FALSE(p.due());
  p.print("after finish");  // ignored
  EXPECT_EQ(contents(f), "doe: 1/3 runs\ndoe: 3/3 runs\n");
  std::fclose(f);
}

TEST(ProgressPrinter, ShortRunIsSilentInALog) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ProgressPrinter p(ProgressPrinter::Mode::log, f);
  EXPECT_FALSE(p.due());
  p.finish("doe: 2/2 runs");
  EXPECT_EQ(contents(f), "");
  std::fclose(f);
}

TEST(ProgressPrinter, TerminalRedrawsInPlaceAndEndsTheLine) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ProgressPrinter p(ProgressPrinter::Mode::terminal, f);
  ASSERT_TRUE(p.due()) << "the first line at once on a terminal";
  p.print("a");
  EXPECT_FALSE(p.due()) << "then at most every 250 ms";
  p.finish("b");
  EXPECT_EQ(contents(f), "\ra\033[K\rb\033[K\n");
  std::fclose(f);
}

TEST(ProgressPrinter, QuietPrintsNothing) {
  EXPECT_EQ(ProgressPrinter::mode_for(true), ProgressPrinter::Mode::off);
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(ProgressPrinter::mode_for(false, f), ProgressPrinter::Mode::log) << "a file is not a terminal";
  ProgressPrinter p(ProgressPrinter::Mode::off, f);
  EXPECT_FALSE(p.due());
  p.print("x");
  p.finish("y");
  EXPECT_EQ(contents(f), "");
  std::fclose(f);
}

}  // namespace
}  // namespace sprawl::doe
