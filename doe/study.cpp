#include "doe/study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "core/error.h"
#include "core/metrics.h"  // metric_unit: the one list of metric units
#include "core/json_io.h"
#include "doe/seed.h"
#include "doe/spec_reader.h"
#include "doe/study_design.h"

namespace sprawl::doe {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using spec::check_path;
using spec::check_scalar;
using spec::child;
using spec::item;
using spec::PathOwners;

// Columns every results table has besides factors and responses (doe/results.h).
const char* const kReservedNames[] = {"run_index", "replicate", "seed", "status", "failure_reason", "wall_time_s"};

// The double nearest to v's 15-significant-digit decimal: removes the last-bit noise of
// interpolation, so [-0.6, 0.6] in 4 levels gives -0.2 and not -0.20000000000000004 in every
// table. The change is below 1e-15 relative.
double tidy(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.15g", v);
  return std::strtod(text, nullptr);
}

// t = 0 -> lo and t = 1 -> hi exactly; geometric spacing on a log scale.
double interpolate(double lo, double hi, double t, bool log_scale) {
  if (t == 0) return lo;
  if (t == 1) return hi;
  if (log_scale) return tidy(std::exp(std::log(lo) * (1 - t) + std::log(hi) * t));
  return tidy(lo * (1 - t) + hi * t);
}

void read_levels(const spec::Reader& in, const json& levels, const std::string& key, Factor& f) {
  in.array(levels, key);
  if (levels.size() < 2) in.expected(key, levels, "at least 2 levels (a factor with one value belongs in base.set)");
  for (std::size_t i = 0; i < levels.size(); ++i) {
    check_scalar(in, item(key, i), levels[i]);
    if (levels[i].is_number() != levels[0].is_number())
      in.expected(item(key, i), levels[i], "levels that are all numbers or all strings/bools");
    for (std::size_t k = 0; k < i; ++k)
      if (levels[k] == levels[i])
        in.expected(item(key, i), levels[i], "distinct levels (it repeats level " + std::to_string(k) + ")");
    f.levels.push_back(levels[i]);
  }
}

void read_range(const spec::Reader& in, const json& spec, const std::string& key, Factor& f) {
  const json& range = in.array(spec["range"], child(key, "range"));
  if (range.size() != 2) in.expected(child(key, "range"), range, "[lo, hi]");
  const double lo = in.number(range[0], child(key, "range[0]"));
  const double hi = in.number(range[1], child(key, "range[1]"));
  if (!(lo < hi)) in.expected(child(key, "range"), range, "[lo, hi] with lo < hi");
  in.require(spec, key, "count");
  const long long count = in.integer(spec["count"], child(key, "count"), 2);
  if (static_cast<std::size_t>(count) > kMaxRuns)
    in.expected(child(key, "count"), spec["count"], "at most " + std::to_string(kMaxRuns));
  const std::string scale = spec.contains("scale") ? in.string(spec["scale"], child(key, "scale")) : "linear";
  if (scale != "linear" && scale != "log") in.expected(child(key, "scale"), spec["scale"], "\"linear\" or \"log\"");
  f.log_scale = scale == "log";
  if (f.log_scale && !(lo > 0)) in.expected(child(key, "range"), range, "positive bounds for a log scale");
  for (long long i = 0; i < count; ++i)
    f.levels.push_back(interpolate(lo, hi, static_cast<double>(i) / static_cast<double>(count - 1), f.log_scale));
}

Factor read_factor(const spec::Reader& in, const json& spec, const std::string& key, const PathValidator& validate,
                   json& canonical) {
  in.object(spec, key);
  in.only_keys(spec, key, {"path", "unit", "levels", "range", "count", "scale", "type", "couple"});
  in.require(spec, key, "path");
  in.require(spec, key, "unit");
  Factor f;
  f.path = in.string(spec["path"], child(key, "path"));
  check_path(in, child(key, "path"), f.path, validate);
  f.unit = in.string(spec["unit"], child(key, "unit"));
  canonical = {{"path", f.path}, {"unit", f.unit}};
  if (spec.contains("levels") == spec.contains("range"))
    in.fail(key, "give either \"levels\": [...] or \"range\": [lo, hi] with \"count\", not both or neither");
  if (spec.contains("levels")) {
    for (const char* k : {"count", "scale"})
      if (spec.contains(k)) in.fail(child(key, k), "applies only to a \"range\"");
    read_levels(in, spec["levels"], child(key, "levels"), f);
    canonical["levels"] = f.levels;
  } else {
    read_range(in, spec, key, f);
    canonical["range"] = spec["range"];
    canonical["count"] = f.levels.size();
    canonical["scale"] = f.log_scale ? "log" : "linear";
  }
  const std::string type =
      spec.contains("type") ? in.string(spec["type"], child(key, "type")) : (f.numeric() ? "continuous" : "discrete");
  if (type != "continuous" && type != "discrete")
    in.expected(child(key, "type"), spec["type"], "\"continuous\" or \"discrete\"");
  if (type == "continuous" && !f.numeric())
    in.expected(child(key, "type"), spec["type"], "\"discrete\" for non-numeric levels");
  f.continuous = type == "continuous";
  canonical["type"] = type;
  if (f.numeric()) {
    const auto [lo, hi] = std::minmax_element(f.levels.begin(), f.levels.end(), [](const json& a, const json& b) {
      return a.get<double>() < b.get<double>();
    });
    f.lo = lo->get<double>();
    f.hi = hi->get<double>();
  }
  if (spec.contains("couple")) {
    if (!f.numeric())
      in.fail(child(key, "couple"), "factor '" + f.path + "' has non-numeric levels; a coupled path needs numbers");
    f.couple = spec::read_couple(in, spec["couple"], child(key, "couple"), validate);
    canonical["couple"] = spec["couple"];
  }
  return f;
}

void read_factors(const spec::Reader& in, const json& spec, const PathValidator& validate, Study& s, PathOwners& owners,
                  json& canonical) {
  const json& list = in.array(spec["factors"], "factors");
  if (list.empty()) in.expected("factors", list, "at least one factor");
  canonical = json::array();
  for (std::size_t j = 0; j < list.size(); ++j) {
    const std::string key = item("factors", j);
    json c;
    Factor f = read_factor(in, list[j], key, validate, c);
    owners.claim(f.path, child(key, "path"));
    for (const auto& cp : f.couple) owners.claim(cp.path, child(child(key, "couple"), cp.path));
    s.factors.push_back(std::move(f));
    canonical.push_back(c);
  }
}

void read_responses(const spec::Reader& in, const json& spec, Study& s, json& canonical) {
  const json& list = in.array(spec["responses"], "responses");
  if (list.empty()) in.expected("responses", list, "at least one response name");
  std::map<std::string, std::string> taken;  // name -> what it names already
  for (const char* r : kReservedNames) taken[r] = "a column every table has";
  for (const auto& f : s.factors) taken[f.path] = "a factor";
  canonical = json::array();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string key = item("responses", i);
    Response r;
    if (list[i].is_object()) {
      in.only_keys(list[i], key, {"name", "unit"});
      in.require(list[i], key, "name");
      r.name = in.string(list[i]["name"], child(key, "name"));
      r.unit = list[i].contains("unit") ? in.string(list[i]["unit"], child(key, "unit")) : metric_unit(r.name);
    } else {
      r.name = in.string(list[i], key);
      r.unit = metric_unit(r.name);
    }
    if (r.name.empty()) in.expected(key, list[i], "a non-empty name");
    const auto [it, fresh] = taken.emplace(r.name, "a response");
    if (!fresh) in.expected(key, list[i], "a name that is not already " + it->second);
    s.responses.push_back(r);
    canonical.push_back({{"name", r.name}, {"unit", r.unit}});
  }
}

