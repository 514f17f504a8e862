#include "core/scenario_io.h"

#include "core/json_io.h"
#include "core/metrics.h"
#include "core/stability_limits.h"
#include "core/trajectory.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace sprawl {
namespace {

std::string join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

std::string describe(const Range& r, const std::string& unit) {
  std::ostringstream os;
  const bool has_lo = r.lo > -1e299, has_hi = r.hi < 1e299;
  os << "a finite number";
  if (has_lo && !has_hi) os << (r.lo_open ? " > " : " >= ") << r.lo;
  if (!has_lo && has_hi) os << (r.hi_open ? " < " : " <= ") << r.hi;
  if (has_lo && has_hi) os << " in " << (r.lo_open ? "(" : "[") << r.lo << ", " << r.hi << (r.hi_open ? ")" : "]");
  if (!unit.empty() && unit != "-") os << " [" << unit << "]";
  return os.str();
}

bool in_range(double x, const Range& r) {
  if (!std::isfinite(x)) return false;
  if (r.lo_open ? !(x > r.lo) : !(x >= r.lo)) return false;
  if (r.hi_open ? !(x < r.hi) : !(x <= r.hi)) return false;
  return true;
}

// Reads JSON into the structs; every key must be known, every value valid.
class Reader {
 public:
  Reader(const Json& j, std::string source, std::string prefix)
      : j_(j), source_(std::move(source)), prefix_(std::move(prefix)) {
    if (!j_.is_object())
      throw InputError(source_, prefix_.empty() ? "(top level)" : prefix_,
                       "got " + excerpt(j_) + ", expected a JSON object");
  }
  ~Reader() = default;

  void num(const char* key, double& x, const char* unit, Range r) {
    const Json* v = find(key);
    if (!v) return;
    if (!v->is_number()) fail(key, *v, describe(r, unit));
    const double d = v->get<double>();
    if (!in_range(d, r)) fail(key, *v, describe(r, unit));
    x = d;
  }
  void integer(const char* key, int& x, const char* unit, Range r) {
    const Json* v = find(key);
    if (!v) return;
    if (!v->is_number_integer() && !(v->is_number() && std::floor(v->get<double>()) == v->get<double>()))
      fail(key, *v, "an integer, " + describe(r, unit));
    const double d = v->get<double>();
    if (!in_range(d, r)) fail(key, *v, "an integer, " + describe(r, unit));
    x = static_cast<int>(d);
  }
  void flag(const char* key, bool& x) {
    const Json* v = find(key);
    if (!v) return;
    if (!v->is_boolean()) fail(key, *v, "true or false");
    x = v->get<bool>();
  }
  void choice(const char* key, std::string& x, std::initializer_list<const char*> options) {
    const Json* v = find(key);
    if (!v) return;
    std::string expected = "one of";
    for (const char* o : options) expected += std::string(" \"") + o + "\"";
    if (!v->is_string()) fail(key, *v, expected);
    const std::string s = v->get<std::string>();
    if (std::none_of(options.begin(), options.end(), [&](const char* o) { return s == o; })) fail(key, *v, expected);
    x = s;
  }
  template <class T>
  void obj(const char* key, T& sub) {
    const Json* v = find(key);
    if (!v) return;
    Reader r(*v, source_, join(prefix_, key));
    visit(r, sub);
    r.finish();
  }
  // Unknown keys: everything in the object that no visit asked for.
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (std::find(seen_.begin(), seen_.end(), it.key()) == seen_.end()) {
        const std::string path = join(prefix_, it.key());
        throw InputError(source_, excerpt_text(path, kMaxKeyShown), "unknown key" + suggestion(path));
      }
    }
  }
  static std::string suggestion(const std::string& path);

 private:
  const Json* find(const char* key) {
    seen_.emplace_back(key);
    auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  [[noreturn]] void fail(const char* key, const Json& v, const std::string& expected) const {
    throw InputError(source_, join(prefix_, key), "got " + excerpt(v) + ", expected " + expected);
  }
  const Json& j_;
  std::string source_, prefix_;
  std::vector<std::string> seen_;
};

class Writer {
 public:
  explicit Writer(Json& j) : j_(j) {}
  void num(const char* key, double& x, const char*, Range) { j_[key] = x; }
  void integer(const char* key, int& x, const char*, Range) { j_[key] = x; }
  void flag(const char* key, bool& x) { j_[key] = x; }
  void choice(const char* key, std::string& x, std::initializer_list<const char*>) { j_[key] = x; }
  template <class T>
  void obj(const char* key, T& sub) {
    Json child = Json::object();
    Writer w(child);
    visit(w, sub);
    j_[key] = std::move(child);
  }

 private:
  Json& j_;
};

