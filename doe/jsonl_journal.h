// The durable-JSONL mechanics shared by the DOE run journal (doe/journal.h), the optimizer's
// evaluation journal (optimize/journal.h), the calibrate run journal (identify/calibrate.cpp) and
// the explain run journal (apps/explain_command.cpp); each owner supplies what its lines mean.
//
// Opening: the file is opened with O_APPEND|O_CREAT|O_CLOEXEC and held under a non-blocking
// exclusive flock() (InputError with the owner's message when another process holds it). The
// existing lines are read: line 1 goes to check_header (which throws if it is not the owner's),
// every further line to accept_record (which stores it, throws, or returns false for a torn last
// line). An unterminated line 1 goes to check_header too unless it is a prefix of header_line()
// (a torn header), so that a stranger's file is refused, never truncated. A torn line — no '\n',
// or not accepted — is dropped with a note on stderr unless quiet,
// and the file is truncated after the last whole line. A new (or emptied) file gets header_line().
// append() writes one line with write(2) (looping over short writes), then fsync. A failed
// write or fsync cuts the file back to its size after the last whole line (ftruncate) and marks
// the journal broken: that append throws std::runtime_error naming the file and the errno, and
// every later append throws without writing. The destructor closes the file, which releases
// the lock.
#pragma once

#include <cstddef>
#include <cstdio>
#include <functional>
#include <string>

namespace sprawl::doe {

struct JsonlJournalHooks {
  std::function<void(const std::string& line)> check_header;
  std::function<bool(const std::string& line, std::size_t line_no, bool last)> accept_record;
  std::function<std::string()> header_line;
};

struct JsonlJournalMessages {
  std::string prefix;            // of the torn-line note, e.g. "doe"
  std::string lock_message;      // the InputError when the journal is locked by another process
  std::string redone;            // what the torn-line note says happens, e.g. "its run will be redone"
  std::string option = "--out";  // the option an unwritable path is blamed on (the output folder's)
};

class JsonlJournal {
 public:
  JsonlJournal(const std::string& path, const JsonlJournalMessages& messages, const JsonlJournalHooks& hooks,
               bool quiet);
  ~JsonlJournal();
  JsonlJournal(const JsonlJournal&) = delete;
  JsonlJournal& operator=(const JsonlJournal&) = delete;

  // Appends one line (without line breaks) and makes it durable. Not thread-safe.
  void append(const std::string& line);

 private:
  // Reads the existing lines; returns the byte length of the valid prefix.
  std::size_t read_existing(const JsonlJournalMessages& messages, const JsonlJournalHooks& hooks, bool quiet);

  std::string path_;
  int fd_ = -1;
  std::size_t good_size_ = 0;  // bytes up to the end of the last whole line written or read
  bool broken_ = false;        // a write failed: no more appends
  std::string broken_reason_;
};

// What every owner advises when it refuses an older journal (explain's names its own option).
inline constexpr const char* kOlderJournalAdvice = "use another output directory, or delete the journal to start over";

// Why a journal of an older `version` cannot be resumed (the four journals bump their version
// together): version 1 predates the signed speed (2026-12-24); a later bump adds its own reason here.
std::string older_journal_reason(long long version);

// The check every owner makes of its line 1, {"journal": "sprawl-<kind>", "version": version, ...,
// "hash": "..."}: returns the journal's hash; InputError(path, "line 1", "not a sprawl <kind>
// journal (version <version>)" + hint) when the line is not that (not JSON, another journal, another
// version, a field of another JSON type). A header of this kind with an older (integer) version gets
// InputError(path, "line 1", "a sprawl <kind> journal of version <old>, older than this build's
// version <version>: " + older_journal_reason(old) + ": " + advice) instead.
// The owner compares the hash with its own and says what changed.
std::string journal_header_hash(const std::string& path, const std::string& line, const std::string& kind, int version,
                                const std::string& hint = "", const std::string& advice = kOlderJournalAdvice);

}  // namespace sprawl::doe
