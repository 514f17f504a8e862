#include "optimize/journal.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "core/error.h"

namespace sprawl::opt {

namespace {

using nlohmann::json;

constexpr int kJournalVersion = 1;

[[noreturn]] void system_failure(const std::string& what, const std::string& path) {
  throw std::runtime_error(what + " '" + path + "': " + std::strerror(errno));
}

std::string header_line(const Spec& spec) {
  nlohmann::ordered_json h = {
      {"journal", "sprawl-optimize"}, {"version", kJournalVersion}, {"spec", spec.name}, {"hash", spec.hash}};
  return h.dump();
}

void check_header(const std::string& path, const std::string& line, const Spec& spec) {
  json h = json::parse(line, nullptr, false);
  if (!h.is_object() || h["journal"] != "sprawl-optimize" || h["version"] != kJournalVersion || !h["hash"].is_string())
    throw InputError(path, "line 1", "not a sprawl optimize journal (version " + std::to_string(kJournalVersion) + ")");
  const std::string hash = h["hash"].get<std::string>();
  if (hash != spec.hash)
    throw InputError(path, "hash",
                     "this journal was written by a different optimize spec (journal hash " + hash + ", spec '" +
                         spec.file + "' hash " + spec.hash +
                         "): the spec or its base design changed. Use another output directory, or delete the "
                         "journal to start over");
}

}  // namespace

EvaluationJournal::EvaluationJournal(const std::string& path, const Spec& spec, bool quiet) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) system_failure("cannot open journal", path);
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    throw InputError(path, "", "another process is optimizing into the same directory (the journal is locked)");
  }
  try {
    bool need_header = false;
    const std::size_t valid = read_existing(spec, quiet, need_header);
    if (::ftruncate(fd_, static_cast<off_t>(valid)) != 0) system_failure("cannot truncate journal", path);
    file_ = ::fdopen(fd_, "a");
    if (!file_) system_failure("cannot open journal", path);
    if (need_header) append(header_line(spec));
  } catch (...) {
    if (file_) std::fclose(file_);
    else ::close(fd_);
    throw;
  }
}

EvaluationJournal::~EvaluationJournal() { std::fclose(file_); }  // releases the flock

std::size_t EvaluationJournal::read_existing(const Spec& spec, bool quiet, bool& need_header) {
  std::ifstream in(path_, std::ios::binary);
  std::string line;
  std::size_t valid = 0;
  for (std::size_t line_no = 1; std::getline(in, line); ++line_no) {
    const bool terminated = !in.eof();  // getline stops at EOF only when the '\n' is missing
    const bool last = in.peek() == std::char_traits<char>::eof();
    if (line_no == 1 && terminated) {
      check_header(path_, line, spec);
    } else if (line_no == 1 || !(terminated && accept_record(line, line_no, last))) {
      if (!quiet)
        std::fprintf(stderr,
                     "optimize: %s: line %zu is incomplete (interrupted write); dropped, its point will be "
                     "simulated again\n",
                     path_.c_str(), line_no);
      break;
    }
    valid += line.size() + 1;
  }
  need_header = valid == 0;
  return valid;
}

bool EvaluationJournal::accept_record(const std::string& line, std::size_t line_no, bool last) {
  const nlohmann::ordered_json r = nlohmann::ordered_json::parse(line, nullptr, false);
  const bool shaped = r.is_object() && r.contains("key") && r["key"].is_string() && r.contains("status") &&
                      r["status"].is_string() && r.contains("failure_reason") && r["failure_reason"].is_string() &&
                      r.contains("responses") && r.contains("seed") && r["seed"].is_number_unsigned();
  const std::string key = "line " + std::to_string(line_no);
  if (!shaped) {
    if (last) return false;
    throw InputError(path_, key, "not an evaluation record, and not the last line: the journal is damaged");
  }
  const std::string point = r["key"].get<std::string>();
  if (!records_.emplace(point, r).second)
    throw InputError(path_, key, "point " + point + " appears twice: the journal is damaged");
  return true;
}

void EvaluationJournal::append(const std::string& line) {
  const std::string text = line + "\n";
  std::lock_guard<std::mutex> lock(mutex_);
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size() || std::fflush(file_) != 0 || ::fsync(fd_) != 0)
    system_failure("cannot write journal", path_);
}

}  // namespace sprawl::opt
