// The paper's figures as gnuplot scripts, and the one gnuplot emitter (report/plot.h). Needs no
// physics: results tables are read with doe's reader (doe/results.h); tests/report/plot_test.cpp
// links it through sprawl_report.
#include "report/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <unistd.h>
#include <cerrno>
#include <cstring>

#include "core/error.h"
#include "doe/results.h"
#include "core/json_io.h"

namespace sprawl::plot {

namespace {

using nlohmann::json;

constexpr double kNaNv = std::numeric_limits<double>::quiet_NaN();

// Geometry drawn under Figs. 7 and 8, body frame (core/scenario.h defaults: origin between the
// middle hips in the hip plane, x forward, z up). A sketch for orientation, not read from the
// study's design.
constexpr double kBodyXMin = -0.08, kBodyXMax = 0.08;  // 0.16 m box [m]
constexpr double kBodyZMin = 0.0, kBodyZMax = 0.03;    // [m]
constexpr double kHipX[3] = {0.055, 0.0, -0.055};      // front, middle, rear hips at z = 0 [m]
constexpr double kLegLength = 0.065;                   // hip to foot, drawn along the line of action [m]

constexpr std::size_t kMaxSeries = 12;  // lines in one sweep figure
constexpr std::size_t kMaxPanels = 6;   // stiffness levels drawn as grids in Fig. 8

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
                                "#e377c2", "#17becf", "#bcbd22", "#7f7f7f", "#393b79", "#637939"};
constexpr const char* kPeriod1Colour = "#1f77b4";
constexpr const char* kNotPeriod1Colour = "#e6550d";
constexpr const char* kUnknownPeriodColour = "#555555";
constexpr const char* kUnstableColour = "#a0a0a0";
constexpr const char* kFailedColour = "#d62728";

// ---- text ---------------------------------------------------------------------------------------

std::string fmt(double v, int digits = 10) {
  if (!std::isfinite(v)) return "NaN";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// A gnuplot double-quoted string: backslash escapes (\n = new line); the terminals run
// noenhanced, so no other character is special.
std::string gp_str(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '"')
      out += "\\\"";
    else if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += ' ';
    else
      out += c;
  }
  return out + "\"";
}

std::string sh_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::string with_unit(const std::string& unit) { return "[" + (unit.empty() ? std::string("-") : unit) + "]"; }

// ---- the result table ---------------------------------------------------------------------------

using Column = doe::TableColumn;

// The results table (doe's reader) and the figure drawn from it.
struct Table : doe::ResultTable {
  std::string figure;
  std::string study_name;  // the study's name, else the results folder's name

  std::vector<std::string> names(const std::string& role) const {
    std::vector<std::string> out;
    for (const auto& c : with_role(role)) out.push_back(c.name);
    return out;
  }
  std::vector<std::string> factors() const { return names("factor"); }
};

Table read_table(const json& results, const std::string& figure, const std::string& source) {
  Table t;
  static_cast<doe::ResultTable&>(t) = doe::read_result_table(results, source);
  t.figure = figure;
  if (t.rows.empty()) throw InputError(source, "rows", "the table has no runs; nothing to plot");
  t.study_name = t.study;
  if (t.study_name.empty())
    t.study_name =
        source.empty() ? std::string("unnamed study") : std::filesystem::path(source).parent_path().filename().string();
  if (t.study_name.empty()) t.study_name = "unnamed study";
  return t;
}

const Column& need_factor(const Table& t, const std::string& path, const std::string& what) {
  const Column* c = t.find(path);
  if (c && c->role == "factor") return *c;
  const auto f = t.factors();
  throw InputError(t.source, "columns",
                   "figure '" + t.figure + "' needs the factor '" + path + "' (" + what +
                       "), but the results' factors are: " + (f.empty() ? std::string("(none)") : join(f, ", ")));
}

const Column& need_response(const Table& t, const std::string& name) {
  const Column* c = t.find(name);
  if (c && c->role != "factor") return *c;
  const auto r = t.names("response");
  throw InputError(t.source, "columns",
                   "figure '" + t.figure + "' needs the response '" + name +
                       "', but the results' responses are: " + (r.empty() ? std::string("(none)") : join(r, ", ")));
}

bool has_response(const Table& t, const std::string& name) {
  const Column* c = t.find(name);
  return c && c->role != "factor";
}

// A number, or NaN for null, a missing key or a non-number (bools as 0/1).
double value(const json& row, const std::string& key) {
  auto it = row.find(key);
  if (it == row.end()) return kNaNv;
  if (it->is_number()) return it->get<double>();
  if (it->is_boolean()) return it->get<bool>() ? 1.0 : 0.0;
  return kNaNv;
}

// A factor value that the figure puts on an axis: must be a number.
double factor_value(const Table& t, std::size_t i, const std::string& path) {
  const json& row = t.rows[i];
  auto it = row.find(path);
  if (it == row.end() || !it->is_number())
    throw InputError(t.source, "rows[" + std::to_string(i) + "]." + path,
                     "got " + (it == row.end() ? std::string("nothing") : excerpt(*it)) +
                         ", expected a number (figure '" + t.figure + "' plots this factor on an axis)");
  return it->get<double>();
}

std::string status(const json& row) {
  auto it = row.find("status");
  return it != row.end() && it->is_string() ? it->get<std::string>() : std::string("unknown");
}

// -1 unknown (no period1 response or null), 0 false, 1 true.
int period1(const json& row) {
  auto it = row.find("period1");
  if (it == row.end()) return -1;
  if (it->is_boolean()) return it->get<bool>() ? 1 : 0;
  if (it->is_number()) return it->get<double>() != 0 ? 1 : 0;
  return -1;
}

// Factors other than `used` that take more than one value in the rows (numbers or not).
std::vector<std::string> other_varying(const Table& t, const std::vector<std::string>& used) {
  std::vector<std::string> out;
  for (const auto& f : t.factors()) {
    if (std::find(used.begin(), used.end(), f) != used.end()) continue;
    std::set<std::string> seen;
    for (const auto& row : t.rows) seen.insert(row.contains(f) ? row[f].dump() : "null");
    if (seen.size() > 1) out.push_back(f);
  }
  return out;
}

std::vector<double> sorted_levels(const Table& t, const std::string& path) {
  std::set<double> s;
  for (std::size_t i = 0; i < t.rows.size(); ++i) s.insert(factor_value(t, i, path));
  return {s.begin(), s.end()};
}

// ---- blocks of data: inlined in the script as datablocks, and the .dat file -------------------------

struct Block {
  std::string name;     // gnuplot datablock name without '$'
  std::string comment;  // what the rows are
  std::string columns;  // column names
  std::vector<std::string> lines;
};

