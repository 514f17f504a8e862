#include "report/view.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <Eigen/Core>

#include "report/web_templates.h"  // generated from report/web/*.html (report/CMakeLists.txt)
#include "core/error.h"
#include "core/robot_model.h"
#include "core/scenario_io.h"

#ifndef SPRAWL_THREE_JS_DEFAULT
#define SPRAWL_THREE_JS_DEFAULT "/usr/share/javascript/three/three.min.js"
#endif

namespace sprawl::view {
namespace {

constexpr double kDeg = M_PI / 180.0;
const char* kLegNames[kLegs] = {"L1", "R1", "L2", "R2", "L3", "R3"};

// Rounds to `step` (a power of ten) so the JSON prints short; non-finite values become null.
nlohmann::ordered_json rounded(double v, double step) {
  if (!std::isfinite(v)) return nullptr;
  const double r = std::round(v / step) * step;
  return r == 0.0 ? 0.0 : r;  // no "-0.0"
}

nlohmann::ordered_json vec(const Eigen::Vector3d& v, double step = 1e-6) {
  return {rounded(v.x(), step), rounded(v.y(), step), rounded(v.z(), step)};
}

// Fills the template's placeholders, each found in the template itself (never in the inserted
// text, so a file name or the library that happens to contain a placeholder changes nothing).
std::string fill(const std::string& tpl, const std::vector<std::pair<std::string, std::string>>& values) {
  std::vector<std::pair<std::size_t, std::size_t>> at;  // (position in tpl, index in values)
  for (std::size_t k = 0; k < values.size(); ++k) {
    const std::size_t pos = tpl.find(values[k].first);
    if (pos == std::string::npos) throw std::logic_error("page template lacks " + values[k].first);
    at.emplace_back(pos, k);
  }
  std::sort(at.begin(), at.end());
  std::string out;
  std::size_t from = 0;
  for (const auto& [pos, k] : at) {
    out.append(tpl, from, pos - from);
    out += values[k].second;
    from = pos + values[k].first.size();
  }
  out.append(tpl, from, std::string::npos);
  return out;
}

std::string summary_string(const nlohmann::json& summary, const char* key) {
  if (summary.is_object() && summary.contains(key) && summary[key].is_string()) return summary[key].get<std::string>();
  return "";
}

}  // namespace

std::string script_safe(const std::string& text) {
  // Only what ends a <script> element early: "</script" (any case) and "<!--".
  std::string out;
  out.reserve(text.size() + 16);
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 8 <= text.size() && text[i + 1] == '/') {
      std::string tag = text.substr(i + 2, 6);
      std::transform(tag.begin(), tag.end(), tag.begin(), [](unsigned char c) { return std::tolower(c); });
      if (tag == "script") {
        out += "<\\/";
        ++i;
        continue;
      }
    }
    if (text.compare(i, 4, "<!--") == 0) {
      out += "\\u003c";
      continue;
    }
    out += text[i];
  }
  return out;
}

