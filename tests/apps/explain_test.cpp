// `sprawl explain` on the simulator with an effect hidden in synthetic data (docs/explain.md,
// "Hidden-effect tests"): data synthesized by `sprawl synth` from the calibrated Table 2 design
// plus one candidate at a realistic magnitude with 2 % noise; explain from that design must name
// the candidate, fit its parameter within 25 % and at least halve the held-out cost. Short runs
// (1.6 s, three stride periods) keep each case near half a minute on two cores.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/apps/cli_util.h"

namespace {

namespace fs = std::filesystem;
using sprawl::test::run_cli;

const std::string kDesign = std::string(SPRAWL_SOURCE_DIR) + "/data/designs/sprawlita_table2_fit.json";
const std::string kShort = " --set simulation.duration=1.6 --set simulation.transient=0.6";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sprawl_explain_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  std::ofstream(d / "experiments.json") << R"({"name": "hidden", "experiments": [
      {"id": "T100", "conditions": {"gait.stride_period": 0.10}},
      {"id": "T130", "conditions": {"gait.stride_period": 0.13}},
      {"id": "T160", "conditions": {"gait.stride_period": 0.16}}],
    "observables": ["speed", "delta_com_z", "delta_theta_front", "delta_theta_middle", "delta_theta_rear",
                    "delta_pitch", "mean_pitch"],
    "simulation": {"duration": 1.6, "transient": 0.6}})";
  return d;
}

nlohmann::json hide_and_explain(const std::string& name, const std::string& truth_sets,
                                const std::string& explain_args) {
  const fs::path d = scratch(name);
  const auto synth =
      run_cli("synth " + kDesign + " " + truth_sets + " --experiments " + (d / "experiments.json").string() +
              " --noise 0.02 --seed 3 --out " + (d / "measured.json").string() + " 2>&1");
  EXPECT_EQ(synth.code, 0) << synth.out;
  const auto ex = run_cli("explain " + kDesign + kShort + " --measured " + (d / "measured.json").string() + " --out " +
                          (d / "report.json").string() + " " + explain_args + " 2>/dev/null");
  EXPECT_EQ(ex.code, 0) << ex.out;
  std::ifstream in(d / "report.json");
  nlohmann::json r = nlohmann::json::parse(in);
  r["__dir"] = d.string();
  r["__stdout"] = ex.out;
  return r;
}

void expect_found(const nlohmann::json& r, const std::string& id, const std::string& param, double truth) {
  ASSERT_EQ(r["cause"], id) << r["__stdout"].get<std::string>();
  const std::string path = "extensions." + id + "." + param;
  ASSERT_TRUE(r["extended_sets"].contains(path)) << r["extended_sets"].dump();
  EXPECT_NEAR(r["extended_sets"][path].get<double>(), truth, 0.25 * std::abs(truth)) << path;
  EXPECT_GE(r["gain"]["reduction"].get<double>(), 0.5) << r["gain"].dump();
  EXPECT_EQ(r["extended_design"]["extensions"][id]["enabled"], true);
  // The extended design is a design file that `sprawl simulate` runs.
  const fs::path d = r["__dir"].get<std::string>();
  EXPECT_TRUE(fs::exists(d / "report_extended_design.json"));
  EXPECT_TRUE(fs::exists(d / "report_residuals.png"));
  const auto sim = run_cli("simulate " + (d / "report_extended_design.json").string() + kShort + " --out " +
                           (d / "sim.json").string() + " 2>&1");
  EXPECT_EQ(sim.code, 0) << sim.out;
  fs::remove_all(d);
}

TEST(ExplainHidden, TetherDrag) {
  const auto r = hide_and_explain(
      "tether", "--set extensions.tether_drag.enabled=true --set extensions.tether_drag.c=0.15", "--no-calibrate");
  expect_found(r, "tether_drag", "c", 0.15);
}

TEST(ExplainHidden, HipTubingDrag) {
  const auto r = hide_and_explain(
      "tubing", "--set extensions.hip_tubing_drag.enabled=true --set extensions.hip_tubing_drag.damping=3e-4",
      "--no-calibrate");
  expect_found(r, "hip_tubing_drag", "damping", 3e-4);
}

TEST(ExplainHidden, GroundCompliance) {
  const auto r = hide_and_explain(
      "ground",
      "--set extensions.ground_compliance.enabled=true --set extensions.ground_compliance.stiffness=2000 "
      "--set extensions.ground_compliance.damping=20",
      "--no-calibrate");
  expect_found(r, "ground_compliance", "stiffness", 2000);
}