class Lister {
 public:
  Lister(std::vector<ParamInfo>& out, std::string prefix) : out_(out), prefix_(std::move(prefix)) {}
  void num(const char* key, double&, const char* unit, Range r) {
    out_.push_back({join(prefix_, key), unit, "number", r, {}});
  }
  void integer(const char* key, int&, const char* unit, Range r) {
    out_.push_back({join(prefix_, key), unit, "integer", r, {}});
  }
  void flag(const char* key, bool&) { out_.push_back({join(prefix_, key), "", "bool", {}, {}}); }
  void choice(const char* key, std::string&, std::initializer_list<const char*> options) {
    out_.push_back({join(prefix_, key), "", "choice", {}, std::vector<std::string>(options.begin(), options.end())});
  }
  template <class T>
  void obj(const char* key, T& sub) {
    Lister l(out_, join(prefix_, key));
    visit(l, sub);
  }

 private:
  std::vector<ParamInfo>& out_;
  std::string prefix_;
};

std::string last_segment(const std::string& p) {
  const auto dot = p.rfind('.');
  return dot == std::string::npos ? p : p.substr(dot + 1);
}

// The nearest valid paths: by edit distance on the whole path, ties broken by the last segment.
std::vector<std::string> nearest_paths(const std::string& path, std::size_t count) {
  std::vector<std::pair<std::size_t, std::string>> scored;
  for (const ParamInfo& p : parameter_list()) {
    std::size_t d = edit_distance(path, p.path);
    d = std::min(d, edit_distance(last_segment(path), last_segment(p.path)) + 2);
    scored.emplace_back(d, p.path);
  }
  std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (std::size_t i = 0; i < std::min(count, scored.size()); ++i) out.push_back(scored[i].second);
  return out;
}

std::string Reader::suggestion(const std::string& path) {
  const auto near = nearest_paths(path, 3);
  if (near.empty()) return "";
  std::string s = "; nearest valid keys:";
  for (const auto& n : near) s += " " + n;
  return s;
}

// Sets `value` at dotted `path` inside `j` (the path is known to exist).
void set_at(Json& j, const std::string& path, const Json& value) {
  Json* node = &j;
  std::size_t start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (dot == std::string::npos) {
      (*node)[key] = value;
      return;
    }
    node = &(*node)[key];
    start = dot + 1;
  }
}

}  // namespace

Scenario scenario_from_json(const Json& j, const std::string& source, const Scenario& base) {
  Scenario s = base;
  Reader r(j, source, "");
  visit(r, s);
  r.finish();
  validate_scenario(s, source);
  return s;
}

Json scenario_to_json(const Scenario& s) {
  Json j = Json::object();
  Scenario copy = s;
  Writer w(j);
  visit(w, copy);
  return j;
}

double scenario_number(const Scenario& s, const std::string& path) {
  const Json j = scenario_to_json(s);
  const Json* at = &j;
  std::size_t from = 0;
  while (true) {
    const std::size_t dot = path.find('.', from);
    const std::string key = path.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    if (!at->is_object() || !at->contains(key)) return std::nan("");
    at = &(*at)[key];
    if (dot == std::string::npos) break;
    from = dot + 1;
  }
  return at->is_number() ? at->get<double>() : std::nan("");
}

Scenario load_scenario(const std::string& path) {
  return scenario_from_json(load_json_file(path, "design file"), path);
}

void save_scenario(const Scenario& s, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError(path, "", "cannot write the design file");
  out << scenario_to_json(s).dump(2) << "\n";
}

const std::vector<ParamInfo>& parameter_list() {
  static const std::vector<ParamInfo> list = [] {
    std::vector<ParamInfo> out;
    Scenario s;
    Lister l(out, "");
    visit(l, s);
    return out;
  }();
  return list;
}

const ParamInfo* find_parameter(const std::string& path) {
  for (const ParamInfo& p : parameter_list())
    if (p.path == path) return &p;
  return nullptr;
}

void check_parameter_path(const std::string& path, const std::string& source) {
  if (find_parameter(path)) return;
  throw InputError(source, excerpt_text(path, kMaxKeyShown), "unknown parameter path" + Reader::suggestion(path));
}

Json parse_set_value(const std::string& text, const std::string& key) {
  std::size_t bad = 0;
  if (!valid_utf8(text, &bad))
    throw InputError("--set", key,
                     "got \"" + excerpt_text(text) + "\", expected valid UTF-8 (invalid byte at offset " +
                         std::to_string(bad) + ")");
  Json v;
  try {
    v = Json::parse(text);
  } catch (const nlohmann::json::parse_error&) {
    return Json(text);  // a bare word: a string
  } catch (const nlohmann::json::exception&) {
    // number overflow and the like: parse_json_text gives the message.
  }
  return parse_json_text(text, "--set", key);  // depth, number range: as in any file
}

