// Helpers shared by the physics tests: scenarios built from "--set"-style overrides (so a test
// reads like the command line that would reproduce it), and a few trajectory utilities.
#pragma once

#include <array>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "core/robot_model.h"
#include "core/scenario.h"
#include "core/scenario_io.h"
#include "core/trajectory.h"

namespace sprawl::test {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

// The time step every test's step counts and tolerances were calibrated at. Pinned here rather
// than taken from the scenario default, which is a tuning choice (docs/timestep.md) that may change.
constexpr double kTestDt = 1e-4;  // [s]

// The default scenario, with simulation.dt pinned to kTestDt.
inline Scenario test_base() {
  Scenario s;
  s.simulation.dt = kTestDt;
  return s;
}

// `base` (by default test_base()) with "path=value" overrides applied in order, validated like --set.
inline Scenario scenario_with(std::initializer_list<std::string> sets, const Scenario& base = test_base()) {
  std::vector<std::pair<std::string, Json>> parsed;
  for (const std::string& s : sets) parsed.push_back(parse_set_argument(s));
  return apply_overrides(base, parsed, "physics test");
}

inline RobotModel model_with(std::initializer_list<std::string> sets, const Scenario& base = test_base()) {
  return compile_model(scenario_with(sets, base));
}

// Every number of a sample, in declaration order (valve flags as doubles), for bitwise comparison.
inline std::vector<double> flatten(const Sample& s) {
  std::vector<double> out;
  auto put = [&out](const auto& a) { out.insert(out.end(), a.begin(), a.end()); };
  out.push_back(s.t);
  put(s.pos);
  put(s.quat);
  put(s.vel);
  put(s.omega);
  out.push_back(s.roll);
  out.push_back(s.pitch);
  out.push_back(s.yaw);
  put(s.hip_q);
  put(s.hip_qd);
  put(s.piston_x);
  put(s.piston_xd);
  put(s.pressure);
  for (int v : s.valve) out.push_back(v);
  for (const Vec3& f : s.contact_force) put(f);
  for (const Vec3& p : s.contact_point) put(p);
  put(s.penetration);
  out.push_back(s.heading_cum_cos);
  out.push_back(s.heading_cum_sin);
  return out;
}

// True if the two sample sequences are bit-identical (memcmp of every double, so -0 != +0).
inline bool bit_identical(const std::vector<Sample>& a, const std::vector<Sample>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::vector<double> x = flatten(a[i]), y = flatten(b[i]);
    if (x.size() != y.size() || std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) != 0) return false;
  }
  return true;
}

// Least-squares slope of y(t).
inline double fitted_slope(const std::vector<double>& t, const std::vector<double>& y) {
  const double n = static_cast<double>(t.size());
  double st = 0, sy = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    st += t[i];
    sy += y[i];
  }
  const double mt = st / n, my = sy / n;
  double num = 0, den = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    num += (t[i] - mt) * (y[i] - my);
    den += (t[i] - mt) * (t[i] - mt);
  }
  return num / den;
}

}  // namespace sprawl::test