TEST(ExplainHidden, ValveDelay) {
  const auto r = hide_and_explain(
      "valve", "--set extensions.valve_delay.enabled=true --set extensions.valve_delay.delay=0.004", "--no-calibrate");
  expect_found(r, "valve_delay", "delay", 0.004);
}

TEST(ExplainHidden, PressureAsymmetry) {
  const auto r = hide_and_explain(
      "asym", "--set extensions.pressure_asymmetry.enabled=true --set extensions.pressure_asymmetry.vent_ratio=1.6",
      "--no-calibrate");
  expect_found(r, "pressure_asymmetry", "vent_ratio", 1.6);
}

TEST(ExplainHidden, LateralHipFlexure) {
  const auto r = hide_and_explain(
      "lateral",
      "--set extensions.lateral_hip_flexure.enabled=true --set extensions.lateral_hip_flexure.stiffness=0.39 "
      "--set extensions.lateral_hip_flexure.damping=1.794e-3",
      "--no-calibrate");
  expect_found(r, "lateral_hip_flexure", "stiffness", 0.39);
}

TEST(ExplainHidden, ComOffset) {
  const auto r = hide_and_explain(
      "com", "--set extensions.com_offset.enabled=true --set extensions.com_offset.dx=0.004", "--no-calibrate");
  expect_found(r, "com_offset", "dx", 0.004);
}

TEST(ExplainHidden, NothingHiddenAnswersNone) {
  const auto r = hide_and_explain("null", "", "--no-calibrate");
  EXPECT_EQ(r["cause"], "none") << r["__stdout"].get<std::string>();
  EXPECT_EQ(r["gain"]["reduction"].get<double>(), 0.0);
  fs::remove_all(r["__dir"].get<std::string>());
}

TEST(ExplainHidden, NuisancePressureErrorStillFindsTheEffect) {
  // The truth's effective pressure is 4.4 % above the design's (within the +-15 % the default
  // calibration allows) while the COM is 3 mm too far back.
  const auto r = hide_and_explain(
      "nuisance",
      "--set pneumatics.p_max=3.8e5 --set extensions.com_offset.enabled=true --set extensions.com_offset.dx=-0.003",
      "");
  expect_found(r, "com_offset", "dx", -0.003);
}

TEST(ExplainCli, BadInputIsAClearError) {
  const fs::path d = scratch("bad");
  auto r = run_cli("explain " + kDesign + " --measured " + (d / "nope.json").string() + " 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("nope.json"), std::string::npos) << r.out;
  std::ofstream(d / "one.json") << R"({"name": "one", "source": "test", "experiments": [
      {"id": "A", "conditions": {}, "observations": {"speed": {"value": 0.5, "sigma": 0.05}}}]})";
  r = run_cli("explain " + kDesign + " --measured " + (d / "one.json").string() + " 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("at least two experiments"), std::string::npos) << r.out;
  r = run_cli("explain " + kDesign + " --measured " + (d / "one.json").string() + " --candidates warp_drive 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("warp_drive"), std::string::npos) << r.out;
  r = run_cli("explain " + kDesign + " --measured " + (d / "one.json").string() +
              " --calibrate pneumatics.p_max=5:1 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("LO < HI"), std::string::npos) << r.out;
  r = run_cli("explain " + kDesign + " --measured " + (d / "one.json").string() + " --starts 0 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--starts"), std::string::npos) << r.out;
  r = run_cli("explain " + kDesign + " --measured " + (d / "one.json").string() + " --scan -1 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--scan"), std::string::npos) << r.out;
  r = run_cli("explain " + kDesign + " --measured " + (d / "one.json").string() + " --fold-evaluations 0 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--fold-evaluations"), std::string::npos) << r.out;
  r = run_cli("explain " + kDesign + " --measured " + (d / "one.json").string() + " --nuisance pneumatics.tau=1 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--nuisance"), std::string::npos) << r.out;
  r = run_cli("explain " + kDesign + " --measured " + (d / "one.json").string() +
              " --nuisance pneumatics.p_max=3e5:4e5 2>&1");  // calibrated by default already
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("calibrated already"), std::string::npos) << r.out;
  r = run_cli("explain " + kDesign + " --measured " + (d / "one.json").string() +
              " --nuisance none --nuisance pneumatics.tau=0.02:0.03 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("'none'"), std::string::npos) << r.out;
  r = run_cli("explain --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--measured"), std::string::npos);
  fs::remove_all(d);
}

}  // namespace