struct Builder {
  std::deque<Block> blocks;  // deque: references to earlier blocks stay valid
  std::ostringstream cmd;    // commands after the datablocks

  Block& block(const std::string& name, const std::string& comment, const std::string& columns) {
    blocks.push_back({name, comment, columns, {}});
    return blocks.back();
  }
  const Block* get(const std::string& name) const {
    for (const auto& b : blocks)
      if (b.name == name) return &b;
    return nullptr;
  }
  bool has(const std::string& name) const {
    const Block* b = get(name);
    return b && !b->lines.empty();
  }
};

std::string row_line(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? " " : "") + fmt(v[i]);
  return s;
}

struct Output {
  bool svg = false;
  std::string file;
};

Output check_output(const std::string& out_file) {
  Output o;
  o.file = out_file;
  std::string lower = out_file;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ends_with(lower, ".svg"))
    o.svg = true;
  else if (!ends_with(lower, ".png") || lower.size() <= 4)
    throw InputError("", "--out", "got '" + out_file + "', expected a file name ending in .png or .svg");
  return o;
}

std::string terminal(const Output& o, int w, int h) {
  std::ostringstream s;
  if (o.svg) {
    s << "set terminal svg size " << w << "," << h << " dynamic noenhanced font 'Sans,12' background rgb 'white'\n";
  } else {
    // pngcairo draws antialiased lines and transparent fills; gnuplot-nox may lack it, png (libgd) works.
    s << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
      << "  set terminal pngcairo size " << w << "," << h
      << " noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'\n"
      << "} else {\n"
      << "  set terminal png size " << w << "," << h
      << " noenhanced font 'Sans,12' linewidth 1.3 background rgb 'white'\n"
      << "}\n";
  }
  s << "set output " << gp_str(o.file) << "\n";
  return s.str();
}

Figure assemble(const Builder& b, const Table& t, const Output& o, int w, int h) {
  Figure fig;
  std::ostringstream s;
  s << "# sprawl-sim figure '" << t.figure << "' of study '" << t.study_name << "'"
    << (t.source.empty() ? std::string() : " (results: " + t.source + ")") << "\n"
    << "# Written by `sprawl plot`; restyle by editing this file and running `gnuplot <this file>` in its folder.\n"
    << "# The data below is also in " << o.file << ".dat (plain tables, one gnuplot index per block).\n"
    << "set encoding utf8\n"
    << terminal(o, w, h) << "\n";
  std::ostringstream d;
  d << "# sprawl-sim figure '" << t.figure << "' of study '" << t.study_name << "': the data of " << o.file << "\n"
    << "# Blocks are separated by two blank lines (gnuplot: index N); NaN = no value.\n";
  int index = 0;
  for (const auto& bl : b.blocks) {
    if (bl.lines.empty()) continue;
    s << "# " << bl.comment << "\n# columns: " << bl.columns << "\n$" << bl.name << " << EOD\n";
    for (const auto& l : bl.lines) s << l << "\n";
    s << "EOD\n\n";
    d << (index ? "\n\n" : "\n") << "# index " << index << ": " << bl.name << " - " << bl.comment << "\n# "
      << bl.columns << "\n";
    for (const auto& l : bl.lines) d << l << "\n";
    ++index;
  }
  s << b.cmd.str();
  s << "unset output\n";
  fig.script = s.str();
  fig.data = d.str();
  return fig;
}

std::string study_title(const Table& t, const std::string& what) {
  std::size_t bad = 0;
  for (const auto& row : t.rows)
    if (status(row) != "ok") ++bad;
  return what + " - study '" + t.study_name + "' (" + std::to_string(t.rows.size()) + " runs, " + std::to_string(bad) +
         " not ok)";
}

// ---- sweep figures (Figs. 4, 6, battery) --------------------------------------------------------

struct SweepSpec {
  std::string x_path, x_what;  // factor on the horizontal axis; x_what names it on the axis
  std::string x_note;          // "" or a remark shown after the path
  std::string series_path;     // "" or a factor whose levels are separate lines
  std::string title;
  bool x_seconds_to_ms = false;  // show a factor in s as ms
  bool com_line = false;         // vertical line at x = 0 labelled "body COM"
};

struct SweepGroup {
  std::vector<double> ok_speeds;
  int runs = 0;
  bool all_period1 = true;
  bool period_known = false;
};