nlohmann::ordered_json run_page_data(const RunPage& p) {
  const Scenario& s = p.design;
  const RobotModel model = compile_model(s);
  const auto& samples = p.trajectory.samples;
  const int rows = static_cast<int>(samples.size());
  const int stride = std::max(1, (rows + kMaxFrames - 1) / kMaxFrames);
  std::vector<int> keep;
  for (int i = 0; i < rows; i += stride) keep.push_back(i);
  if (rows > 0 && keep.back() != rows - 1) keep.push_back(rows - 1);

  const double incline = s.environment.ground.incline_deg * kDeg;
  const Eigen::Vector3d normal(-std::sin(incline), 0.0, std::cos(incline));

  // ---- meta: the run's status and the moment it failed --------------------------------------
  nlohmann::ordered_json meta;
  const double t_end = rows > 0 ? samples.back().t : 0.0;
  const double record_dt = s.simulation.record_rate > 0 ? 1.0 / s.simulation.record_rate : 0.0;
  const bool ended_early = rows == 0 || t_end < s.simulation.duration - 1.5 * record_dt;
  std::string status = summary_string(p.summary, "status");
  if (status.empty()) status = ended_early ? "ended early" : "no summary";
  meta["frames"] = keep.size();
  meta["rows"] = rows;
  meta["stride"] = stride;
  meta["t_end"] = t_end;
  meta["duration"] = s.simulation.duration;
  meta["ended_early"] = ended_early;
  meta["status"] = status;
  meta["failure_reason"] = summary_string(p.summary, "failure_reason");
  meta["failed"] = ended_early || (status != "ok" && status != "no summary");
  meta["failed_at"] = ended_early ? nlohmann::ordered_json(t_end) : nlohmann::ordered_json(nullptr);
  meta["trajectory_source"] = p.trajectory_source;
  meta["design_source"] = p.design_source;
  meta["incline_deg"] = s.environment.ground.incline_deg;
  meta["step_x"] = s.environment.ground.step_x;
  meta["step_height"] = s.environment.ground.step_height;
  meta["stride_period"] = s.gait.stride_period;
  meta["duty"] = s.gait.duty;
  meta["weight"] = model.total_mass * s.environment.gravity;
  meta["leg_names"] = kLegNames;

  // ---- geometry: as compiled for the physics (core/robot_model.h, physics_bullet/robot_sim.cpp)
  nlohmann::ordered_json g;
  g["body"] = {{"length", s.body.length},
               {"width", s.body.width},
               {"height", s.body.height},
               {"box_x", s.body.box_x},
               {"box_z", s.body.box_z}};
  g["battery"] = {{"mass", s.battery.mass},     {"x", s.body.com_x + s.battery.x}, {"z", s.battery.z},
                  {"length", s.battery.length}, {"width", s.battery.width},        {"height", s.battery.height}};
  g["base_com"] = vec(model.base_com);
  g["legs"] = nlohmann::ordered_json::array();
  for (int i = 0; i < kLegs; ++i) {
    const LegModel& leg = model.legs[i];
    g["legs"].push_back({{"name", kLegNames[i]},
                         {"hip", vec(leg.hip)},
                         {"dir", vec(leg.dir)},
                         {"axis", vec(leg.axis)},
                         {"tripod", leg.tripod},
                         {"length", leg.length}});
  }
  g["leg_length"] = s.legs.length;
  g["stroke"] = s.piston.stroke;
  g["bore"] = s.piston.bore;
  g["foot_radius"] = s.contact.foot_radius;
  g["corner_radius"] = s.contact.corner_radius;
  g["corners"] = nlohmann::ordered_json::array();
  for (const Eigen::Vector3d& c : model.corners) g["corners"].push_back(vec(c));
  g["ground_normal"] = vec(normal);

  // ---- frames: flat arrays, rounded (docs/viewer.md, "Data") -------------------------------
  using J = nlohmann::ordered_json;
  J t = J::array(), pos = J::array(), quat = J::array(), speed = J::array(), height = J::array(), pitch = J::array(),
    hip_q = J::array(), piston_x = J::array(), valve = J::array(), fn = J::array(), ff = J::array(), cp = J::array(),
    depth = J::array();
  for (const int i : keep) {
    const Sample& m = samples[i];
    t.push_back(rounded(m.t, 1e-6));
    for (int a = 0; a < 3; ++a) pos.push_back(rounded(m.pos[a], 1e-5));
    for (int a = 0; a < 4; ++a) quat.push_back(rounded(m.quat[a], 1e-5));
    speed.push_back(rounded(m.vel[0] * std::cos(m.yaw) + m.vel[1] * std::sin(m.yaw), 1e-4));
    height.push_back(rounded(normal.dot(Eigen::Vector3d(m.pos[0], m.pos[1], m.pos[2])), 1e-6));
    pitch.push_back(rounded(m.pitch / kDeg, 1e-3));
    for (int l = 0; l < kLegs; ++l) {
      hip_q.push_back(rounded(m.hip_q[l], 1e-5));
      piston_x.push_back(rounded(m.piston_x[l], 1e-6));
      valve.push_back(m.valve[l]);
    }
    for (int k = 0; k < kSpheres; ++k) {
      const Eigen::Vector3d F(m.contact_force[k][0], m.contact_force[k][1], m.contact_force[k][2]);
      const bool touching = m.penetration[k] > 0.0 || F.squaredNorm() > 0.0;
      const double n = touching ? F.dot(normal) : 0.0;
      const Eigen::Vector3d f = touching ? Eigen::Vector3d(F - n * normal) : Eigen::Vector3d::Zero();
      fn.push_back(rounded(n, 1e-3));
      depth.push_back(touching ? rounded(m.penetration[k], 1e-6) : J(0.0));
      for (int a = 0; a < 3; ++a) ff.push_back(rounded(f[a], 1e-3));
      for (int a = 0; a < 3; ++a) cp.push_back(touching ? rounded(m.contact_point[k][a], 1e-5) : J(0.0));
    }
  }
  J frames;
  frames["t"] = std::move(t);
  frames["pos"] = std::move(pos);
  frames["quat"] = std::move(quat);
  frames["speed"] = std::move(speed);
  frames["height"] = std::move(height);
  frames["pitch_deg"] = std::move(pitch);
  frames["hip_q"] = std::move(hip_q);
  frames["piston_x"] = std::move(piston_x);
  frames["valve"] = std::move(valve);
  frames["fn"] = std::move(fn);
  frames["ff"] = std::move(ff);
  frames["cp"] = std::move(cp);
  frames["depth"] = std::move(depth);

  J summary = J::object();
  if (p.summary.is_object())
    for (auto it = p.summary.begin(); it != p.summary.end(); ++it)
      if (it.key() != "scenario") summary[it.key()] = *it;

  J data;
  data["meta"] = std::move(meta);
  data["geometry"] = std::move(g);
  data["summary"] = std::move(summary);
  data["frames"] = std::move(frames);
  return data;
}

std::string build_run_page(const RunPage& p) {
  return fill(kViewerHtml, {{"/*@SPRAWL_THREE_JS@*/", script_safe(p.three_js)},
                            {"/*@SPRAWL_DATA@*/", script_safe(run_page_data(p).dump())}});
}

std::string build_study_page(const nlohmann::json& results, const std::vector<std::string>& links,
                             const std::string& title) {
  nlohmann::ordered_json data;
  data["title"] = title;
  data["columns"] = results.contains("columns") ? results["columns"] : nlohmann::json::array();
  data["rows"] = results.contains("rows") ? results["rows"] : nlohmann::json::array();
  data["links"] = links;
  if (results.contains("study") && results["study"].is_object() && results["study"].contains("hash"))
    data["hash"] = results["study"]["hash"];
  return fill(kStudyHtml, {{"/*@SPRAWL_DATA@*/", script_safe(data.dump())}});
}

std::string three_js_path() {
  if (const char* env = std::getenv("SPRAWL_THREE_JS"); env && *env) return env;
  return SPRAWL_THREE_JS_DEFAULT;
}

std::string load_three_js() {
  const std::string path = three_js_path();
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path, "",
                     "cannot read three.js (install Debian's libjs-three, or point SPRAWL_THREE_JS at "
                     "three.min.js)");
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  if (text.find("THREE") == std::string::npos && text.find("REVISION") == std::string::npos)
    throw InputError(path, "", "does not look like three.js (no THREE or REVISION in it)");
  return text;
}

}  // namespace sprawl::view
