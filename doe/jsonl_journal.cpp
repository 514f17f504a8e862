#include "doe/jsonl_journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "core/error.h"

namespace sprawl::doe {

namespace {

[[noreturn]] void system_failure(const std::string& what, const std::string& path) {
  throw std::runtime_error(what + " '" + path + "': " + std::strerror(errno));
}

}  // namespace

JsonlJournal::JsonlJournal(const std::string& path, const JsonlJournalMessages& messages,
                           const JsonlJournalHooks& hooks, bool quiet)
    : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0 &&
      (errno == EACCES || errno == EPERM || errno == EROFS || errno == EISDIR || errno == ENOTDIR || errno == ENOENT))
    // The output folder is the user's: read-only, or the journal's name taken by a folder.
    throw InputError(path, messages.option,
                     std::string("cannot create the journal: ") + std::strerror(errno) +
                         (messages.option == "--out" ? " (expected a writable output folder)"
                                                     : " (expected a writable file that is not a folder)"));
  if (fd_ < 0) system_failure("cannot open journal", path);
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    throw InputError(path, "", messages.lock_message);
  }
  try {
    const std::size_t valid = read_existing(messages, hooks, quiet);
    if (::ftruncate(fd_, static_cast<off_t>(valid)) != 0) system_failure("cannot truncate journal", path);
    good_size_ = valid;
    if (valid == 0) append(hooks.header_line());
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

JsonlJournal::~JsonlJournal() { ::close(fd_); }  // releases the flock

std::size_t JsonlJournal::read_existing(const JsonlJournalMessages& messages, const JsonlJournalHooks& hooks,
                                        bool quiet) {
  std::ifstream in(path_, std::ios::binary);
  std::string line;
  std::size_t valid = 0;
  for (std::size_t line_no = 1; std::getline(in, line); ++line_no) {
    const bool terminated = !in.eof();  // getline stops at EOF only when the '\n' is missing
    const bool last = in.peek() == std::char_traits<char>::eof();
    if (line_no == 1 && !terminated && hooks.header_line().rfind(line, 0) != 0) {
      // An unterminated line 1 that is no prefix of our header is not a torn header: it is
      // someone's file (say '{"my":"precious"}' without a '\n'). check_header refuses it; if it
      // passes (the owner's header, complete but for its '\n'), it is rewritten whole below.
      hooks.check_header(line);
    }
    if (line_no == 1 && terminated) {
      hooks.check_header(line);
    } else if (line_no == 1 || !(terminated && hooks.accept_record(line, line_no, last))) {
      // A torn line: the kill came mid-write. Drop it; what it recorded is simply done again.
      if (!quiet)
        std::fprintf(stderr, "%s: %s: line %zu is incomplete (interrupted write); dropped, %s\n",
                     messages.prefix.c_str(), path_.c_str(), line_no, messages.redone.c_str());
      break;
    }
    valid += line.size() + 1;
  }
  return valid;
}

void JsonlJournal::append(const std::string& line) {
  if (broken_)
    throw std::runtime_error("journal '" + path_ + "' is broken: an earlier write failed (" + broken_reason_ +
                             ") and was undone; nothing more is written to it");
  const std::string text = line + "\n";
  // write(2) straight to the O_APPEND descriptor (no stdio buffer that could flush a partial
  // line later), looping over short writes.
  std::size_t done = 0;
  errno = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  if (done == text.size() && ::fsync(fd_) == 0) {
    good_size_ += text.size();
    return;
  }
  // A failed write (disk full, a file size limit, an I/O error) may have left part of the line:
  // cut the file back to its last whole line, so that no later line is joined to a fragment
  // mid-file, and refuse every later append.
  const int err = errno != 0 ? errno : EIO;
  broken_ = true;
  broken_reason_ = std::strerror(err);
  if (::ftruncate(fd_, static_cast<off_t>(good_size_)) != 0)
    broken_reason_ += "; cutting it back to its last whole line failed too: " + std::string(std::strerror(errno));
  errno = err;
  system_failure("cannot write journal", path_);
}

std::string older_journal_reason(long long version) {
  if (version == 1)
    return "it predates the signed speed (2026-12-24: a stride's speed is along the body's heading, and a backward "
           "run is status 'backward'), so its runs may hold unsigned speeds and backward runs marked ok; it must be "
           "rerun";
  return "its runs were computed by an older model; it must be rerun";
}

std::string journal_header_hash(const std::string& path, const std::string& line, const std::string& kind, int version,
                                const std::string& hint, const std::string& advice) {
  const nlohmann::json h = nlohmann::json::parse(line, nullptr, false);
  if (h.is_object() && h.contains("journal") && h["journal"] == "sprawl-" + kind && h.contains("version") &&
      h["version"].is_number_integer() && h["version"].get<long long>() < version)
    throw InputError(path, "line 1",
                     "a sprawl " + kind + " journal of version " + std::to_string(h["version"].get<long long>()) +
                         ", older than this build's version " + std::to_string(version) + ": " +
                         older_journal_reason(h["version"].get<long long>()) + ": " + advice);
  // == on a json value is false for another JSON type (value() would throw type_error: exit 1).
  if (!h.is_object() || !h.contains("journal") || h["journal"] != "sprawl-" + kind || !h.contains("version") ||
      h["version"] != version || !h.contains("hash") || !h["hash"].is_string())
    throw InputError(path, "line 1",
                     "not a sprawl " + kind + " journal (version " + std::to_string(version) + ")" + hint);
  return h["hash"].get<std::string>();
}

}  // namespace sprawl::doe
