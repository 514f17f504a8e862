// The figures of `sprawl plot` (report/plot.h): the gnuplot scripts built from small synthetic result
// tables, the PNG and SVG files gnuplot renders from them, and the messages for bad input.
// Links the library sprawl_report (report/plot.cpp) and uses only its public header.
#include "report/plot.h"
#include "report/figures.h"
#include "common/files.h"
#include "core/error.h"

#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

// ---- helpers --------------------------------------------------------------------------------------

// A results.json as doe/results.cpp writes it: columns (meta, factors, meta, responses) and rows.
class Results {
 public:
  explicit Results(const std::string& name) {
    study_ = {{"name", name}, {"factors", json::array()}, {"replicates", 1}};
  }
  Results& factor(const std::string& path, const std::string& unit) {
    factors_.push_back({path, unit});
    study_["factors"].push_back({{"path", path}, {"unit", unit}});
    return *this;
  }
  // `f`: factor values in the order declared; speed etc. NaN = null.
  Results& run(const std::vector<double>& f, const std::string& status, double speed, double smin, double smax, json p1,
               int replicate = 0) {
    json r = {{"run_index", rows_.size()}, {"replicate", replicate}};
    for (std::size_t i = 0; i < factors_.size(); ++i) r[factors_[i].first] = f.at(i);
    r["seed"] = 1000 + rows_.size();
    r["status"] = status;
    r["failure_reason"] = status == "ok" ? "" : "synthetic " + status;
    auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
    r["speed"] = num(speed);
    r["speed_min"] = num(smin);
    r["speed_max"] = num(smax);
    r["period1"] = p1;
    rows_.push_back(r);
    return *this;
  }
  Results& ok(const std::vector<double>& f, double speed, int replicate = 0) {
    return run(f, "ok", speed, speed, speed, true, replicate);
  }
  json get() const {
    json cols = json::array({{{"name", "run_index"}, {"unit", "-"}, {"role", "meta"}},
                             {{"name", "replicate"}, {"unit", "-"}, {"role", "meta"}}});
    for (const auto& [p, u] : factors_) cols.push_back({{"name", p}, {"unit", u}, {"role", "factor"}});
    for (const char* m : {"seed", "status", "failure_reason"})
      cols.push_back({{"name", m}, {"unit", ""}, {"role", "meta"}});
    for (const char* r : {"speed", "speed_min", "speed_max"})
      cols.push_back({{"name", r}, {"unit", "m/s"}, {"role", "response"}});
    cols.push_back({{"name", "period1"}, {"unit", "-"}, {"role", "response"}});
    return {{"schema_version", 1}, {"study", study_}, {"columns", cols}, {"rows", rows_}};
  }

 private:
  json study_;
  std::vector<std::pair<std::string, std::string>> factors_;
  json rows_ = json::array();
};

const double kNaN = std::numeric_limits<double>::quiet_NaN();

// The lines of datablock $name in a script ("$name << EOD" ... "EOD"); empty if absent.
std::vector<std::string> block(const std::string& script, const std::string& name) {
  std::vector<std::string> lines;
  const std::string head = "$" + name + " << EOD\n";
  const auto at = script.find(head);
  if (at == std::string::npos) return lines;
  std::istringstream in(script.substr(at + head.size()));
  for (std::string l; std::getline(in, l) && l != "EOD";) lines.push_back(l);
  return lines;
}

std::vector<double> numbers(const std::string& line) {
  std::istringstream in(line.substr(0, line.find('#')));
  std::vector<double> v;
  for (std::string tok; in >> tok;) v.push_back(tok == "NaN" ? kNaN : std::stod(tok));
  return v;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const sprawl::InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not an InputError: ") + e.what();
  }
  return "no exception";
}

bool have_gnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

// tests/common/files.h's scratch directory, giving paths as std::filesystem::path.
class TempDir : public sprawl::test::ScratchDir {
 public:
  TempDir() : sprawl::test::ScratchDir("sprawl_plot") {}
  std::filesystem::path operator/(const std::string& n) const { return std::filesystem::path(str()) / n; }
};