Figure sweep_figure(const Table& t, const SweepSpec& spec, const Output& o) {
  const Column& xcol = need_factor(t, spec.x_path, spec.x_what);
  const Column* scol = spec.series_path.empty() ? nullptr : &need_factor(t, spec.series_path, "one line per level");
  const Column& speed = need_response(t, "speed");

  std::vector<std::string> series_factors;
  if (scol) series_factors.push_back(scol->name);
  std::vector<std::string> used = {spec.x_path};
  if (scol) used.push_back(scol->name);
  for (const auto& f : other_varying(t, used)) series_factors.push_back(f);

  const double xs = spec.x_seconds_to_ms && xcol.unit == "s" ? 1000.0 : 1.0;
  const std::string x_unit = xs == 1000.0 ? "ms" : xcol.unit;

  // series key: the JSON values of the series factors (sorted numerically where numbers)
  struct Key {
    std::vector<json> v;
    bool operator<(const Key& o) const {
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (v[i] == o.v[i]) continue;
        if (v[i].is_number() && o.v[i].is_number()) return v[i].get<double>() < o.v[i].get<double>();
        return v[i].dump() < o.v[i].dump();
      }
      return false;
    }
  };
  std::map<Key, std::map<double, SweepGroup>> groups;
  struct Fail {
    double x, shown, recorded;  // shown: the recorded speed, or 0 when there is none
    std::string status;
  };
  std::vector<std::pair<Key, Fail>> fails;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const json& row = t.rows[i];
    const double x = factor_value(t, i, spec.x_path) * xs;
    Key k;
    for (const auto& f : series_factors) k.v.push_back(row.contains(f) ? row[f] : json());
    SweepGroup& g = groups[k][x];
    ++g.runs;
    const double v = value(row, speed.name);
    const std::string st = status(row);
    if (st == "ok" && std::isfinite(v)) {
      g.ok_speeds.push_back(v);
      const int p = period1(row);
      if (p >= 0) g.period_known = true;
      if (p == 0) g.all_period1 = false;
    } else {
      fails.push_back({k, {x, std::isfinite(v) ? v : 0.0, v, st == "ok" ? std::string("ok, no speed") : st}});
    }
  }
  if (groups.size() > kMaxSeries)
    throw InputError(t.source, "columns",
                     "figure '" + t.figure + "' draws one line per combination of " + join(series_factors, ", ") +
                         ": " + std::to_string(groups.size()) + " lines, more than " + std::to_string(kMaxSeries) +
                         "; plot a study that varies fewer factors besides '" + spec.x_path + "'");

  auto label_of = [&](const Key& k) {
    std::vector<std::string> parts;
    for (std::size_t i = 0; i < series_factors.size(); ++i) {
      const Column* c = t.find(series_factors[i]);
      const json& v = k.v[i];
      std::string val = v.is_number() ? fmt(v.get<double>(), 6) : v.is_string() ? v.get<std::string>() : v.dump();
      parts.push_back(series_factors[i] + " = " + val + (c && !c->unit.empty() && c->unit != "-" ? " " + c->unit : ""));
    }
    return join(parts, ", ");
  };

  Builder b;
  bool replicated = false;
  double best_v = -std::numeric_limits<double>::infinity(), best_x = kNaNv;
  std::string best_series;  // its line's label, named in the max label when there are several lines
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  std::size_t si = 0;
  std::vector<std::string> series_labels;
  std::map<Key, std::size_t> series_index;
  Block& notp1 = b.block("not_period1", "design points whose ok runs are not all period-1", "x mean_speed");
  for (const auto& [k, by_x] : groups) {
    series_index[k] = si;
    series_labels.push_back(label_of(k));
    Block& bl =
        b.block("series" + std::to_string(si),
                "mean over the ok runs of each design point" +
                    (series_labels.back().empty() ? std::string() : " for " + series_labels.back()),
                spec.x_path + "[" + x_unit + "] mean_speed min_speed max_speed ok_runs runs all_period1(1/0/-1)");
    for (const auto& [x, g] : by_x) {
      xmin = std::min(xmin, x);
      xmax = std::max(xmax, x);
      if (g.ok_speeds.empty()) continue;
      double sum = 0, lo = g.ok_speeds[0], hi = g.ok_speeds[0];
      for (double v : g.ok_speeds) sum += v, lo = std::min(lo, v), hi = std::max(hi, v);
      const double mean = sum / static_cast<double>(g.ok_speeds.size());
      if (g.ok_speeds.size() > 1) replicated = true;
      const double p1 = g.period_known ? (g.all_period1 ? 1 : 0) : -1;
      bl.lines.push_back(
          row_line({x, mean, lo, hi, static_cast<double>(g.ok_speeds.size()), static_cast<double>(g.runs), p1}));
      if (p1 == 0) notp1.lines.push_back(row_line({x, mean}));
      if (mean > best_v) best_v = mean, best_x = x, best_series = series_labels.back();
    }
    ++si;
  }
  Block& unstable = b.block("unstable", "runs with status 'unstable', at their speed (0 if none was recorded)",
                            "x speed_shown speed_recorded series");
  Block& failed =
      b.block("failed", "runs with status failed, timeout, nonfinite (or ok without a speed), at their speed or 0",
              "x speed_shown speed_recorded series");
  std::map<std::string, int> fail_status;
  for (const auto& [k, f] : fails) {
    Block& target = f.status == "unstable" ? unstable : failed;
    target.lines.push_back(row_line({f.x, f.shown, f.recorded, static_cast<double>(series_index[k])}) + " # " +
                           f.status);
    ++fail_status[f.status];
  }
  Block& best = b.block("maximum", "the design point with the highest mean speed over its ok runs", "x mean_speed");
  if (std::isfinite(best_x)) best.lines.push_back(row_line({best_x, best_v}));

  std::ostringstream& c = b.cmd;
  std::size_t max_runs = 0;
  for (const auto& kv : groups)
    for (const auto& xg : kv.second) max_runs = std::max(max_runs, static_cast<std::size_t>(xg.second.runs));
  const std::string sub = max_runs > 1
                              ? "up to " + std::to_string(max_runs) + " runs per point; line: mean of the ok runs" +
                                    (replicated ? std::string(", bars: their min to max") : std::string())
                              : std::string("one run per point");
  c << "set title " << gp_str(study_title(t, spec.title) + "\n" + sub) << "\n"
    << "set xlabel " << gp_str(spec.x_what + " " + with_unit(x_unit) + "   (" + spec.x_path + spec.x_note + ")") << "\n"
    << "set ylabel " << gp_str("speed " + with_unit(speed.unit)) << "\n"
    << "set grid lc rgb '#dddddd' lw 1\n"
    << "set offsets graph 0.04, graph 0.04, graph 0.08, graph 0.08\n"
    << "set xzeroaxis lt -1 lc rgb '#999999'\n";
  if (spec.com_line)
    c << "set arrow 1 from 0, graph 0 to 0, graph 1 nohead dt 2 lw 1.5 lc rgb '#888888'\n"
      << "set label 1 'body COM' at first 0, graph 0.97 offset 0.6,0 left tc rgb '#666666'\n";
  if (std::isfinite(best_x)) {
    const bool right_half = xmax > xmin && (best_x - xmin) > 0.6 * (xmax - xmin);
    char txt[200];
    std::snprintf(txt, sizeof txt, "max %.3g %s at %.4g %s", best_v, speed.unit.c_str(), best_x, x_unit.c_str());
    c << "set label 2 " << gp_str(txt + (groups.size() > 1 ? "\n" + best_series : std::string())) << " at first "
      << fmt(best_x) << ", first " << fmt(best_v) << " offset " << (right_half ? "-2.2" : "2.2") << ",1.4 "
      << (right_half ? "right" : "left") << " front font ',12'\n";
  }
  std::vector<std::string> plots;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const std::string colour = groups.size() == 1 ? "#1f77b4" : kPalette[i % kMaxSeries];
    std::string title = series_labels[i].empty() ? std::string("mean speed, ok runs") : series_labels[i];
    const std::string name = "$series" + std::to_string(i);
    if (!b.has(name.substr(1))) continue;
    if (replicated)
      plots.push_back(name + " using 1:2:3:4 with yerrorlines lw 2 pt 7 ps 1.2 lc rgb '" + colour + "' title " +
                      gp_str(title));
    else
      plots.push_back(name + " using 1:2 with linespoints lw 2 pt 7 ps 1.2 lc rgb '" + colour + "' title " +
                      gp_str(title));
  }
  if (b.has("not_period1"))
    plots.push_back("$not_period1 using 1:2 with points pt 12 ps 2.4 lw 1.5 lc rgb '#444444' title 'not period-1'");
  if (b.has("unstable"))
    plots.push_back("$unstable using 1:2 with points pt 2 ps 1.8 lw 2.5 lc rgb '" + std::string(kFailedColour) +
                    "' title 'unstable run (0: no speed)'");
  if (b.has("failed"))
    plots.push_back(
        "$failed using 1:2 with points pt 8 ps 1.8 lw 2 lc rgb '#9467bd' title 'failed run (error, timeout)'");
  if (b.has("maximum"))
    plots.push_back("$maximum using 1:2 with points pt 6 ps 3.5 lw 2.5 lc rgb '#000000' title 'maximum'");
  if (plots.empty()) plots.push_back("NaN notitle");
  // The key under the plot, placed by hand: gnuplot's `key below` overlaps the x label.
  std::size_t longest = 0;
  for (const auto& l : series_labels) longest = std::max(longest, l.size());
  const std::size_t key_cols = longest > 40 ? 1 : 2;
  const std::size_t key_rows = (plots.size() + key_cols - 1) / key_cols;
  c << "set key at screen 0.5, screen 0.015 center bottom horizontal maxcols " << key_cols
    << " box opaque spacing 1.2 width 2\n"
    << "set bmargin " << fmt(5.0 + 1.25 * static_cast<double>(key_rows), 4) << "\n";
  c << "plot " << join(plots, ", \\\n     ") << "\n";
  return assemble(b, t, o, 1000, static_cast<int>(640 + 22 * key_rows));
}