std::pair<std::string, Json> parse_set_argument(const std::string& arg) {
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set", excerpt_text(arg, kMaxKeyShown), "expected PATH=VALUE, e.g. hip.stiffness=0.094");
  const std::string path = arg.substr(0, eq);
  if (!valid_utf8(path))
    throw InputError("--set", excerpt_text(path, kMaxKeyShown), "expected a parameter path in valid UTF-8");
  return {path, parse_set_value(arg.substr(eq + 1), path)};
}

Scenario apply_overrides(const Scenario& s, const std::vector<std::pair<std::string, Json>>& sets,
                         const std::string& source) {
  if (sets.empty()) return s;
  Json j = scenario_to_json(s);
  for (const auto& [path, value] : sets) {
    check_parameter_path(path, source);
    set_at(j, path, value);
  }
  return scenario_from_json(j, source);
}

void check_run_size(const Scenario& s, const std::string& source) {
  const Simulation& sim = s.simulation;
  const double steps = sim.duration / sim.dt;
  if (!(steps <= kMaxRunSteps)) {
    std::ostringstream m;
    m << "got " << sim.duration << " s at simulation.dt = " << sim.dt << " s: " << steps << " steps, expected at most "
      << kMaxRunSteps << " (docs/input_limits.md)";
    throw InputError(source, "simulation.duration", m.str());
  }
  const double samples = sim.duration * std::min(sim.record_rate, 1.0 / sim.dt) + 2.0;
  const double strobes = sim.duration / s.gait.stride_period + 2.0;
  const double bytes = (samples + strobes) * static_cast<double>(sizeof(Sample));
  if (!(bytes <= kMaxRecordBytes)) {
    const bool by_strobe = strobes > samples;
    std::ostringstream m;
    m << "the recording would need " << bytes / (1024.0 * 1024 * 1024) << " GiB (" << samples
      << " samples at simulation.record_rate, " << strobes
      << " stride samples at gait.stride_period = " << s.gait.stride_period << " s), expected at most "
      << kMaxRecordBytes / (1024.0 * 1024 * 1024) << " GiB (docs/input_limits.md)";
    throw InputError(source, by_strobe ? "gait.stride_period" : "simulation.duration", m.str());
  }
}

namespace {

std::string mm(double x) {
  std::ostringstream os;
  os << x * 1000.0 << " mm";
  return os.str();
}

// Per-pair geometry (hips.<pair>_z_offset, legs.<pair>.*; data/parameters.md). Each check names
// the pair's key when its offset is what broke it, so a design without offsets meets only the
// checks it met before. A pair's leg must hold its retracted piston (at least the stroke, which
// the rod slides in) and the foot, and reach beyond the leg's COM; its splay stays within the
// common splay's range; its hip stays inside the body box's height (or between the box and the
// hip plane, where a design puts hips.z outside the box).
void validate_pair_geometry(const Scenario& s, const std::string& source) {
  static const char* kPair[3] = {"front", "middle", "rear"};
  const Legs& l = s.legs;
  const double min_length = s.piston.stroke + s.contact.foot_radius;
  for (int pair = 0; pair < 3; ++pair) {
    const LegPair& o = leg_pair_offsets(l, pair);
    const std::string leg_key = std::string("legs.") + kPair[pair] + ".length_offset";
    const double L = pair_leg_length(l, pair);
    if (o.length_offset != 0.0 && !(L >= min_length))
      throw InputError(source, leg_key,
                       "got " + mm(o.length_offset) + ": the " + kPair[pair] + " legs would be " + mm(L) +
                           " long, expected at least piston.stroke + contact.foot_radius = " + mm(min_length) +
                           " (the retracted piston holds its stroke, plus the foot)");
    if (o.length_offset != 0.0 && l.com_distance > L)
      throw InputError(source, leg_key,
                       "got " + mm(o.length_offset) + ": the " + kPair[pair] + " legs would be " + mm(L) +
                           " long, expected at least legs.com_distance = " + mm(l.com_distance));
    const double splay = pair_splay_deg(l, pair);
    if (!(splay >= -80.0 && splay <= 80.0)) {
      std::ostringstream m;
      m << "got " << o.splay_offset_deg << " deg: the " << kPair[pair] << " legs' splay would be " << splay
        << " deg, expected legs.splay_deg + offset in [-80, 80] deg";
      throw InputError(source, std::string("legs.") + kPair[pair] + ".splay_offset_deg", m.str());
    }
    const double dz = pair == 0 ? s.hips.front_z_offset : (pair == 1 ? s.hips.middle_z_offset : s.hips.rear_z_offset);
    const double z = pair_hip_z(s.hips, pair);
    const double lo = std::min(s.body.box_z - 0.5 * s.body.height, s.hips.z);
    const double hi = std::max(s.body.box_z + 0.5 * s.body.height, s.hips.z);
    if (dz != 0.0 && !(z >= lo && z <= hi))
      throw InputError(source, std::string("hips.") + kPair[pair] + "_z_offset",
                       "got " + mm(dz) + ": the " + kPair[pair] + " hips would sit at z = " + mm(z) +
                           ", expected inside the body box's height [" + mm(lo) + ", " + mm(hi) +
                           "] (body.box_z -+ body.height/2, and the hip plane hips.z)");
  }
}

}  // namespace