std::string read(const std::filesystem::path& p) { return sprawl::test::read_file(p.string()); }

// The PATH variable replaced for one scope.
class PathOverride {
 public:
  explicit PathOverride(const std::string& path) : old_(std::getenv("PATH") ? std::getenv("PATH") : "") {
    ::setenv("PATH", path.c_str(), 1);
  }
  ~PathOverride() { ::setenv("PATH", old_.c_str(), 1); }

 private:
  std::string old_;
};

// ---- the grid of Fig. 7 -----------------------------------------------------------------------------

// 3 x 3 grid of intersection points. Column x = -0.02: unstable, no speed (3 cells). (0, 0.11):
// failed. (0.02, 0.08): not period-1, speed 0.4 in [0.3, 0.5]. Fastest: (0.02, 0.05) at 0.6 m/s.
// Stable: 5 points.
json leg_grid() {
  Results r("legs_3x3");
  r.factor("legs.intersection.x", "m").factor("legs.intersection.z", "m");
  for (double z : {0.05, 0.08, 0.11}) r.run({-0.02, z}, "unstable", kNaN, kNaN, kNaN, false);
  r.ok({0.0, 0.05}, 0.45).ok({0.0, 0.08}, 0.5).run({0.0, 0.11}, "failed", kNaN, kNaN, kNaN, nullptr);
  r.ok({0.02, 0.05}, 0.6).run({0.02, 0.08}, "ok", 0.4, 0.3, 0.5, false).ok({0.02, 0.11}, 0.3);
  return r.get();
}

TEST(PlotLegAngles, TwoCirclesPerStablePointShadedUnstableCellsAndTheFastestPoint) {
  const auto fig = sprawl::plot::build_figure(leg_grid(), "leg_angles", "figs/legs.png");
  const std::string& s = fig.script;
  const auto circles = block(s, "circles");
  EXPECT_EQ(circles.size(), 2u * 5u) << "two circles per stable point";
  EXPECT_EQ(block(s, "unstable").size(), 3u);
  EXPECT_EQ(block(s, "failed").size(), 1u);
  EXPECT_EQ(block(s, "grid").size(), 9u);

  // The non-period-1 point: two different radii, in proportion to speed_min and speed_max.
  std::vector<std::vector<double>> at_p;
  for (const auto& l : circles) {
    const auto v = numbers(l);
    if (v[0] == 0.02 && v[1] == 0.08) at_p.push_back(v);
  }
  ASSERT_EQ(at_p.size(), 2u);
  EXPECT_DOUBLE_EQ(at_p[0][3], 0.3);
  EXPECT_DOUBLE_EQ(at_p[1][3], 0.5);
  EXPECT_NEAR(at_p[1][2] / at_p[0][2], 0.5 / 0.3, 1e-6);
  EXPECT_EQ(at_p[0][5], 0);  // period1 false
  // Every radius is proportional to its speed with one factor, and the largest circle fits its cell.
  double k = 0, rmax = 0;
  for (const auto& l : circles) {
    const auto v = numbers(l);
    if (k == 0) k = v[2] / v[3];
    EXPECT_NEAR(v[2] / v[3], k, 1e-9) << l;
    rmax = std::max(rmax, v[2]);
  }
  EXPECT_LE(rmax, 0.5 * 0.02) << "circles overlap their neighbours";

  // Unstable cells are the column x = -0.02, each one grid spacing wide.
  for (const auto& l : block(s, "unstable")) {
    const auto v = numbers(l);
    EXPECT_DOUBLE_EQ(v[0], -0.02) << l;
    EXPECT_NEAR(v[3] - v[2], 0.02, 1e-12) << l;
  }
  ASSERT_EQ(block(s, "fastest").size(), 1u);
  EXPECT_EQ(numbers(block(s, "fastest")[0]), (std::vector<double>{0.02, 0.05, 0.6}));
  // The lines of action run from the three hips to the fastest point.
  const auto lines = block(s, "lines_of_action");
  ASSERT_EQ(lines.size(), 3u);
  std::vector<double> hips;
  for (const auto& l : lines) {
    const auto v = numbers(l);
    hips.push_back(v[0]);
    EXPECT_NEAR(v[0] + v[2], 0.02, 1e-12);
    EXPECT_NEAR(v[1] + v[3], 0.05, 1e-12);
  }
  EXPECT_THAT(hips, ::testing::UnorderedElementsAre(-0.055, 0.0, 0.055));
  // Feet below the hip plane, 0.065 m from the hips, on the line of action.
  for (const auto& l : block(s, "legs")) {
    const auto v = numbers(l);
    EXPECT_LT(v[3], 0) << l;
    EXPECT_NEAR(std::hypot(v[2], v[3]), 0.065, 1e-9) << l;
  }
  EXPECT_THAT(s, HasSubstr("rect from -0.08,0 to 0.08,0.03")) << "the body outline";
  EXPECT_THAT(s, HasSubstr("pngcairo"));
  EXPECT_THAT(s, HasSubstr("set output \"figs/legs.png\""));
  EXPECT_THAT(s, HasSubstr("legs_3x3")) << "the title names the study";
  EXPECT_THAT(s, HasSubstr("set size ratio -1")) << "equal axes: circles are round, angles true";
  EXPECT_THAT(s, HasSubstr("set xlabel \"intersection x  [m]"));
  // The data file holds the same blocks.
  EXPECT_THAT(fig.data, HasSubstr("# index 0: hips"));
  EXPECT_THAT(fig.data, HasSubstr(circles.front() + "\n"));
}

