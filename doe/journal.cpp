#include "doe/journal.h"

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

using nlohmann::json;

constexpr int kJournalVersion = 1;

[[noreturn]] void system_failure(const std::string& what, const std::string& path) {
  throw std::runtime_error(what + " '" + path + "': " + std::strerror(errno));
}

std::string header_line(const Study& study) {
  nlohmann::ordered_json h = {{"journal", "sprawl-doe"}, {"version", kJournalVersion}, {"study", study.name},
                              {"hash", study.hash}, {"runs", study.runs()}};
  return h.dump();
}

// The header of an existing journal; InputError if it is not ours or belongs to another study.
void check_header(const std::string& path, const std::string& line, const Study& study) {
  json h = json::parse(line, nullptr, false);  // non-const: [] on a missing key gives null
  if (!h.is_object() || h["journal"] != "sprawl-doe" || h["version"] != kJournalVersion || !h["hash"].is_string())
    throw InputError(path, "line 1", "not a sprawl doe journal (version " + std::to_string(kJournalVersion) + ")");
  const std::string hash = h["hash"].get<std::string>();
  if (hash != study.hash)
    throw InputError(path, "hash",
                     "this journal was written by a different study (journal hash " + hash + ", study '" + study.file +
                         "' hash " + study.hash + "): the study, its base design or its matrix CSV changed. "
                         "Use another output directory, or delete the journal to start over");
}

}  // namespace

Journal::Journal(const std::string& path, const Study& study, bool quiet)
    : path_(path), records_(study.runs()) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) system_failure("cannot open journal", path);
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    throw InputError(path, "", "another process is running this study in the same directory (the journal is locked)");
  }
  try {
    bool need_header = false;
    const std::size_t valid = read_existing(study, quiet, need_header);
    if (::ftruncate(fd_, static_cast<off_t>(valid)) != 0) system_failure("cannot truncate journal", path);
    file_ = ::fdopen(fd_, "a");
    if (!file_) system_failure("cannot open journal", path);
    if (need_header) append(header_line(study));
  } catch (...) {
    if (file_) std::fclose(file_);
    else ::close(fd_);
    throw;
  }
}

Journal::~Journal() { std::fclose(file_); }  // releases the flock

std::size_t Journal::read_existing(const Study& study, bool quiet, bool& need_header) {
  std::ifstream in(path_, std::ios::binary);
  std::string line;
  std::size_t valid = 0;
  for (std::size_t line_no = 1; std::getline(in, line); ++line_no) {
    const bool terminated = !in.eof();  // getline stops at EOF only when the '\n' is missing
    const bool last = in.peek() == std::char_traits<char>::eof();
    if (line_no == 1 && terminated) {
      check_header(path_, line, study);
    } else if (line_no == 1 || !(terminated && accept_record(line, line_no, last))) {
      // A torn line: the kill came mid-write. Drop it; its run is simply done again.
      if (!quiet)
        std::fprintf(stderr, "doe: %s: line %zu is incomplete (interrupted write); dropped, its run will be redone\n",
                     path_.c_str(), line_no);
      break;
    }
    valid += line.size() + 1;
  }
  need_header = valid == 0;
  return valid;
}

// Stores a run line; false if it is torn (only allowed on the last line).
bool Journal::accept_record(const std::string& line, std::size_t line_no, bool last) {
  const json r = json::parse(line, nullptr, false);
  const bool shaped = r.is_object() && r.contains("run_index") && r["run_index"].is_number_unsigned() &&
                      r.contains("status") && r.contains("responses");
  const std::string key = "line " + std::to_string(line_no);
  if (!shaped) {
    if (last) return false;
    throw InputError(path_, key, "not a run record, and not the last line: the journal is damaged");
  }
  const std::size_t index = r["run_index"].get<std::size_t>();
  if (index >= records_.size())
    throw InputError(path_, key, "run " + std::to_string(index) + " is outside this study's " +
                                     std::to_string(records_.size()) + " runs: the journal is damaged");
  if (!records_[index].is_null())
    throw InputError(path_, key, "run " + std::to_string(index) + " appears twice: the journal is damaged");
  records_[index] = r;
  return true;
}

void Journal::append(const std::string& line) {
  const std::string text = line + "\n";
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size() || std::fflush(file_) != 0 ||
      ::fsync(fd_) != 0)
    system_failure("cannot write journal", path_);
}

}  // namespace sprawl::doe