// ---- grid figures (Figs. 7, 8) ----------------------------------------------------------------

struct GridPoint {
  int runs = 0, ok = 0, unstable = 0;
  std::vector<double> speeds;
  double vmin = std::numeric_limits<double>::infinity(), vmax = -std::numeric_limits<double>::infinity();
  int period = 1;  // 1 all ok runs period-1, 0 some not, -1 unknown
  bool stable() const { return runs > 0 && ok == runs && !speeds.empty(); }
  double mean() const {
    double s = 0;
    for (double v : speeds) s += v;
    return speeds.empty() ? kNaNv : s / static_cast<double>(speeds.size());
  }
};

struct Grid {
  std::map<std::pair<double, double>, GridPoint> points;  // (x, z)
  int stable = 0, stable_period1 = 0;
  double best_v = kNaNv, best_x = kNaNv, best_z = kNaNv;
};

struct GridAxes {
  std::vector<double> xs, zs;                     // levels over the whole table
  double radius_max = 0;                          // circle radius at speed v_ref [m]
  double v_ref = 1;                               // [speed unit]
  double x_lo = 0, x_hi = 0, z_lo = 0, z_hi = 0;  // plot ranges, the same in every panel [m]
  bool draw_legs = true;  // sketch the legs below the hips (Fig. 7; the Fig. 8 panels leave them out)
};

// A 1, 2 or 5 times a power of ten near span / target.
double nice_step(double span, double target) {
  if (!(span > 0)) return 1;
  const double raw = span / target, p = std::pow(10.0, std::floor(std::log10(raw))), m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

// The legs drawn at the fastest stable point: from each hip along the line of action through
// (x, z), away from it when it is above the hip plane, so the feet are below the hips.
struct Leg {
  double hip_x, foot_x, foot_z;
};
std::vector<Leg> legs_of(double x, double z) {
  std::vector<Leg> legs;
  for (double hx : kHipX) {
    const double dx = x - hx, dz = z, n = std::hypot(dx, dz);
    if (n <= 0) continue;
    const double sign = dz > 0 ? -1.0 : 1.0;
    legs.push_back({hx, hx + sign * kLegLength * dx / n, sign * kLegLength * dz / n});
  }
  return legs;
}

void add_run(Grid& g, const json& row, double x, double z, const std::string& speed, bool have_minmax, bool have_p1) {
  GridPoint& p = g.points[{x, z}];
  ++p.runs;
  const std::string st = status(row);
  const double v = value(row, speed);
  if (st != "ok" || !std::isfinite(v)) {
    if (st == "unstable") ++p.unstable;
    return;
  }
  ++p.ok;
  p.speeds.push_back(v);
  double lo = have_minmax ? value(row, "speed_min") : v, hi = have_minmax ? value(row, "speed_max") : v;
  if (!std::isfinite(lo)) lo = v;
  if (!std::isfinite(hi)) hi = v;
  p.vmin = std::min(p.vmin, lo);
  p.vmax = std::max(p.vmax, hi);
  const int p1 = have_p1 ? period1(row) : -1;
  if (p1 < 0)
    p.period = -1;
  else if (p1 == 0 && p.period != -1)
    p.period = 0;
}

void finish(Grid& g) {
  for (const auto& [xz, p] : g.points) {
    if (!p.stable()) continue;
    ++g.stable;
    if (p.period == 1) ++g.stable_period1;
    const double m = p.mean();
    if (!std::isfinite(g.best_v) || m > g.best_v) g.best_v = m, g.best_x = xz.first, g.best_z = xz.second;
  }
}

double min_spacing(const std::vector<double>& v) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < v.size(); ++i) d = std::min(d, v[i] - v[i - 1]);
  return d;
}

// Cell of level i: halfway to its neighbours (half a spacing beyond the ends).
std::pair<double, double> cell(const std::vector<double>& v, std::size_t i) {
  const double fallback = 0.005;
  const double left = i > 0 ? 0.5 * (v[i] - v[i - 1]) : (v.size() > 1 ? 0.5 * (v[1] - v[0]) : fallback);
  const double right = i + 1 < v.size() ? 0.5 * (v[i + 1] - v[i]) : (v.size() > 1 ? 0.5 * (v[i] - v[i - 1]) : fallback);
  return {v[i] - left, v[i] + right};
}

GridAxes grid_axes(const std::vector<double>& xs, const std::vector<double>& zs, const std::vector<const Grid*>& grids,
                   bool draw_legs) {
  GridAxes a;
  a.draw_legs = draw_legs;
  a.xs = xs;
  a.zs = zs;
  double d = std::min(min_spacing(xs), min_spacing(zs));
  if (!std::isfinite(d) || d <= 0) d = 0.02;
  a.radius_max = 0.48 * d;
  double vref = 0;
  for (const Grid* g : grids)
    for (const auto& [xz, p] : g->points)
      if (p.stable()) vref = std::max(vref, std::max(p.vmax, p.mean()));
  a.v_ref = vref > 0 ? vref : 1.0;
  const auto cx0 = cell(xs, 0), cx1 = cell(xs, xs.size() - 1);
  const auto cz0 = cell(zs, 0), cz1 = cell(zs, zs.size() - 1);
  a.x_lo = std::min(cx0.first, kBodyXMin);
  a.x_hi = std::max(cx1.second, kBodyXMax);
  a.z_lo = std::min(cz0.first, kBodyZMin);
  a.z_hi = std::max(cz1.second, kBodyZMax);
  for (const Grid* g : grids) {
    if (!draw_legs || !std::isfinite(g->best_v)) continue;
    for (const Leg& l : legs_of(g->best_x, g->best_z)) {
      a.x_lo = std::min(a.x_lo, l.foot_x), a.x_hi = std::max(a.x_hi, l.foot_x);
      a.z_lo = std::min(a.z_lo, l.foot_z), a.z_hi = std::max(a.z_hi, l.foot_z);
    }
  }
  const double pad = 0.008;
  a.x_lo -= pad, a.x_hi += pad, a.z_lo -= pad, a.z_hi += pad;
  return a;
}