TEST(PlotLegAngles, ReplicatesPoolIntoOnePointUnstableIfAnyRunIs) {
  Results r("reps");
  r.factor("legs.intersection.x", "m").factor("legs.intersection.z", "m");
  r.ok({0.0, 0.1}, 0.5, 0).ok({0.0, 0.1}, 0.7, 1);                                     // stable, min 0.5 max 0.7
  r.ok({0.02, 0.1}, 0.9, 0).run({0.02, 0.1}, "unstable", kNaN, kNaN, kNaN, false, 1);  // unstable cell
  const std::string s = sprawl::plot::figure_script(r.get(), "leg_angles", "x.svg");
  const auto circles = block(s, "circles");
  ASSERT_EQ(circles.size(), 2u);
  EXPECT_DOUBLE_EQ(numbers(circles[0])[3], 0.5);
  EXPECT_DOUBLE_EQ(numbers(circles[1])[3], 0.7);
  EXPECT_EQ(block(s, "unstable").size(), 1u);
  EXPECT_EQ(numbers(block(s, "fastest").at(0)), (std::vector<double>{0.0, 0.1, 0.6})) << "mean of the ok runs";
  EXPECT_THAT(s, HasSubstr("set terminal svg"));
  EXPECT_THAT(s, Not(HasSubstr("pngcairo")));
  EXPECT_THAT(s, HasSubstr("set output \"x.svg\""));
}

// ---- sweeps (Figs. 4, 6, battery) ---------------------------------------------------------------