std::string file_stem(const std::string& file) { return std::filesystem::path(file).stem().string(); }

}  // namespace

nlohmann::json Factor::value_at(double t) const {
  const auto by_value = [](const json& a, const json& b) { return a.get<double>() < b.get<double>(); };
  if (t == 0) return *std::min_element(levels.begin(), levels.end(), by_value);
  if (t == 1) return *std::max_element(levels.begin(), levels.end(), by_value);
  return interpolate(lo, hi, t, log_scale);
}

Study parse_study(const json& spec, const std::string& file, const PathValidator& validate) {
  const spec::Reader in(file);
  in.object(spec, "");
  in.only_keys(spec, "",
               {"name", "description", "base", "factors", "design", "replicates", "seed", "responses", "simulation"});
  for (const char* k : {"factors", "design", "responses"}) in.require(spec, "", k);
  Study s;
  s.file = file;
  s.name = spec.contains("name") ? in.string(spec["name"], "name") : file_stem(file);
  json canonical = {{"name", s.name}};
  if (spec.contains("description")) canonical["description"] = in.string(spec["description"], "description");

  PathOwners owners(in);
  spec::Base base = spec::read_base(in, spec, validate, owners);
  s.base_design = base.design;
  s.base_set = std::move(base.set);
  s.simulation = std::move(base.simulation);
  canonical["base"] = base.canonical;
  canonical["simulation"] = s.simulation;
  read_factors(in, spec, validate, s, owners, canonical["factors"]);
  read_responses(in, spec, s, canonical["responses"]);
  s.replicates = spec.contains("replicates") ? static_cast<int>(in.integer(spec["replicates"], "replicates", 1)) : 1;
  s.seed = spec.contains("seed") ? in.unsigned_integer(spec["seed"], "seed") : 1;
  canonical["replicates"] = s.replicates;
  canonical["seed"] = s.seed;

  BuiltDesign d = build_design(in, spec["design"], s.factors, s.seed);
  s.points = std::move(d.points);
  if (s.runs() > kMaxRuns)
    in.fail("replicates", std::to_string(s.points.size()) + " points x " + std::to_string(s.replicates) +
                              " replicates is more than " + std::to_string(kMaxRuns) + " runs");
  s.design_summary = std::move(d.summary);
  s.design_summary["runs"] = s.runs();
  canonical["design"] = d.normalized;
  s.canonical = canonical;
  s.hash = study_hash(canonical, base.design_bytes, d.matrix_bytes);
  return s;
}