std::size_t index_of(const std::vector<double>& v, double x) {
  return static_cast<std::size_t>(std::lower_bound(v.begin(), v.end(), x) - v.begin());
}

// Writes the blocks of one Fig. 7 panel, suffix `s`.
void grid_blocks(Builder& b, const Grid& g, const GridAxes& a, const std::string& s) {
  Block& pts =
      b.block("grid" + s, "every design point (intersection point of the legs' lines of action)", "x z runs ok_runs");
  Block& un = b.block("unstable" + s, "grid cells with a run of status 'unstable' (nose dive, flip, backward, stall)",
                      "x z x_lo x_hi z_lo z_hi runs not_ok_runs");
  Block& fa = b.block("failed" + s, "grid cells with a non-ok run (failed, timeout, nonfinite) and no 'unstable' run",
                      "x z x_lo x_hi z_lo z_hi runs not_ok_runs");
  Block& ci = b.block(
      "circles" + s, "two circles per stable point: radius proportional to speed_min (which=0) and speed_max (which=1)",
      "x z radius[m] speed which period1(1/0/-1)");
  for (const auto& [xz, p] : g.points) {
    const auto [x, z] = xz;
    pts.lines.push_back(row_line({x, z, static_cast<double>(p.runs), static_cast<double>(p.ok)}));
    if (!p.stable()) {
      const auto cx = cell(a.xs, index_of(a.xs, x)), cz = cell(a.zs, index_of(a.zs, z));
      (p.unstable > 0 ? un : fa)
          .lines.push_back(row_line({x, z, cx.first, cx.second, cz.first, cz.second, static_cast<double>(p.runs),
                                     static_cast<double>(p.runs - p.ok)}));
      continue;
    }
    const double lo = p.vmin, hi = p.vmax;
    for (int which = 0; which < 2; ++which) {
      const double v = which ? hi : lo;
      ci.lines.push_back(row_line({x, z, a.radius_max * std::max(v, 0.0) / a.v_ref, v, static_cast<double>(which),
                                   static_cast<double>(p.period)}));
    }
  }
  Block& best = b.block("fastest" + s, "the stable point with the highest mean speed", "x z mean_speed");
  Block& act = b.block("lines_of_action" + s, "from each hip to the fastest stable point", "hip_x hip_z dx dz");
  Block& legs =
      b.block("legs" + s, "legs drawn from the hips along the lines of action (sketch, 0.065 m)", "hip_x hip_z dx dz");
  if (std::isfinite(g.best_v)) {
    best.lines.push_back(row_line({g.best_x, g.best_z, g.best_v}));
    for (double hx : kHipX) act.lines.push_back(row_line({hx, 0.0, g.best_x - hx, g.best_z}));
    if (a.draw_legs)
      for (const Leg& l : legs_of(g.best_x, g.best_z))
        legs.lines.push_back(row_line({l.hip_x, 0.0, l.foot_x - l.hip_x, l.foot_z}));
  }
}

// The plot commands of one Fig. 7 panel; `key` = draw the legend in it.
std::string grid_plot(const Builder& b, const Grid& g, const GridAxes& a, const std::string& s,
                      const std::string& speed_unit, bool key) {
  std::ostringstream c;
  c << "set size ratio -1\nset style textbox opaque noborder margins 1,1\n"
    << "set xrange [" << fmt(a.x_lo, 6) << ":" << fmt(a.x_hi, 6) << "]\n"
    << "set yrange [" << fmt(a.z_lo, 6) << ":" << fmt(a.z_hi, 6) << "]\n"
    << "set xtics " << fmt(nice_step(a.x_hi - a.x_lo, a.draw_legs ? 6 : 4), 6) << "\n"
    << "set ytics " << fmt(nice_step(a.z_hi - a.z_lo, 6), 6) << "\n"
    << "set object 1 rect from " << fmt(kBodyXMin) << "," << fmt(kBodyZMin) << " to " << fmt(kBodyXMax) << ","
    << fmt(kBodyZMax) << " back fc rgb '#efe3c8' fs solid 1.0 border lc rgb '#000000' lw 1.5\n"
    << "set label 10 'body' at 0," << fmt(0.5 * (kBodyZMin + kBodyZMax)) << " center front tc rgb '#6b5b3a'\n";
  if (std::isfinite(g.best_v)) {
    char txt[160];
    std::snprintf(txt, sizeof txt, "max %.3g %s", g.best_v, speed_unit.c_str());
    c << "set label 11 " << gp_str(txt) << " at " << fmt(g.best_x) << "," << fmt(g.best_z)
      << " offset 0,1.7 center front boxed font ',11'\n";
  } else {
    c << "set label 11 'no stable configuration' at graph 0.5, graph 0.9 center front tc rgb '#d62728'\n";
  }
  if (key)
    c << "set key outside right top box opaque spacing 1.3\n";
  else
    c << "unset key\n";
  std::vector<std::string> p;
  auto t = [&](const std::string& title) { return key ? "title " + gp_str(title) : std::string("notitle"); };
  if (b.has("unstable" + s))
    p.push_back("$unstable" + s + " using 1:2:3:4:5:6 with boxxyerror fs solid 0.55 noborder lc rgb '" +
                kUnstableColour + "' " + t("unstable (nose dive, flip, backward, stall)"));
  if (b.has("failed" + s))
    p.push_back("$failed" + s + " using 1:2:3:4:5:6 with boxxyerror fs pattern 4 lc rgb '" + kFailedColour + "' " +
                t("failed run (error, timeout, non-finite)"));
  p.push_back("$grid" + s + " using 1:2 with points pt 7 ps 0.35 lc rgb '#777777' " + t("design point"));
  if (b.has("circles" + s)) {
    p.push_back("$circles" + s + " using ($6 == 1 ? $1 : NaN):2:3 with circles lw 1.5 lc rgb '" + kPeriod1Colour +
                "' fs transparent solid 0.15 border " + t("period-1 (radius ∝ speed)"));
    p.push_back("$circles" + s + " using ($6 == 0 ? $1 : NaN):2:3 with circles lw 1.5 lc rgb '" + kNotPeriod1Colour +
                "' fs transparent solid 0.15 border " + t("not period-1 (radii ∝ min, max speed)"));
    bool unknown = false;
    for (const auto& [xz, pt] : g.points) unknown = unknown || (pt.stable() && pt.period < 0);
    if (unknown)
      p.push_back("$circles" + s + " using ($6 < 0 ? $1 : NaN):2:3 with circles lw 1.5 lc rgb '" +
                  kUnknownPeriodColour + "' fs empty " + t("stable, period-1 not recorded"));
  }
  if (b.has("legs" + s))
    p.push_back("$legs" + s + " using 1:2:3:4 with vectors nohead lw 3 lc rgb '#5a4a2a' " + t("legs (sketch)"));
  if (b.has("lines_of_action" + s))
    p.push_back("$lines_of_action" + s + " using 1:2:3:4 with vectors nohead dt 2 lw 1.5 lc rgb '#000000' " +
                t("lines of action, fastest stable point"));
  p.push_back("$hips using 1:2 with points pt 7 ps 1.1 lc rgb '#000000' " + t("hips"));
  if (b.has("fastest" + s))
    p.push_back("$fastest" + s + " using 1:2 with points pt 3 ps 2.2 lw 2 lc rgb '#000000' " +
                t("fastest stable point"));
  c << "plot " << join(p, ", \\\n     ") << "\n"
    << "unset object 1\nunset label 10\nunset label 11\n";
  return c.str();
}