TEST(PlotStridePeriod, MeansWithMinMaxOverReplicatesFailuresAtZeroAndTheMaximum) {
  Results r("stride_sweep");
  r.factor("gait.stride_period", "s");
  r.ok({0.10}, 0.50, 0).ok({0.13}, 0.70, 0).ok({0.16}, 0.60, 0);
  r.ok({0.10}, 0.54, 1).ok({0.13}, 0.74, 1).run({0.16}, "unstable", kNaN, kNaN, kNaN, false, 1);
  r.run({0.10}, "timeout", 0.2, kNaN, kNaN, nullptr, 2).ok({0.13}, 0.72, 2).ok({0.16}, 0.62, 2);
  const std::string s = sprawl::plot::figure_script(r.get(), "stride_period", "out/fig4.png");
  const auto mean = block(s, "series0");
  ASSERT_EQ(mean.size(), 3u);
  const auto p100 = numbers(mean[0]), p130 = numbers(mean[1]), p160 = numbers(mean[2]);
  EXPECT_DOUBLE_EQ(p100[0], 100) << "stride period in ms";
  EXPECT_NEAR(p100[1], 0.52, 1e-12);
  EXPECT_DOUBLE_EQ(p100[2], 0.50);
  EXPECT_DOUBLE_EQ(p100[3], 0.54);
  EXPECT_EQ(p100[4], 2) << "ok runs";
  EXPECT_EQ(p100[5], 3) << "runs";
  EXPECT_NEAR(p130[1], 0.72, 1e-12);
  EXPECT_NEAR(p160[1], 0.61, 1e-12) << "the unstable run is not averaged in";
  const auto unstable = block(s, "unstable");
  ASSERT_EQ(unstable.size(), 1u);
  EXPECT_DOUBLE_EQ(numbers(unstable[0])[0], 160);
  EXPECT_DOUBLE_EQ(numbers(unstable[0])[1], 0) << "no speed: shown at 0";
  const auto failed = block(s, "failed");
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_DOUBLE_EQ(numbers(failed[0])[1], 0.2) << "at its recorded speed";
  ASSERT_EQ(block(s, "maximum").size(), 1u);
  EXPECT_DOUBLE_EQ(numbers(block(s, "maximum")[0])[0], 130);
  EXPECT_NEAR(numbers(block(s, "maximum")[0])[1], 0.72, 1e-12);
  EXPECT_THAT(s, HasSubstr("with yerrorlines"));
  EXPECT_THAT(s, HasSubstr("stride period [ms]"));
  EXPECT_THAT(s, HasSubstr("speed [m/s]"));
  EXPECT_THAT(s, HasSubstr("max 0.72 m/s at 130 ms"));
  EXPECT_THAT(s, HasSubstr("stride_sweep"));
  EXPECT_THAT(s, HasSubstr("set output \"out/fig4.png\""));
}

TEST(PlotHipStiffness, OneRunPerPointDrawsLinesWithoutErrorBars) {
  Results r("hips");
  r.factor("hip.stiffness", "N*m/rad");
  r.ok({0.05}, 0.6).ok({0.094}, 0.8).ok({0.25}, 0.4);
  r.run({0.30}, "ok", 0.35, 0.3, 0.4, false);
  const std::string s = sprawl::plot::figure_script(r.get(), "hip_stiffness", "k.png");
  EXPECT_EQ(block(s, "series0").size(), 4u);
  EXPECT_EQ(numbers(block(s, "maximum").at(0)), (std::vector<double>{0.094, 0.8}));
  EXPECT_THAT(s, HasSubstr("with linespoints"));
  EXPECT_THAT(s, Not(HasSubstr("yerrorlines")));
  EXPECT_THAT(s, HasSubstr("hip stiffness [N*m/rad]"));
  ASSERT_EQ(block(s, "not_period1").size(), 1u);
  EXPECT_DOUBLE_EQ(numbers(block(s, "not_period1")[0])[0], 0.30);
  EXPECT_TRUE(block(s, "unstable").empty());
  EXPECT_THAT(s, Not(HasSubstr("$unstable using"))) << "no empty clause";
}

