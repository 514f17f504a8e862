// Measured data: strict loading and the misfit against a run summary.
#include <cmath>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "identify/measured.h"

namespace sprawl::identify {
namespace {

using ::testing::HasSubstr;

std::string write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string error_of(const std::string& path) {
  try {
    load_measured(path, {"speed", "mean_pitch"});
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Measured, ShippedTable2LoadsAndScores) {
  const MeasuredData d = load_measured(std::string(SPRAWL_SOURCE_DIR) + "/data/measured/paper_table2.json", {});
  ASSERT_EQ(d.experiments.size(), 2u);
  const Experiment* model = d.find("table2_model");
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->observations.size(), 6u);
  EXPECT_EQ(model->conditions.at(0).first, "gait.stride_period");
  // A summary exactly on the paper's values has zero misfit; one 30 % off in one metric has 1.
  nlohmann::json summary;
  for (const Observation& o : model->observations) summary[o.name] = o.value;
  EXPECT_NEAR(misfit(summary, *model), 0.0, 1e-12);
  summary["mean_pitch"] = 9.6 * 1.3;
  EXPECT_NEAR(misfit(summary, *model), 1.0, 1e-9);
  summary["delta_pitch"] = nullptr;  // a metric the run could not compute
  EXPECT_TRUE(std::isinf(misfit(summary, *model)));
}

TEST(Measured, BadFilesNameTheKey) {
  EXPECT_THAT(error_of(write("m1.json",
                             R"({"experiments": [{"id": "a", "observations": {"speed": {"value": 1, "sigma": 0}}}]})")),
              HasSubstr("experiments[0].observations.speed.sigma"));
  EXPECT_THAT(error_of(write("m2.json",
                             R"({"experiments": [{"id": "a", "observations": {"sped": {"value": 1, "sigma": 1}}}]})")),
              HasSubstr("unknown metric"));
  EXPECT_THAT(
      error_of(write(
          "m3.json",
          R"({"experiments": [{"id": "a", "conditions": {"hip.stifness": 1}, "observations": {"speed": {"value": 1, "sigma": 1}}}]})")),
      HasSubstr("hip.stiffness"));
  EXPECT_THAT(error_of(write("m4.json", R"({"experimints": []})")), HasSubstr("unknown key"));
  EXPECT_THAT(
      error_of(write(
          "m5.json",
          R"({"experiments": [{"id": "a", "observations": {"speed": {"value": 1, "sigma": 1}}}, {"id": "a", "observations": {"speed": {"value": 1, "sigma": 1}}}]})")),
      HasSubstr("duplicate"));
  EXPECT_THAT(error_of(write("m6.json", "{")), HasSubstr("malformed JSON"));
}

}  // namespace
}  // namespace sprawl::identify