void hips_block(Builder& b) {
  Block& h = b.block("hips", "hip positions, body frame (front, middle, rear)", "x z");
  for (double hx : kHipX) h.lines.push_back(row_line({hx, 0.0}));
}

std::string grid_axis_labels(const Column& xcol, const Column& zcol) {
  return "set xlabel " +
         gp_str("intersection x  " + with_unit(xcol.unit) + "  (legs.intersection.x, + forward of the middle hips)") +
         "\nset ylabel " +
         gp_str("intersection z  " + with_unit(zcol.unit) + "  (legs.intersection.z, above the hips)") + "\n";
}

Figure leg_angles_figure(const Table& t, const Output& o) {
  const Column& xcol = need_factor(t, "legs.intersection.x", "intersection point of the legs, horizontal axis");
  const Column& zcol = need_factor(t, "legs.intersection.z", "intersection point of the legs, vertical axis");
  const Column& speed = need_response(t, "speed");
  const auto others = other_varying(t, {xcol.name, zcol.name});
  if (!others.empty()) {
    const bool k = std::find(others.begin(), others.end(), "hip.stiffness") != others.end();
    throw InputError(
        t.source, "columns",
        "figure 'leg_angles' draws one grid of legs.intersection.x x legs.intersection.z, but the results also vary " +
            join(others, ", ") +
            (k && others.size() == 1
                 ? std::string("; use --figure stiffness_x_angle (one grid per hip.stiffness level)")
                 : std::string("; plot a study with only the two intersection factors")));
  }
  const bool minmax = has_response(t, "speed_min") && has_response(t, "speed_max");
  const bool p1 = has_response(t, "period1");
  Grid g;
  for (std::size_t i = 0; i < t.rows.size(); ++i)
    add_run(g, t.rows[i], factor_value(t, i, xcol.name), factor_value(t, i, zcol.name), speed.name, minmax, p1);
  finish(g);
  const GridAxes a = grid_axes(sorted_levels(t, xcol.name), sorted_levels(t, zcol.name), {&g}, true);

  Builder b;
  hips_block(b);
  grid_blocks(b, g, a, "");
  char ref[200];
  std::snprintf(ref, sizeof ref, "circle radius ∝ speed (%.3g %s = radius %.3g mm)%s", a.v_ref, speed.unit.c_str(),
                1000 * a.radius_max, minmax ? "" : "; no speed_min/speed_max: both circles at the mean speed");
  std::ostringstream& c = b.cmd;
  c << "set title " << gp_str(study_title(t, "Fig. 7: leg intersection point and speed") + "\n" + ref) << "\n"
    << grid_axis_labels(xcol, zcol) << "set grid lc rgb '#e5e5e5'\n"
    << grid_plot(b, g, a, "", speed.unit, true);
  return assemble(b, t, o, 1200, 850);
}