TEST(PlotBattery, OneLinePerMassLevel) {
  Results r("battery");
  r.factor("battery.mass", "kg").factor("battery.x", "m");
  for (double m : {0.02, 0.10})
    for (double x : {-0.10, 0.0, 0.03}) r.ok({m, x}, 0.8 - 2 * m - x * x * 10);
  const std::string s = sprawl::plot::figure_script(r.get(), "battery", "b.png");
  ASSERT_EQ(block(s, "series0").size(), 3u);
  ASSERT_EQ(block(s, "series1").size(), 3u);
  EXPECT_TRUE(block(s, "series2").empty());
  EXPECT_NEAR(numbers(block(s, "series1")[1])[1], 0.8 - 0.2, 1e-12) << "mass 0.10 at x = 0";
  EXPECT_THAT(s, HasSubstr("battery.mass = 0.02 kg"));
  EXPECT_THAT(s, HasSubstr("battery.mass = 0.1 kg"));
  EXPECT_EQ(numbers(block(s, "maximum").at(0)), (std::vector<double>{0.0, 0.76}));
  EXPECT_THAT(s, HasSubstr("max 0.76 m/s at 0 m\\nbattery.mass = 0.02 kg")) << "the label names the line";
  EXPECT_THAT(s, HasSubstr("body COM"));
  EXPECT_THAT(s, HasSubstr("battery position [m]"));
}

TEST(PlotStridePeriod, AnotherVaryingFactorBecomesOneLinePerLevel) {
  Results r("two");
  r.factor("gait.stride_period", "s").factor("hip.stiffness", "N*m/rad");
  for (double k : {0.05, 0.1, 0.2})
    for (double T : {0.1, 0.13}) r.ok({T, k}, T + k);
  const std::string s = sprawl::plot::figure_script(r.get(), "stride_period", "t.png");
  EXPECT_EQ(block(s, "series2").size(), 2u);
  EXPECT_THAT(s, HasSubstr("hip.stiffness = 0.2 N*m/rad"));
}

// ---- Fig. 8 ------------------------------------------------------------------------------------

json stiffness_grid(const std::vector<double>& ks) {
  Results r("k_x_angle");
  r.factor("hip.stiffness", "N*m/rad").factor("legs.intersection.x", "m").factor("legs.intersection.z", "m");
  for (double k : ks)
    for (double x : {0.0, 0.02})
      for (double z : {0.06, 0.1}) {
        // the stiffest level has x = 0 unstable; the level 0.1 is the fastest; (0.02, 0.1) is not period-1
        if (k >= 0.25 && x == 0.0)
          r.run({k, x, z}, "unstable", kNaN, kNaN, kNaN, false);
        else if (x == 0.02 && z == 0.1)
          r.run({k, x, z}, "ok", 0.3, 0.2, 0.4, false);
        else
          r.ok({k, x, z}, 0.5 - std::abs(k - 0.1) + z);
      }
  return r.get();
}

TEST(PlotStiffnessXAngle, OnePanelPerLevelPeakSpeedAndStableFraction) {
  const std::string s = sprawl::plot::figure_script(stiffness_grid({0.05, 0.1, 0.25}), "stiffness_x_angle", "f8.png");
  EXPECT_THAT(s, HasSubstr("set multiplot layout 2,3"));
  for (int p = 0; p < 3; ++p) EXPECT_EQ(block(s, "grid_" + std::to_string(p)).size(), 4u) << p;
  EXPECT_TRUE(block(s, "grid_3").empty());
  EXPECT_EQ(block(s, "circles_0").size(), 8u);
  EXPECT_EQ(block(s, "circles_2").size(), 4u) << "two stable points at the stiffest level";
  EXPECT_EQ(block(s, "unstable_2").size(), 2u);
  EXPECT_TRUE(block(s, "unstable_0").empty());
  const auto peak = block(s, "peak_speed");
  ASSERT_EQ(peak.size(), 3u);
  EXPECT_NEAR(numbers(peak[0])[1], 0.5 - 0.05 + 0.1, 1e-12);
  EXPECT_NEAR(numbers(peak[1])[1], 0.6, 1e-12);
  EXPECT_NEAR(numbers(peak[2])[1], 0.5 - 0.15 + 0.06, 1e-12)
      << "only (0.02, 0.06) and the not-period-1 point are stable";
  EXPECT_EQ(numbers(block(s, "peak_maximum").at(0)), (std::vector<double>{0.1, 0.6}));
  const auto frac = block(s, "stable_fraction");
  ASSERT_EQ(frac.size(), 3u);
  EXPECT_EQ(numbers(frac[0]), (std::vector<double>{0.05, 75, 100})) << "3 of 4 stable and period-1, 4 of 4 stable";
  EXPECT_EQ(numbers(frac[2]), (std::vector<double>{0.25, 25, 50}));
  EXPECT_THAT(s, HasSubstr("(a) hip.stiffness = 0.05 N*m/rad (softest)"));
  EXPECT_THAT(s, HasSubstr("(b) hip.stiffness = 0.1 N*m/rad (fastest)"));
  EXPECT_THAT(s, HasSubstr("(c) hip.stiffness = 0.25 N*m/rad (stiffest)"));
  EXPECT_THAT(s, HasSubstr("(d) peak stable speed"));
  EXPECT_THAT(s, HasSubstr("(e) configurations running stably"));
  // All panels share one circle scale: radius / speed is the same everywhere.
  double k = 0;
  for (int p = 0; p < 3; ++p)
    for (const auto& l : block(s, "circles_" + std::to_string(p))) {
      const auto v = numbers(l);
      if (k == 0) k = v[2] / v[3];
      EXPECT_NEAR(v[2] / v[3], k, 1e-9);
    }
}

