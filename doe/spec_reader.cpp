#include "doe/spec_reader.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/json_io.h"

namespace sprawl::doe::spec {

using nlohmann::json;

std::string child(const std::string& key, const std::string& name) {
  return key.empty() ? name : key + "." + name;
}

std::string item(const std::string& key, std::size_t index) {
  return key + "[" + std::to_string(index) + "]";
}

std::string shown(const json& value) { return excerpt(value, 80); }  // bounded: never dumps all of a deep value

void Reader::fail(const std::string& key, const std::string& message) const {
  throw InputError(file_, key, message);
}

void Reader::expected(const std::string& key, const json& got, const std::string& what) const {
  fail(key, "got " + shown(got) + ", expected " + what);
}

const json& Reader::object(const json& value, const std::string& key) const {
  if (!value.is_object()) expected(key, value, "an object");
  return value;
}

const json& Reader::array(const json& value, const std::string& key) const {
  if (!value.is_array()) expected(key, value, "an array");
  return value;
}

void Reader::only_keys(const json& obj, const std::string& key, std::initializer_list<const char*> allowed) const {
  for (const auto& [name, value] : obj.items()) {
    bool known = false;
    for (const char* a : allowed) known = known || name == a;
    if (known) continue;
    std::string list;
    for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    fail(child(key, excerpt_text(name, kMaxKeyShown)), "unknown key; expected one of: " + list);  // a 1 MB key is not echoed whole
  }
}

void Reader::require(const json& obj, const std::string& key, const char* name) const {
  if (!obj.contains(name)) fail(child(key, name), "missing (required)");
}

std::string Reader::string(const json& value, const std::string& key) const {
  if (!value.is_string()) expected(key, value, "a string");
  return value.get<std::string>();
}

double Reader::number(const json& value, const std::string& key) const {
  if (!value.is_number()) expected(key, value, "a number");
  return value.get<double>();
}

bool Reader::boolean(const json& value, const std::string& key) const {
  if (!value.is_boolean()) expected(key, value, "true or false");
  return value.get<bool>();
}

long long Reader::integer(const json& value, const std::string& key, long long min) const {
  if (!value.is_number_integer() || value.get<long long>() < min)
    expected(key, value, "an integer >= " + std::to_string(min));
  return value.get<long long>();
}

std::uint64_t Reader::unsigned_integer(const json& value, const std::string& key) const {
  // Parsed JSON holds non-negative integers as unsigned; JSON built in C++ may hold them signed.
  const bool ok = value.is_number_unsigned() || (value.is_number_integer() && value.get<long long>() >= 0);
  if (!ok) expected(key, value, "an integer >= 0");
  return value.get<std::uint64_t>();
}

std::string Reader::resolve(const std::string& path) const {
  const std::filesystem::path p(path);
  if (p.is_absolute()) return p.string();
  return (std::filesystem::path(file_).parent_path() / p).lexically_normal().string();
}

std::string Reader::read_file(const std::string& path, const std::string& key) const {
  // core/json_io.h: refuses a directory, an unreadable or oversized file, naming it.
  if (const std::string why = input_file_problem(path); !why.empty() && !key.empty())
    fail(key, "cannot read file '" + path + "': " + why);  // e.g. base.design naming a directory
  return read_input_file(path);
}

}  // namespace sprawl::doe::spec
