#include "core/trajectory_io.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <type_traits>
#include <istream>
#include <ostream>
#include <sstream>

#include "core/error.h"
#include "core/json_io.h"

namespace sprawl {
namespace {

const char* kLegNames[kLegs] = {"L1", "R1", "L2", "R2", "L3", "R3"};
const char* kCornerNames[kCorners] = {"FL", "FR", "RL", "RR"};

std::string sphere_name(int k) {
  return k < kLegs ? std::string("foot_") + kLegNames[k] : std::string("corner_") + kCornerNames[k - kLegs];
}

// Visits every column of a sample in order, as (name, unit, reference to the value).
template <class S, class F>
void for_each_column(S& s, F&& f) {
  f("t", "s", s.t);
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) f(axes[a], "m", s.pos[a]);
  const char* q[4] = {"qw", "qx", "qy", "qz"};
  for (int a = 0; a < 4; ++a) f(q[a], "-", s.quat[a]);
  for (int a = 0; a < 3; ++a) f(std::string("v") + axes[a], "m/s", s.vel[a]);
  for (int a = 0; a < 3; ++a) f(std::string("w") + axes[a], "rad/s", s.omega[a]);
  f("roll", "rad", s.roll);
  f("pitch", "rad", s.pitch);
  f("yaw", "rad", s.yaw);
  for (int i = 0; i < kLegs; ++i) f(std::string("hip_q_") + kLegNames[i], "rad", s.hip_q[i]);
  for (int i = 0; i < kLegs; ++i) f(std::string("hip_qd_") + kLegNames[i], "rad/s", s.hip_qd[i]);
  for (int i = 0; i < kLegs; ++i) f(std::string("piston_x_") + kLegNames[i], "m", s.piston_x[i]);
  for (int i = 0; i < kLegs; ++i) f(std::string("piston_xd_") + kLegNames[i], "m/s", s.piston_xd[i]);
  for (int i = 0; i < kLegs; ++i) f(std::string("pressure_") + kLegNames[i], "Pa", s.pressure[i]);
  for (int i = 0; i < kLegs; ++i) f(std::string("valve_") + kLegNames[i], "-", s.valve[i]);
  for (int k = 0; k < kSpheres; ++k) {
    const std::string n = sphere_name(k);
    for (int a = 0; a < 3; ++a) f(n + "_f" + axes[a], "N", s.contact_force[k][a]);
    for (int a = 0; a < 3; ++a) f(n + "_p" + axes[a], "m", s.contact_point[k][a]);
    f(n + "_depth", "m", s.penetration[k]);
  }
}

}  // namespace

std::vector<CsvColumn> trajectory_csv_columns() {
  std::vector<CsvColumn> cols;
  Sample s;
  for_each_column(s, [&](const std::string& name, const char* unit, auto&) { cols.push_back({name, unit}); });
  return cols;
}

std::vector<double> trajectory_table(const std::vector<Sample>& samples) {
  std::vector<double> table;
  table.reserve(samples.size() * trajectory_csv_columns().size());
  for (const Sample& smp : samples)
    for_each_column(smp,
                    [&](const std::string&, const char*, const auto& v) { table.push_back(static_cast<double>(v)); });
  return table;
}

void write_trajectory_csv(const Trajectory& tr, std::ostream& out) {
  bool first = true;
  for (const CsvColumn& c : trajectory_csv_columns()) {
    out << (first ? "" : ",") << c.name;
    first = false;
  }
  out << "\n";
  char buf[32];
  for (const Sample& smp : tr.samples) {
    first = true;
    for_each_column(smp, [&](const std::string&, const char*, const auto& v) {
      std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
      out << (first ? "" : ",") << buf;
      first = false;
    });
    out << "\n";
  }
}

Trajectory read_trajectory_csv(std::istream& in, const std::string& source) {
  Trajectory tr;
  std::string line;
  const auto cols = trajectory_csv_columns();
  if (!std::getline(in, line)) throw InputError(source, "", "empty trajectory file");
  {
    std::stringstream header(line);
    std::string name;
    std::size_t i = 0;
    while (std::getline(header, name, ',')) {
      if (i >= cols.size() || cols[i].name != name)
        throw InputError(source, "header",
                         "unexpected column '" + excerpt_text(name) + "' at position " + std::to_string(i) +
                             (i < cols.size() ? ", expected '" + cols[i].name + "'" : ""));
      ++i;
    }
    if (i != cols.size()) throw InputError(source, "header", "expected " + std::to_string(cols.size()) + " columns");
  }
  long row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    std::stringstream ls(line);
    Sample s;
    std::string cell;
    for_each_column(s, [&](const std::string& name, const char*, auto& v) {
      if (!std::getline(ls, cell, ','))
        throw InputError(source, "row " + std::to_string(row), "missing column " + name);
      // The whole cell is the number ("0.12abc" is not), an int column an integer that fits.
      using T = std::remove_reference_t<decltype(v)>;
      if (!cell.empty() && cell.back() == '\r') cell.pop_back();
      const char* begin = cell.c_str();
      char* end = nullptr;
      errno = 0;
      const double d = std::strtod(begin, &end);
      const bool whole =
          !cell.empty() && end == begin + cell.size() && !std::isspace(static_cast<unsigned char>(cell[0]));
      const bool fits = std::is_floating_point_v<T> ? errno != ERANGE || std::fabs(d) < 1.0
                                                    : (d == std::floor(d) && std::fabs(d) <= 2147483647.0);
      if (!whole || !fits)
        throw InputError(
            source, "row " + std::to_string(row) + ", column " + name,
            "got '" + excerpt_text(cell) + "', expected " + (std::is_floating_point_v<T> ? "a number" : "an integer"));
      v = static_cast<T>(d);
    });
    if (std::getline(ls, cell, ','))
      throw InputError(source, "row " + std::to_string(row),
                       "got more than the " + std::to_string(cols.size()) + " columns of the header (extra cell '" +
                           excerpt_text(cell) + "')");
    tr.samples.push_back(s);
  }
  if (!tr.samples.empty()) tr.end_time = tr.samples.back().t;
  return tr;
}

}  // namespace sprawl