TEST(PlotStiffnessXAngle, AtMostSixPanelsKeepingSoftestFastestAndStiffest) {
  const std::string s = sprawl::plot::figure_script(
      stiffness_grid({0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.1, 0.15, 0.25}), "stiffness_x_angle", "f.png");
  EXPECT_FALSE(block(s, "grid_5").empty());
  EXPECT_TRUE(block(s, "grid_6").empty());
  EXPECT_THAT(s, HasSubstr("hip.stiffness = 0.02 N*m/rad (softest)"));
  EXPECT_THAT(s, HasSubstr("hip.stiffness = 0.1 N*m/rad (fastest)"));
  EXPECT_THAT(s, HasSubstr("hip.stiffness = 0.25 N*m/rad (stiffest)"));
  EXPECT_EQ(block(s, "peak_speed").size(), 9u) << "panel (d) has every level";
}

// ---- bad input --------------------------------------------------------------------------------------

TEST(PlotErrors, UnknownFigureListsTheValidNames) {
  const std::string m = message_of([] { sprawl::plot::figure_script(leg_grid(), "fig9", "a.png"); });
  EXPECT_THAT(m, HasSubstr("'fig9'"));
  for (const auto& n : sprawl::plot::figure_names()) EXPECT_THAT(m, HasSubstr(n));
  EXPECT_EQ(sprawl::plot::figure_names().size(), 5u);
}

TEST(PlotErrors, MissingFactorIsNamedWithTheFactorsTheResultsHave) {
  Results r("only_stride");
  r.factor("gait.stride_period", "s").ok({0.1}, 0.5);
  const std::string m =
      message_of([&] { sprawl::plot::figure_script(r.get(), "leg_angles", "a.png", "runs/results.json"); });
  EXPECT_THAT(m, HasSubstr("runs/results.json"));
  EXPECT_THAT(m, HasSubstr("'legs.intersection.x'"));
  EXPECT_THAT(m, HasSubstr("gait.stride_period"));
  const std::string m2 = message_of([&] { sprawl::plot::figure_script(r.get(), "battery", "a.png"); });
  EXPECT_THAT(m2, HasSubstr("'battery.x'"));
  const std::string m3 = message_of([&] { sprawl::plot::figure_script(leg_grid(), "stiffness_x_angle", "a.png"); });
  EXPECT_THAT(m3, HasSubstr("'hip.stiffness'"));
}

TEST(PlotErrors, MissingSpeedResponseIsNamed) {
  json j = leg_grid();
  json cols = json::array();
  for (const auto& c : j["columns"])
    if (c["name"] != "speed") cols.push_back(c);
  j["columns"] = cols;
  const std::string m = message_of([&] { sprawl::plot::figure_script(j, "leg_angles", "a.png"); });
  EXPECT_THAT(m, HasSubstr("response 'speed'"));
  EXPECT_THAT(m, HasSubstr("speed_min"));
}

