// doe::JsonlJournal's write failure (issue 19 review 3): a write cut short by a file size limit
// leaves no partial line behind, and the journal refuses further appends.
#include "doe/jsonl_journal.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <stdexcept>
#include <string>

#include "core/error.h"
#include "doe_test_util.h"

namespace sprawl::doe {
namespace {

JsonlJournalHooks plain_hooks() {
  return {[](const std::string& line) {
            if (line != "HEADER") throw std::runtime_error("not ours");
          },
          [](const std::string&, std::size_t, bool) { return true; }, [] { return std::string("HEADER"); }};
}

TEST(JsonlJournal, AFailedWriteIsCutBackToTheLastWholeLineAndLaterAppendsAreRefused) {
  const testing::ScratchDir dir;
  const std::string path = dir / "j.jsonl";
  const JsonlJournalMessages msgs{"test", "locked", "redone"};
  // In a child process: RLIMIT_FSIZE lets the header and one 11-byte line through, then cuts the
  // 41-byte line short (write returns a short count, then EFBIG; SIGXFSZ ignored).
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    int code = 0;
    try {
      JsonlJournal j(path, msgs, plain_hooks(), true);
      const rlimit limit{7 + 11 + 15, 7 + 11 + 15};  // "HEADER\n" + "aaaaaaaaaa\n" + 15 bytes
      if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(20);
      j.append(std::string(10, 'a'));
      try {
        j.append(std::string(40, 'b'));
        code = 10;  // the write should have failed
      } catch (const std::runtime_error& e) {
        if (std::string(e.what()).find("cannot write journal") == std::string::npos) code = 11;
      }
      try {
        j.append("c");
        code = 12;  // a broken journal takes no more lines
      } catch (const std::runtime_error& e) {
        if (std::string(e.what()).find("broken") == std::string::npos) code = 13;
      }
    } catch (...) {
      code = 14;
    }
    ::_exit(code);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(testing::read_file(path), "HEADER\naaaaaaaaaa\n") << "no fragment of the failed line is left";
  // The file reopens as a whole journal and takes the next line after its last whole one.
  {
    JsonlJournal j(path, msgs, plain_hooks(), true);
    j.append("next");
  }
  EXPECT_EQ(testing::read_file(path), "HEADER\naaaaaaaaaa\nnext\n");
}

// An older journal is refused with the reason of its version and the owners' one advice: version 1
// predates the signed speed; a later bump (here a build of version 3 reading a version-2 journal)
// must not say so.
TEST(JsonlJournal, AnOlderVersionIsRefusedWithItsOwnReason) {
  auto refusal = [](int old_version, int build_version) -> std::string {
    const std::string line =
        R"({"journal": "sprawl-doe", "version": )" + std::to_string(old_version) + R"(, "hash": "h"})";
    try {
      journal_header_hash("runs.jsonl", line, "doe", build_version);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  const std::string v1 = refusal(1, 2), v2 = refusal(2, 3);
  EXPECT_NE(v1.find("a sprawl doe journal of version 1, older than this build's version 2: it predates the signed "
                    "speed (2026-12-24"),
            std::string::npos)
      << v1;
  EXPECT_NE(v1.find(std::string(": ") + kOlderJournalAdvice), std::string::npos) << v1;
  EXPECT_NE(v2.find("a sprawl doe journal of version 2, older than this build's version 3: "), std::string::npos) << v2;
  EXPECT_EQ(v2.find("signed speed"), std::string::npos) << v2;
  EXPECT_NE(v2.find(kOlderJournalAdvice), std::string::npos) << v2;
  EXPECT_EQ(refusal(2, 2), "(accepted)");
}

}  // namespace
}  // namespace sprawl::doe
