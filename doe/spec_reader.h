// Reading a JSON spec (a study file, an optimizer spec) with errors that name the file and the
// dotted key ("study.json: key 'factors[1].levels': got [], expected ..."), as core/error.h
// asks. The one reader of both formats: doe/study.cpp and optimize/spec.cpp share every check
// here (numbers finite, integers in range, paths accepted by the validator, each path set once,
// the "base" and "simulation" sections and a coupled path's syntax).
#pragma once

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sprawl::doe {

// Throws InputError if the parameter path is unknown. An empty validator accepts every path.
using PathValidator = std::function<void(const std::string& path)>;

// A coupled path, as a study factor or an optimizer variable writes it:
// "couple": {PATH: {"scale": S}} sets PATH = S x the factor's (variable's) value in every run.
struct Coupling {
  std::string path;
  double scale = 0;
};

}  // namespace sprawl::doe

namespace sprawl::doe::spec {

std::string child(const std::string& key, const std::string& name);  // ("base", "set") -> "base.set"
std::string item(const std::string& key, std::size_t index);         // ("factors", 1) -> "factors[1]"
std::string shown(const nlohmann::json& value);                      // compact, cut to ~80 chars
std::string number_text(double v);                                   // %.15g

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }

  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  // "got <value>, expected <what>"
  [[noreturn]] void expected(const std::string& key, const nlohmann::json& got, const std::string& what) const;

  const nlohmann::json& object(const nlohmann::json& value, const std::string& key) const;
  const nlohmann::json& array(const nlohmann::json& value, const std::string& key) const;
  void only_keys(const nlohmann::json& object, const std::string& key,
                 std::initializer_list<const char*> allowed) const;
  void require(const nlohmann::json& object, const std::string& key, const char* name) const;

  std::string string(const nlohmann::json& value, const std::string& key) const;
  double number(const nlohmann::json& value, const std::string& key) const;  // finite only
  bool boolean(const nlohmann::json& value, const std::string& key) const;
  long long integer(const nlohmann::json& value, const std::string& key, long long min,
                    long long max = std::numeric_limits<long long>::max()) const;
  std::uint64_t unsigned_integer(const nlohmann::json& value, const std::string& key) const;

  // A path written in the spec, relative to the spec file's folder unless absolute.
  std::string resolve(const std::string& path) const;
  // The bytes of a file named at `key`.
  std::string read_file(const std::string& path, const std::string& key) const;
  // The spec file itself, parsed (not valid JSON -> InputError naming the file).
  nlohmann::json parse_file() const;

 private:
  std::string file_;
};

// A parameter path written at `key`: non-empty and accepted by `validate` (if given).
void check_path(const Reader& in, const std::string& key, const std::string& path, const PathValidator& validate);
// A value a path may be set to, as a scenario field holds it: a finite number, a string or a bool.
void check_scalar(const Reader& in, const std::string& key, const nlohmann::json& value);

// Records which key sets each path; a path set twice has no single value, so it is an error.
class PathOwners {
 public:
  explicit PathOwners(const Reader& in) : in_(in) {}
  void claim(const std::string& path, const std::string& key);

 private:
  const Reader& in_;
  std::map<std::string, std::string> owners_;
};

// The sections every spec shares: "base": {"design": FILE, "set": {PATH: VALUE}} and
// "simulation": {KEY: VALUE} (key k is the path simulation.k).
struct Base {
  std::string design;                                                    // resolved ("" = none)
  nlohmann::ordered_json set = nlohmann::ordered_json::object();         // path -> value, sorted
  nlohmann::ordered_json simulation = nlohmann::ordered_json::object();  // key -> value, sorted
  nlohmann::json canonical = nlohmann::json::object();                   // {"design": as written, "set": {...}}
  std::string design_bytes;                                              // the design file's bytes (for the hash)
};
Base read_base(const Reader& in, const nlohmann::json& spec, const PathValidator& validate, PathOwners& owners);

// "couple": {PATH: {"scale": S}, ...} at `key` (doe::Coupling), sorted by path.
std::vector<Coupling> read_couple(const Reader& in, const nlohmann::json& couple, const std::string& key,
                                  const PathValidator& validate);

}  // namespace sprawl::doe::spec