TEST(PlotErrors, UnsupportedOutputExtension) {
  for (const char* out : {"fig.jpg", "fig", "fig.png.txt", ".png"}) {
    const std::string m = message_of([&] { sprawl::plot::figure_script(leg_grid(), "leg_angles", out); });
    EXPECT_THAT(m, HasSubstr("--out")) << out;
    EXPECT_THAT(m, HasSubstr(".png or .svg")) << out;
  }
  EXPECT_EQ(message_of([] { sprawl::plot::figure_script(leg_grid(), "leg_angles", "FIG.PNG"); }), "no exception");
}

TEST(PlotErrors, GridWithAnotherVaryingFactorPointsToFigure8) {
  const std::string m = message_of([] {
    sprawl::plot::figure_script(stiffness_grid({0.05, 0.1}), "leg_angles", "a.png");
  });
  EXPECT_THAT(m, HasSubstr("hip.stiffness"));
  EXPECT_THAT(m, HasSubstr("stiffness_x_angle"));
}

TEST(PlotErrors, MalformedResults) {
  EXPECT_THAT(message_of([] { sprawl::plot::figure_script(json::array(), "leg_angles", "a.png"); }),
              HasSubstr("results table"));
  json j = leg_grid();
  j.erase("rows");
  EXPECT_THAT(message_of([&] { sprawl::plot::figure_script(j, "leg_angles", "a.png"); }), HasSubstr("key 'rows'"));
  j = leg_grid();
  j["rows"] = json::array();
  EXPECT_THAT(message_of([&] { sprawl::plot::figure_script(j, "leg_angles", "a.png"); }), HasSubstr("no runs"));
  j = leg_grid();
  j["rows"][0]["legs.intersection.x"] = "left";
  EXPECT_THAT(message_of([&] { sprawl::plot::figure_script(j, "leg_angles", "a.png"); }),
              HasSubstr("rows[0].legs.intersection.x"));
}

// ---- rendering with gnuplot -------------------------------------------------------------------

TEST(PlotRender, WritesANonEmptyPngWithItsScriptAndData) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not on PATH";
  TempDir dir;
  std::filesystem::create_directories(dir / "my figs");
  for (const auto& [figure, results] : std::vector<std::pair<std::string, json>>{
           {"leg_angles", leg_grid()}, {"stiffness_x_angle", stiffness_grid({0.05, 0.1, 0.25})}}) {
    const auto out = dir / ("my figs/" + figure + ".png");
    sprawl::plot::render(results, figure, out.string());
    const std::string png = read(out);
    ASSERT_GT(png.size(), 1000u) << figure;
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << figure;
    EXPECT_THAT(read(out.string() + ".gp"), HasSubstr("set output \"" + figure + ".png\""))
        << "rerunnable in its folder";
    EXPECT_THAT(read(out.string() + ".dat"), HasSubstr("# index 0:"));
    EXPECT_FALSE(std::filesystem::exists(out.string() + ".gnuplot.log"));
  }
}

TEST(PlotRender, WritesAnSvg) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not on PATH";
  TempDir dir;
  Results r("svg");
  r.factor("gait.stride_period", "s").ok({0.1}, 0.5).ok({0.13}, 0.7).run({0.16}, "unstable", kNaN, kNaN, kNaN, false);
  const auto out = dir / "fig4.svg";
  sprawl::plot::render(r.get(), "stride_period", out.string());
  const std::string svg = read(out);
  EXPECT_TRUE(svg.rfind("<?xml", 0) == 0 || svg.find("<svg") != std::string::npos) << svg.substr(0, 200);
  EXPECT_THAT(svg, HasSubstr("stride period"));
}