Figure stiffness_x_angle_figure(const Table& t, const Output& o) {
  const Column& kcol = need_factor(t, "hip.stiffness", "one grid panel per level");
  const Column& xcol = need_factor(t, "legs.intersection.x", "intersection point of the legs, horizontal axis");
  const Column& zcol = need_factor(t, "legs.intersection.z", "intersection point of the legs, vertical axis");
  const Column& speed = need_response(t, "speed");
  const auto others = other_varying(t, {kcol.name, xcol.name, zcol.name});
  if (!others.empty())
    throw InputError(t.source, "columns",
                     "figure 'stiffness_x_angle' draws hip.stiffness x legs.intersection.x x legs.intersection.z, but "
                     "the results also vary " +
                         join(others, ", ") + "; plot a study with only these three factors");
  const bool minmax = has_response(t, "speed_min") && has_response(t, "speed_max");
  const bool p1 = has_response(t, "period1");
  std::map<double, Grid> grids;
  for (std::size_t i = 0; i < t.rows.size(); ++i)
    add_run(grids[factor_value(t, i, kcol.name)], t.rows[i], factor_value(t, i, xcol.name),
            factor_value(t, i, zcol.name), speed.name, minmax, p1);
  std::vector<double> ks;
  std::vector<const Grid*> all;
  for (auto& [k, g] : grids) finish(g), ks.push_back(k), all.push_back(&g);
  const GridAxes a = grid_axes(sorted_levels(t, xcol.name), sorted_levels(t, zcol.name), all, false);

  // Panels: every level if at most kMaxPanels; else the softest, the stiffest, the fastest and
  // evenly spaced others.
  std::size_t fastest = ks.size();
  for (std::size_t i = 0; i < ks.size(); ++i) {
    const Grid& g = grids[ks[i]];
    if (std::isfinite(g.best_v) && (fastest == ks.size() || g.best_v > grids[ks[fastest]].best_v)) fastest = i;
  }
  std::set<std::size_t> chosen;
  if (ks.size() <= kMaxPanels) {
    for (std::size_t i = 0; i < ks.size(); ++i) chosen.insert(i);
  } else {
    chosen = {0, ks.size() - 1};
    if (fastest < ks.size()) chosen.insert(fastest);
    for (std::size_t j = 0; chosen.size() < kMaxPanels && j < kMaxPanels; ++j)
      chosen.insert(static_cast<std::size_t>(
          std::lround(static_cast<double>(j) * static_cast<double>(ks.size() - 1) / (kMaxPanels - 1))));
    for (std::size_t j = 0; chosen.size() < kMaxPanels && j < ks.size(); ++j) chosen.insert(j);
  }

  Builder b;
  hips_block(b);
  std::size_t n = 0;
  for (std::size_t i : chosen) grid_blocks(b, grids[ks[i]], a, "_" + std::to_string(n++));
  const std::size_t panels = chosen.size();
  Block& peak = b.block("peak_speed", "per hip.stiffness level: the highest mean speed over the stable configurations",
                        "hip.stiffness peak_speed configurations stable stable_period1");
  Block& frac = b.block("stable_fraction", "per hip.stiffness level: percentage of configurations that are stable",
                        "hip.stiffness percent_stable_period1 percent_stable");
  for (double k : ks) {
    const Grid& g = grids[k];
    const double total = static_cast<double>(g.points.size());
    peak.lines.push_back(
        row_line({k, g.best_v, total, static_cast<double>(g.stable), static_cast<double>(g.stable_period1)}));
    frac.lines.push_back(row_line({k, 100.0 * g.stable_period1 / total, 100.0 * g.stable / total}));
  }
  Block& kbest =
      b.block("peak_maximum", "the stiffness with the highest peak stable speed", "hip.stiffness peak_speed");
  if (fastest < ks.size()) kbest.lines.push_back(row_line({ks[fastest], grids[ks[fastest]].best_v}));
  Block& dummy = b.block("legend", "an off-range point: the legend panel draws only its key", "x y r");
  dummy.lines.push_back("-10 -10 1");

  const std::size_t cells = panels + 3;  // grids, (d) peak, (e) fraction, legend
  const std::size_t cols = cells <= 4 ? 2 : cells <= 6 ? 3 : cells <= 8 ? 4 : 3;
  const std::size_t rows = (cells + cols - 1) / cols;
  const std::string kunit = kcol.unit.empty() ? "-" : kcol.unit;
  std::ostringstream& c = b.cmd;
  char ref[200];
  std::snprintf(ref, sizeof ref, "circle radius ∝ speed, the same in all panels (%.3g %s = radius %.3g mm)", a.v_ref,
                speed.unit.c_str(), 1000 * a.radius_max);
  c << "set multiplot layout " << rows << "," << cols << " title "
    << gp_str(study_title(t, "Fig. 8: hip stiffness x leg intersection point") + "\n" + ref) << " font ',14'\n"
    << "set grid lc rgb '#e5e5e5'\n";
  auto letter = [](std::size_t i) { return std::string("(") + static_cast<char>('a' + i) + ")"; };
  n = 0;
  for (std::size_t i : chosen) {
    std::vector<std::string> tags;
    if (i == 0) tags.push_back("softest");
    if (i == fastest) tags.push_back("fastest");
    if (i + 1 == ks.size() && ks.size() > 1) tags.push_back("stiffest");
    const Grid& g = grids[ks[i]];
    std::string title = letter(n) + " hip.stiffness = " + fmt(ks[i], 6) + " " + kunit +
                        (tags.empty() ? std::string() : " (" + join(tags, ", ") + ")") + "\n" +
                        std::to_string(g.stable) + " of " + std::to_string(g.points.size()) +
                        " configurations stable, " + std::to_string(g.stable_period1) + " period-1";
    c << "set title " << gp_str(title) << "\n"
      << "set xlabel " << gp_str("intersection x " + with_unit(xcol.unit)) << "\n"
      << "set ylabel " << gp_str("intersection z " + with_unit(zcol.unit)) << "\n"
      << grid_plot(b, g, a, "_" + std::to_string(n), speed.unit, false);
    ++n;
  }
  // (d) peak stable speed
  c << "set size noratio\nset autoscale xy\nset xtics autofreq\nset ytics autofreq\nunset key\n"
    << "set offsets graph 0.05, graph 0.05, graph 0.1, graph 0.1\n"
    << "set title " << gp_str(letter(panels) + " peak stable speed") << "\n"
    << "set xlabel " << gp_str("hip.stiffness " + with_unit(kunit)) << "\n"
    << "set ylabel " << gp_str("peak speed " + with_unit(speed.unit)) << "\n";
  if (fastest < ks.size()) {
    char txt[160];
    std::snprintf(txt, sizeof txt, "max %.3g %s at %.3g", grids[ks[fastest]].best_v, speed.unit.c_str(), ks[fastest]);
    c << "set label 12 " << gp_str(txt) << " at " << fmt(ks[fastest]) << "," << fmt(grids[ks[fastest]].best_v)
      << " offset 0,1.5 center front\n";
  }
  if (fastest == ks.size()) {  // no stable point anywhere: autoscale would fail on an all-NaN column
    const double span = ks.back() - ks.front(),
                 pad = span > 0 ? 0.1 * span : 0.1 * std::max(std::abs(ks.front()), 1e-3);
    c << "set xrange [" << fmt(ks.front() - pad) << ":" << fmt(ks.back() + pad) << "]\nset yrange [0:1]\n"
      << "set label 12 'no stable configuration at any stiffness' at graph 0.5, graph 0.5 center front tc rgb '"
      << kFailedColour << "'\n";
  }
  c << "plot $peak_speed using 1:2 with linespoints lw 2 pt 7 ps 1.2 lc rgb '#1f77b4' notitle"
    << (b.has("peak_maximum")
            ? ", \\\n     $peak_maximum using 1:2 with points pt 6 ps 3 lw 2.5 lc rgb '#000000' notitle"
            : "")
    << "\nunset label 12\n";
  // (e) stable fraction
  c << "set autoscale x\n";
  if (ks.size() == 1) c << "set xrange [" << fmt(ks.front() * 0.9) << ":" << fmt(ks.front() * 1.1 + 1e-12) << "]\n";
  c << "set title " << gp_str(letter(panels + 1) + " configurations running stably") << "\n"
    << "set ylabel 'configurations [%]'\nset yrange [0:130]\nset ytics 0, 20, 100\nset key top left opaque\n"
    << "plot $stable_fraction using 1:2 with linespoints lw 2 pt 7 ps 1.2 lc rgb '" << kPeriod1Colour
    << "' title 'stable and period-1', \\\n"
    << "     $stable_fraction using 1:3 with linespoints lw 1.5 dt 2 pt 6 ps 1.2 lc rgb '#555555' title 'stable (any "
       "period)'\n";
  // legend panel: the grid panels' key, drawn with off-range samples
  c << "set title ''\nunset xlabel\nunset ylabel\nunset border\nunset tics\nunset grid\nset xrange [0:1]\nset yrange "
       "[0:1]\n"
    << "set key center center box opaque spacing 1.4 samplen 3\n"
    << "";
  bool any_unstable = false, any_failed = false, any_p1 = false, any_not_p1 = false, any_unknown = false;
  for (std::size_t i = 0; i < panels; ++i) {
    const std::string sfx = "_" + std::to_string(i);
    any_unstable = any_unstable || b.has("unstable" + sfx);
    any_failed = any_failed || b.has("failed" + sfx);
    if (const Block* cb = b.get("circles" + sfx))
      for (const auto& l : cb->lines) {
        const std::string last = l.substr(l.rfind(' ') + 1);
        any_p1 = any_p1 || last == "1";
        any_not_p1 = any_not_p1 || last == "0";
        any_unknown = any_unknown || last == "-1";
      }
  }
  std::vector<std::string> entries;
  if (any_unstable)
    entries.push_back("$legend using 1:2:1:1:2:2 with boxxyerror fs solid 0.55 noborder lc rgb '" +
                      std::string(kUnstableColour) + "' title 'unstable (nose dive, flip, backward, stall)'");
  if (any_failed)
    entries.push_back("$legend using 1:2:1:1:2:2 with boxxyerror fs pattern 4 lc rgb '" + std::string(kFailedColour) +
                      "' title 'failed run (error, timeout, non-finite)'");
  if (any_p1)
    entries.push_back("$legend using 1:2:3 with circles lw 2 lc rgb '" + std::string(kPeriod1Colour) +
                      "' title 'period-1 (radius ∝ speed)'");
  if (any_not_p1)
    entries.push_back("$legend using 1:2:3 with circles lw 2 lc rgb '" + std::string(kNotPeriod1Colour) +
                      "' title 'not period-1 (radii ∝ min, max speed)'");
  if (any_unknown)
    entries.push_back("$legend using 1:2:3 with circles lw 2 lc rgb '" + std::string(kUnknownPeriodColour) +
                      "' title 'stable, period-1 not recorded'");
  entries.push_back("$legend using 1:2 with points pt 3 ps 2 lw 2 lc rgb '#000000' title 'fastest stable point'");
  entries.push_back(
      "$legend using 1:2:1:2 with vectors nohead dt 2 lw 1.5 lc rgb '#000000' title 'its lines of action'");
  entries.push_back("$legend using 1:2 with points pt 7 ps 1.1 lc rgb '#000000' title 'hips'");
  c << "plot " << join(entries, ", \\\n     ") << "\n"
    << "unset multiplot\n";
  const int w = static_cast<int>(cols) * 560, h = static_cast<int>(rows) * 500 + 60;
  return assemble(b, t, o, w, h);
}

}  // namespace

