#include "doe/spec_reader.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/json_io.h"

namespace sprawl::doe::spec {

using nlohmann::json;

std::string child(const std::string& key, const std::string& name) { return key.empty() ? name : key + "." + name; }

std::string item(const std::string& key, std::size_t index) { return key + "[" + std::to_string(index) + "]"; }

std::string shown(const json& value) { return excerpt(value, 80); }  // bounded: never dumps all of a deep value

std::string number_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.15g", v);
  return text;
}

void Reader::fail(const std::string& key, const std::string& message) const { throw InputError(file_, key, message); }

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
    fail(child(key, excerpt_text(name, kMaxKeyShown)),
         "unknown key; expected one of: " + list);  // a 1 MB key is not echoed whole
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
  // JSON text cannot hold inf or nan, but a spec built in C++ or Python can.
  if (!value.is_number() || !std::isfinite(value.get<double>())) expected(key, value, "a finite number");
  return value.get<double>();
}

bool Reader::boolean(const json& value, const std::string& key) const {
  if (!value.is_boolean()) expected(key, value, "true or false");
  return value.get<bool>();
}

long long Reader::integer(const json& value, const std::string& key, long long min, long long max) const {
  const bool in_range = value.is_number_integer() &&
                        !(value.is_number_unsigned() && value.get<std::uint64_t>() > static_cast<std::uint64_t>(max)) &&
                        value.get<long long>() >= min && value.get<long long>() <= max;
  if (!in_range) {
    if (max == std::numeric_limits<long long>::max()) expected(key, value, "an integer >= " + std::to_string(min));
    expected(key, value, "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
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

json Reader::parse_file() const {
  // Depth, number range and UTF-8 limits (core/json_io.h); malformed JSON names the file.
  return parse_json_text(read_file(file_, ""), file_);
}

void check_path(const Reader& in, const std::string& key, const std::string& path, const PathValidator& validate) {
  if (path.empty()) in.fail(key, "empty parameter path");
  if (!validate) return;
  try {
    validate(path);
  } catch (const InputError& e) {
    in.fail(key, e.what());
  }
}

void check_scalar(const Reader& in, const std::string& key, const json& v) {
  if (!(v.is_number() && std::isfinite(v.get<double>())) && !v.is_string() && !v.is_boolean())
    in.expected(key, v, "a finite number, a string or a bool");
}

void PathOwners::claim(const std::string& path, const std::string& key) {
  const auto [it, fresh] = owners_.emplace(path, key);
  if (!fresh)
    in_.fail(key, "path '" + path + "' is already set by key '" + it->second + "'; a path takes one value per run");
}

Base read_base(const Reader& in, const json& spec, const PathValidator& validate, PathOwners& owners) {
  Base b;
  if (spec.contains("base")) {
    const json& base = in.object(spec["base"], "base");
    in.only_keys(base, "base", {"design", "set"});
    if (base.contains("design")) {
      const std::string written = in.string(base["design"], "base.design");
      if (written.empty()) in.expected("base.design", base["design"], "a design file path");
      b.design = in.resolve(written);
      b.design_bytes = in.read_file(b.design, "base.design");
      b.canonical["design"] = written;
    }
    if (base.contains("set")) {
      const json& set = in.object(base["set"], "base.set");
      for (const auto& [path, value] : set.items()) {  // json objects iterate in sorted order
        const std::string key = child("base.set", path);
        check_path(in, key, path, validate);
        check_scalar(in, key, value);
        owners.claim(path, key);
        b.set[path] = value;
      }
      b.canonical["set"] = set;
    }
  }
  if (spec.contains("simulation")) {
    const json& sim = in.object(spec["simulation"], "simulation");
    for (const auto& [name, value] : sim.items()) {
      const std::string key = child("simulation", name);
      check_path(in, key, "simulation." + name, validate);
      check_scalar(in, key, value);
      if ((name == "duration" || name == "dt") && !(value.is_number() && value.get<double>() > 0))
        in.expected(key, value, "a number > 0 [s]");
      owners.claim("simulation." + name, key);
      b.simulation[name] = value;
    }
  }
  return b;
}

std::vector<Coupling> read_couple(const Reader& in, const json& couple, const std::string& key,
                                  const PathValidator& validate) {
  in.object(couple, key);
  std::vector<Coupling> out;
  for (const auto& [path, rule] : couple.items()) {  // sorted by path
    const std::string k = child(key, path);
    check_path(in, k, path, validate);
    in.object(rule, k);
    in.only_keys(rule, k, {"scale"});
    in.require(rule, k, "scale");
    out.push_back({path, in.number(rule["scale"], child(k, "scale"))});
  }
  return out;
}

}  // namespace sprawl::doe::spec
