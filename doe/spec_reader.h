// Internal to doe/: reading a JSON spec with errors that name the file and the dotted key
// ("study.json: key 'factors[1].levels': got [], expected ..."), as core/error.h asks.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>

#include <nlohmann/json.hpp>

namespace sprawl::doe::spec {

std::string child(const std::string& key, const std::string& name);  // ("base", "set") -> "base.set"
std::string item(const std::string& key, std::size_t index);         // ("factors", 1) -> "factors[1]"
std::string shown(const nlohmann::json& value);                      // compact, cut to ~80 chars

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
  double number(const nlohmann::json& value, const std::string& key) const;
  bool boolean(const nlohmann::json& value, const std::string& key) const;
  long long integer(const nlohmann::json& value, const std::string& key, long long min) const;
  std::uint64_t unsigned_integer(const nlohmann::json& value, const std::string& key) const;

  // A path written in the spec, relative to the spec file's folder unless absolute.
  std::string resolve(const std::string& path) const;
  // The bytes of a file named at `key`.
  std::string read_file(const std::string& path, const std::string& key) const;

 private:
  std::string file_;
};

}  // namespace sprawl::doe::spec
