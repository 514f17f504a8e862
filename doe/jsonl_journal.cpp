#include "doe/jsonl_journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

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
    file_ = ::fdopen(fd_, "a");
    if (!file_) system_failure("cannot open journal", path);
    if (valid == 0) append(hooks.header_line());
  } catch (...) {
    if (file_)
      std::fclose(file_);
    else
      ::close(fd_);
    throw;
  }
}

JsonlJournal::~JsonlJournal() { std::fclose(file_); }  // releases the flock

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
  const std::string text = line + "\n";
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size() || std::fflush(file_) != 0 || ::fsync(fd_) != 0)
    system_failure("cannot write journal", path_);
}

}  // namespace sprawl::doe