Study load_study(const std::string& file, const PathValidator& validate) {
  return parse_study(spec::Reader(file).parse_file(), file, validate);
}

std::string study_hash(const json& canonical, const std::string& base_design_bytes, const std::string& matrix_bytes) {
  json hashed = canonical;
  hashed.erase("name");
  hashed.erase("description");
  std::uint64_t h = kFnv1a64Basis;
  const auto feed = [&h](const std::string& bytes) { h = fnv1a64(bytes, h); };
  // Length prefixes keep the three parts from sliding into each other.
  for (const std::string& part : {hashed.dump(), base_design_bytes, matrix_bytes}) {
    feed(std::to_string(part.size()) + ":");
    feed(part);
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

RunRequest make_request(const Study& study, std::size_t run_index) {
  const std::size_t n = study.points.size();
  const std::vector<json>& point = study.points[run_index % n];
  RunRequest r;
  r.run_index = static_cast<int>(run_index);
  r.replicate = static_cast<int>(run_index / n);
  r.seed = run_seed(study.seed, run_index);
  r.set = study.base_set;
  for (const auto& [key, value] : study.simulation.items()) r.set["simulation." + key] = value;
  r.factors = ordered_json::object();
  for (std::size_t j = 0; j < study.factors.size(); ++j) {
    const Factor& f = study.factors[j];
    r.factors[f.path] = point[j];
    r.set[f.path] = point[j];
    for (const auto& c : f.couple) r.set[c.path] = c.scale * point[j].get<double>();
  }
  return r;
}

std::vector<RunRequest> expand(const Study& study) {
  std::vector<RunRequest> runs;
  runs.reserve(study.runs());
  for (std::size_t r = 0; r < study.runs(); ++r) runs.push_back(make_request(study, r));
  return runs;
}

}  // namespace sprawl::doe
