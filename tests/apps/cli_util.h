// Running the sprawl CLI from a test, as a user would.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace sprawl::test {

struct CliResult {
  int code;         // exit code (-1 if it did not exit normally)
  std::string out;  // what it printed on stdout (and stderr unless redirected in args)
};

// Runs `sprawl ARGS` through the shell; `args` may redirect (e.g. "2>/dev/null").
inline CliResult run_cli(const std::string& args) {
  const std::string cmd = std::string(SPRAWL_CLI) + " " + args;
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// As run_cli, under `timeout`: a run over `seconds` is killed and gives code 124 (a hang is a
// failure, not a stuck test).
inline CliResult run_cli_timed(const std::string& args, int seconds) {
  const std::string cmd = "timeout -k 5 " + std::to_string(seconds) + " " + std::string(SPRAWL_CLI) + " " + args;
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace sprawl::test