TEST(PlotRender, GnuplotMissingFromPathIsARuntimeError) {
  TempDir dir;
  std::filesystem::create_directories(dir / "empty");
  PathOverride path((dir / "empty").string());
  try {
    sprawl::plot::render(leg_grid(), "leg_angles", (dir / "x.png").string());
    FAIL() << "no exception";
  } catch (const sprawl::InputError&) {
    FAIL() << "an InputError";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("gnuplot"));
    EXPECT_THAT(e.what(), HasSubstr("PATH"));
  }
}

TEST(PlotRender, GnuplotFailureCarriesItsStderr) {
  TempDir dir;
  std::filesystem::create_directories(dir / "bin");
  const auto fake = dir / "bin/gnuplot";
  std::ofstream(fake) << "#!/bin/sh\necho 'line 3: unknown terminal' >&2\nexit 1\n";
  std::filesystem::permissions(fake, std::filesystem::perms::owner_all);
  PathOverride path((dir / "bin").string() + ":/usr/bin:/bin");
  try {
    sprawl::plot::render(leg_grid(), "leg_angles", (dir / "x.png").string());
    FAIL() << "no exception";
  } catch (const sprawl::InputError&) {
    FAIL() << "an InputError";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("line 3: unknown terminal"));
  }
}

TEST(PlotRender, BadInputIsAnInputErrorBeforeGnuplotRuns) {
  TempDir dir;
  EXPECT_THAT(message_of([&] { sprawl::plot::render(leg_grid(), "nope", (dir / "x.png").string()); }),
              HasSubstr("stride_period"));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png.gp"));
}

// optimize's convergence figure (report/figures.h): a dashed divider after each SCREEN+ phase, in
// the history's order: screen (start -1), surrogate (-2), edge (-3), then the local searches.
TEST(ConvergenceFigure, ADividerAfterEachPhaseIncludingTheEdgePhase) {
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot is not on PATH";
  const auto rows = [](int screen, int surrogate, int edge, int local) {
    nlohmann::ordered_json r = nlohmann::ordered_json::array();
    int k = 0;
    for (const auto& [start, n] :
         std::vector<std::pair<int, int>>{{-1, screen}, {-2, surrogate}, {-3, edge}, {0, local}})
      for (int j = 0; j < n; ++j) r.push_back({{"start", start}, {"objective", 0.1 * ++k}, {"feasible", true}});
    return r;
  };
  const auto script = [&](int screen, int surrogate, int edge, int local) {
    TempDir dir;
    EXPECT_TRUE(sprawl::plot::convergence_figure(rows(screen, surrogate, edge, local), {"t", "SCREEN+LN_COBYLA", "s"},
                                                 dir.str()));
    return read(dir / "convergence.gp");
  };
  // Screen 4, surrogate 3, edge 2, local 11: lines at 3.5, 6.5 and 8.5.
  const std::string all = script(4, 3, 2, 11);
  EXPECT_THAT(all, HasSubstr("\"screen | surrogate\" at 3.5,"));
  EXPECT_THAT(all, HasSubstr("\"surrogate | edge\" at 6.5,"));
  EXPECT_THAT(all, HasSubstr("\"edge | local searches\" at 8.5,"));
  EXPECT_THAT(all, Not(HasSubstr("surrogate | local searches")));
  // No surrogate: screen | edge, then edge | local searches.
  const std::string no_surrogate = script(4, 0, 2, 4);
  EXPECT_THAT(no_surrogate, HasSubstr("\"screen | edge\" at 3.5,"));
  EXPECT_THAT(no_surrogate, HasSubstr("\"edge | local searches\" at 5.5,"));
  // Without an edge phase the dividers are as before it.
  const std::string no_edge = script(4, 3, 0, 3);
  EXPECT_THAT(no_edge, HasSubstr("\"surrogate | local searches\" at 6.5,"));
  EXPECT_THAT(no_edge, Not(HasSubstr("edge |")));
  EXPECT_THAT(script(4, 0, 0, 4), HasSubstr("\"screen | local searches\" at 3.5,"));
}

}  // namespace
