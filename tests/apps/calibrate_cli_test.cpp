// sprawl calibrate end to end on a tiny spec (2 LHS points, 1 refinement step, 0.5 s runs): the
// result names the best point and its terms, best_design.json is a design `sprawl simulate` runs,
// and --score gives J of one design without a search.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/apps/cli_util.h"

namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(CalibrateCli, TinySpecWritesARunnableBestDesignAndScores) {
  std::string tmpl = ::testing::TempDir() + "sprawl_calibrate_cli_XXXXXX";
  const std::string dir = mkdtemp(tmpl.data());
  const std::string src = SPRAWL_SOURCE_DIR;
  const std::string spec = dir + "/tiny.json";
  std::ofstream(spec)
      << R"({"name": "tiny", "base": {"design": ")" << src
      << R"(/data/designs/sprawlita_tubing_drag.json", "set": {"simulation.transient": 0.1}, "duration": 0.5},
    "variants": [{"name": "tubing_drag", "set": {"extensions.hip_tubing_drag.enabled": true}}],
    "parameters": [{"path": "tether.c", "unit": "N*s/m", "bounds": [0.1, 0.5]}],
    "table2": {"measured": ")"
      << src << R"(/data/measured/paper_table2.json", "experiment": "table2_model"},
    "shape_periods": {"in_band": [0.1, 0.16], "out_of_band": [0.09]},
    "weights": {"speed_scale": 0.01, "speed_min": 0.42, "period1": 3.0, "period1_margin": 0.025, "band_drop": 0.05},
    "lhs": {"samples": 2, "seed": 3}, "refine": {"starts": 1, "max_evaluations": 1, "initial_step": 0.1}})";
  const auto r = sprawl::test::run_cli_timed("calibrate " + spec + " --out " + dir + "/out --jobs 2 2>&1", 120);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("sprawl calibrate: lhs tubing_drag: 2/2 points"), std::string::npos) << r.out;
  const nlohmann::json res = nlohmann::json::parse(slurp(dir + "/out/result.json"));
  // 2 LHS points, 1 Nelder-Mead evaluation, the best once more.
  ASSERT_EQ(res["evaluations"].size(), 4u);
  const nlohmann::json& best = res["best"];
  double sum = 0;
  for (const auto& [k, v] : best["terms"].items()) sum += v.is_number() ? v.get<double>() : INFINITY;
  if (best["J"].is_number()) {
    EXPECT_DOUBLE_EQ(best["J"].get<double>(), sum);
  }
  EXPECT_EQ(best["seeds"].size(), 4u);  // 130 ms and the three shape periods
  const double c = best["x"]["tether.c"].get<double>();
  EXPECT_GE(c, 0.1);
  EXPECT_LE(c, 0.5);

  // The best design runs, and it is the point found: its tether.c and the tubing drag switched on.
  const nlohmann::json design = nlohmann::json::parse(slurp(dir + "/out/best_design.json"));
  EXPECT_EQ(design["tether"]["c"].get<double>(), c);
  EXPECT_EQ(design["extensions"]["hip_tubing_drag"]["enabled"], true);
  const auto sim = sprawl::test::run_cli_timed("simulate " + dir + "/out/best_design.json 2>/dev/null", 60);
  ASSERT_EQ(sim.code, 0);
  const nlohmann::json summary = nlohmann::json::parse(sim.out);
  EXPECT_EQ(summary["status"], best["at_ref"]["status"]);
  if (summary["status"] == "ok") {
    EXPECT_EQ(summary["speed"], best["at_ref"]["speed"]);
  }

  // --score of the best design gives the best point's J again (the same runs).
  const auto sc = sprawl::test::run_cli_timed(
      "calibrate " + spec + " --score " + dir + "/out/best_design.json --out " + dir + "/score --quiet", 60);
  ASSERT_EQ(sc.code, 0) << sc.out;
  const nlohmann::json scored = nlohmann::json::parse(slurp(dir + "/score/score.json"));
  EXPECT_EQ(scored["terms"], best["terms"]);
  fs::remove_all(dir);
}

// The optional terms of identify/calibrate.h are off unless a spec names them: the committed
// stage-4 spec keeps its hash and the tubing-drag design (data/designs/sprawlita_tubing_drag.json,
// the default until 2026-12-20) its J (6.2549 on 2026-12-17, before they existed;
// docs/calibration.md "Stage 4"), with the same five terms.
TEST(CalibrateCli, JointSpecKeepsItsHashAndJ) {
  std::string tmpl = ::testing::TempDir() + "sprawl_calibrate_joint_XXXXXX";
  const std::string dir = mkdtemp(tmpl.data());
  const std::string src = SPRAWL_SOURCE_DIR;
  const auto r = sprawl::test::run_cli_timed("calibrate " + src + "/data/calibration/joint.json --score " + src +
                                                 "/data/designs/sprawlita_tubing_drag.json --out " + dir + " --quiet",
                                             120);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json s = nlohmann::json::parse(slurp(dir + "/score.json"));
  EXPECT_EQ(s["hash"], "79c0318ba2946888");
  EXPECT_NEAR(s["J"].get<double>(), 6.2549, 1e-3);
  std::vector<std::string> keys;
  for (const auto& [k, v] : s["terms"].items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"failed", "level", "misfit_t3", "period1", "shape"}));
  EXPECT_FALSE(s.contains("no_failure_status"));
  fs::remove_all(dir);
}

}  // namespace
