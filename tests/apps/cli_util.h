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

// Runs a shell command line; its exit code and stdout.
inline CliResult run_shell(const std::string& cmd) {
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// Runs `sprawl ARGS` through the shell; `args` may redirect (e.g. "2>/dev/null").
inline CliResult run_cli(const std::string& args) { return run_shell(std::string(SPRAWL_CLI) + " " + args); }

// As run_cli, under `timeout`: a run over `seconds` is killed and gives code 124 (a hang is a
// failure, not a stuck test).
inline CliResult run_cli_timed(const std::string& args, int seconds) {
  return run_shell("timeout -k 5 " + std::to_string(seconds) + " " + std::string(SPRAWL_CLI) + " " + args);
}

}  // namespace sprawl::test
