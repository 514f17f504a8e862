// `sprawl synth` recording phase-averaged traces (docs/explain.md, "Phase-averaged traces"): a
// trace name expands to its bins, each with sigma = noise x the trace's range over its bins.
#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/apps/cli_util.h"

namespace {

using sprawl::test::run_cli;

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

nlohmann::json read(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

TEST(SynthTraces, ATraceNameRecordsItsBinsWithRangeScaledNoise) {
  const std::string exp = write_temp("trace_experiments.json", R"({
    "experiments": [{"id": "T130", "conditions": {"gait.stride_period": 0.13}}],
    "observables": ["speed", "trace_pitch"],
    "simulation": {"duration": 0.5, "transient": 0.1, "phase_bins": 6}})");
  const std::string exact = ::testing::TempDir() + "/trace0.json", noisy = ::testing::TempDir() + "/trace1.json";
  ASSERT_EQ(run_cli("synth --experiments " + exp + " --noise 0 --out " + exact).code, 0);
  ASSERT_EQ(run_cli("synth --experiments " + exp + " --noise 0.05 --seed 3 --out " + noisy).code, 0);
  const nlohmann::json e0 = read(exact)["experiments"][0], e1 = read(noisy)["experiments"][0];
  // The bins, and the phase_bins that made them in the conditions (so explain simulates them).
  EXPECT_EQ(e0["observations"].size(), 1u + 6u);
  EXPECT_FALSE(e0["observations"].contains("trace_pitch_6"));
  EXPECT_EQ(e0["conditions"]["simulation.phase_bins"], 6);
  // Without noise a bin is the simulated one.
  const auto sim = run_cli(
      "simulate --set gait.stride_period=0.13 --duration 0.5 --set simulation.transient=0.1 "
      "--set simulation.phase_bins=6 2>/dev/null");
  ASSERT_EQ(sim.code, 0);
  const nlohmann::json summary = nlohmann::json::parse(sim.out);
  std::vector<double> bins;
  for (int k = 0; k < 6; ++k) {
    const std::string key = "trace_pitch_" + std::to_string(k);
    EXPECT_EQ(e0["observations"][key]["value"].get<double>(), summary[key].get<double>()) << key;
    bins.push_back(summary[key].get<double>());
  }
  // Noise: one sigma for every bin, 5 % of the trace's range over the bins (not of the value).
  const double range = *std::max_element(bins.begin(), bins.end()) - *std::min_element(bins.begin(), bins.end());
  ASSERT_GT(range, 0.1);  // [deg] above the floor: the body pitches through a stride
  for (int k = 0; k < 6; ++k) {
    const auto& o = e1["observations"]["trace_pitch_" + std::to_string(k)];
    EXPECT_NEAR(o["sigma"].get<double>(), 0.05 * range, 1e-12);
    EXPECT_NE(o["value"].get<double>(), bins[static_cast<std::size_t>(k)]);
    EXPECT_LT(std::abs(o["value"].get<double>() - bins[static_cast<std::size_t>(k)]), 5 * 0.05 * range);
  }
  EXPECT_NEAR(e1["observations"]["speed"]["sigma"].get<double>(),
              0.05 * e0["observations"]["speed"]["value"].get<double>(), 1e-12);
}

}  // namespace