void validate_scenario(const Scenario& s, const std::string& source) {
  const auto& f = s.contact.friction;
  if (f.mu_d > f.mu_s)
    throw InputError(source, "contact.friction.mu_d",
                     "got " + std::to_string(f.mu_d) + ", expected at most mu_s = " + std::to_string(f.mu_s));
  if (f.v_t <= f.v_s)
    throw InputError(source, "contact.friction.v_t",
                     "got " + std::to_string(f.v_t) + ", expected more than v_s = " + std::to_string(f.v_s));
  if (s.environment.ground.step_height != 0.0 && s.environment.ground.incline_deg != 0.0)
    throw InputError(source, "environment.ground.step_height",
                     "a step needs flat ground: set environment.ground.incline_deg to 0");
  if (s.environment.ground.step_height != 0.0 && s.environment.ground.step_x < 0.15)
    throw InputError(source, "environment.ground.step_x",
                     "got " + std::to_string(s.environment.ground.step_x) +
                         ", expected at least 0.15 m: the step must lie ahead of the robot's start at x = 0");
  const Legs& l = s.legs;
  const double point_inertia = l.mass * l.com_distance * l.com_distance + s.piston.moving_mass * l.length * l.length;
  if (l.inertia <= point_inertia)
    throw InputError(source, "legs.inertia",
                     "got " + std::to_string(l.inertia) + ", expected more than the point-mass inertia " +
                         std::to_string(point_inertia) +
                         " kg*m^2 of legs.mass at legs.com_distance plus piston.moving_mass at legs.length");
  if (l.com_distance > l.length) throw InputError(source, "legs.com_distance", "expected at most legs.length");
  validate_pair_geometry(s, source);
  check_run_size(s, source);
  const Simulation& sim = s.simulation;
  const double needed = sim.transient + 2.0 * s.gait.stride_period;
  if (sim.duration < needed)
    throw InputError(source, "simulation.duration",
                     "got " + std::to_string(sim.duration) + ", expected at least transient + 2 strides = " +
                         std::to_string(needed) + " s so that strides can be analysed");
  if (sim.integrator == "cvode_bdf") {
    if (s.contact.friction.law == "stick_slip")
      throw InputError(source, "contact.friction.law",
                       "the stick-slip law's anchor state is not integrated by simulation.integrator = cvode_bdf: "
                       "use \"regularized\" friction or another integrator");
    if (sim.stability)
      throw InputError(source, "simulation.stability",
                       "the stroboscopic map and the disturbance trials step at a fixed dt; simulation.integrator = "
                       "cvode_bdf does not provide them: set simulation.stability to false or use another integrator");
  }
  const std::vector<StepLimit> limits = step_limits(s);
  const StepLimit limit = limits.empty() ? StepLimit{"", "", HUGE_VAL} : limits.front();
  if (sim.dt >= limit.h_max)
    throw InputError(source, "simulation.dt",
                     "got " + std::to_string(sim.dt) + " s, expected below the explicit stability limit " +
                         std::to_string(limit.h_max) + " s of the " + limit.mode + " (set by " + limit.parameter +
                         "): reduce simulation.dt");
  if (sim.phase_bins > 0 && sim.phase_bins < kMinPhaseBins)
    throw InputError(source, "simulation.phase_bins",
                     "got " + std::to_string(sim.phase_bins) + ", expected 0 (no traces) or " +
                         std::to_string(kMinPhaseBins) + " to " + std::to_string(kMaxPhaseBins) + " bins per stride");
  if (1.0 / sim.record_rate < sim.dt)
    throw InputError(source, "simulation.record_rate",
                     "expected at most 1/dt = " + std::to_string(1.0 / sim.dt) + " Hz");
}

// Keys longer than this are compared by their first kMaxKeyCompared characters only (the
// distance is quadratic) and shown cut to kMaxKeyShown (docs/input_limits.md).
constexpr std::size_t kMaxKeyCompared = 128;

std::size_t edit_distance(const std::string& a_in, const std::string& b) {
  const std::string a = a_in.substr(0, kMaxKeyCompared);
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace sprawl