std::vector<std::string> figure_names() {
  return {"stride_period", "hip_stiffness", "leg_angles", "stiffness_x_angle", "battery"};
}

Figure build_figure(const json& results, const std::string& figure, const std::string& out_file,
                    const std::string& results_file) {
  const auto names = figure_names();
  if (std::find(names.begin(), names.end(), figure) == names.end())
    throw InputError("", "--figure", "got '" + figure + "', expected one of: " + join(names, ", "));
  const Output o = check_output(out_file);
  const Table t = read_table(results, figure, results_file);
  // The sweep figures: {x path, its name on the axis, note, series path, title, s -> ms, COM line}.
  static const std::map<std::string, SweepSpec> sweeps = {
      {"stride_period", {"gait.stride_period", "stride period", "", "", "Fig. 4: speed vs stride period", true, false}},
      {"hip_stiffness", {"hip.stiffness", "hip stiffness", "", "", "Fig. 6: speed vs hip stiffness", false, false}},
      {"battery",
       {"battery.x", "battery position", ", + forward of the body COM", "battery.mass",
        "Battery mass x position: speed", false, true}},
  };
  if (const auto it = sweeps.find(figure); it != sweeps.end()) return sweep_figure(t, it->second, o);
  if (figure == "leg_angles") return leg_angles_figure(t, o);
  return stiffness_x_angle_figure(t, o);
}

std::string figure_script(const json& results, const std::string& figure, const std::string& out_file,
                          const std::string& results_file) {
  return build_figure(results, figure, out_file, results_file).script;
}

std::string gnuplot_string(const std::string& s) { return gp_str(s); }

std::string gnuplot_terminal(const std::string& out_name, int width, int height) {
  return terminal(check_output(out_name), width, height);
}

namespace {
void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw InputError(p.string(), "--out", "cannot write the file");
}
}  // namespace

void run_gnuplot(const std::string& script_file, const std::string& script, const std::string& out_file) {
  namespace fs = std::filesystem;
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0)
    throw std::runtime_error("gnuplot is not on PATH (install the Debian package gnuplot-nox)");
  const fs::path path = fs::absolute(fs::path(script_file));
  const fs::path dir = path.parent_path();
  const fs::path out = fs::absolute(fs::path(out_file));
  if (!dir.empty() && !fs::is_directory(dir))
    throw std::runtime_error("cannot write '" + script_file + "': no folder '" + dir.string() + "'");
  write_text(path, script);
  std::error_code ec;
  const fs::path log = dir / (path.filename().string() + ".log");
  fs::remove(out, ec);
  const std::string cmd = "cd " + sh_quote(dir.string()) + " && gnuplot " + sh_quote(path.filename().string()) +
                          " 2> " + sh_quote(log.filename().string());
  const int rc = std::system(cmd.c_str());
  std::string err;
  {
    std::ifstream in(log, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    err = s.str();
  }
  fs::remove(log, ec);
  if (rc != 0)
    throw std::runtime_error("gnuplot failed on '" + path.string() + "' (exit status " +
                             std::to_string((rc & 0x7f) == 0 ? (rc >> 8) & 0xff : rc) + "): " + err);
  if (!fs::exists(out) || fs::file_size(out) == 0)
    throw std::runtime_error("gnuplot left no output '" + out.string() + "'" +
                             (err.empty() ? std::string() : ": " + err));
}

void render(const json& results, const std::string& figure, const std::string& out_file,
            const std::string& results_file) {
  namespace fs = std::filesystem;
  const fs::path out = fs::absolute(fs::path(out_file));
  const fs::path dir = out.parent_path();
  const std::string name = out.filename().string();
  // The script names the output by its file name only and runs in its folder, so the folder can
  // be moved and the script rerun there.
  // The output folder is the user's choice: a missing or read-only one is bad input (exit 2).
  if (!dir.empty() && !fs::is_directory(dir))
    throw InputError(out_file, "--out", "cannot write: no folder '" + dir.string() + "'");
  if (!dir.empty() && ::access(dir.c_str(), W_OK) != 0)
    throw InputError(out_file, "--out", "cannot write into the folder '" + dir.string() + "': " + std::strerror(errno));
  const Figure fig = build_figure(results, figure, name, results_file);
  write_text(dir / (name + ".dat"), fig.data);
  run_gnuplot((dir / (name + ".gp")).string(), fig.script, out.string());
}

}  // namespace sprawl::plot
