// Study files: reading, defaults, coded-to-value mapping, expansion into runs, the hash, and
// the InputErrors of bad files.
#include "doe/study.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include "core/error.h"
#include "doe/seed.h"
#include "doe_test_util.h"

namespace sprawl::doe {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using testing::ScratchDir;
using testing::write_file;

// Accepts the paths of docs/architecture.md's examples; names the bad path like core's validator would.
void validator(const std::string& path) {
  static const std::set<std::string> known = {
      "battery.mass",        "battery.x",           "hip.stiffness",       "hip.damping",
      "gait.stride_period",  "legs.intersection.x", "legs.intersection.z", "contact.friction.law",
      "simulation.duration", "simulation.dt",       "pneumatics.tau"};
  if (!known.count(path)) throw InputError("", "", "unknown parameter path '" + path + "'");
}

// docs/architecture.md's battery study.
json battery_study() {
  return json::parse(R"({
    "name": "battery",
    "base": {"design": "design.json", "set": {"gait.stride_period": 0.13}},
    "factors": [
      {"path": "battery.mass", "unit": "kg", "levels": [0.02, 0.06, 0.10]},
      {"path": "battery.x", "unit": "m", "range": [-0.10, 0.03], "count": 5},
      {"path": "hip.stiffness", "unit": "N*m/rad", "levels": [0.05, 0.1],
       "couple": {"hip.damping": {"scale": 0.0046}}}
    ],
    "design": {"type": "full_factorial"},
    "replicates": 1,
    "seed": 1,
    "responses": ["speed", "speed_min", "speed_max", "period1"],
    "simulation": {"duration": 3.0}
  })");
}

class StudyFile : public ::testing::Test {
 protected:
  void SetUp() override { write_file(dir / "design.json", R"({"hip": {"stiffness": 0.05}})"); }
  Study load(const json& spec) {
    write_file(dir / "study.json", spec.dump(2));
    return load_study(dir / "study.json", validator);
  }
  // The message of the InputError that loading `spec` throws ("" if it loads).
  std::string error_of(const json& spec) {
    try {
      load(spec);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  ScratchDir dir;
};

TEST_F(StudyFile, ReadsTheBatteryStudy) {
  const Study s = load(battery_study());
  EXPECT_EQ(s.name, "battery");
  ASSERT_EQ(s.factors.size(), 3u);
  EXPECT_EQ(s.points.size(), 30u);  // 3 x 5 x 2
  EXPECT_EQ(s.runs(), 30u);
  EXPECT_EQ(s.base_design, dir / "design.json");
  EXPECT_EQ(s.factors[1].levels.size(), 5u);
  EXPECT_EQ(s.factors[1].levels.front(), -0.10);  // range ends are exact
  EXPECT_EQ(s.factors[1].levels.back(), 0.03);
  EXPECT_EQ(s.factors[1].levels[2], -0.035) << "interior levels are tidied to 15 digits";
  EXPECT_TRUE(s.factors[0].continuous);
  EXPECT_EQ(s.responses[0].unit, "m/s");  // from the run-summary contract
  EXPECT_EQ(s.hash.size(), 16u);
  EXPECT_EQ(s.design_summary["runs"], 30);
}

TEST_F(StudyFile, RequestsCarryBaseSetSimulationFactorsAndCoupledPaths) {
  json spec = battery_study();
  spec["replicates"] = 2;
  const Study s = load(spec);
  const auto runs = expand(s);
  ASSERT_EQ(runs.size(), 60u);
  const RunRequest& r = runs[31];  // point 1 of the second replicate
  EXPECT_EQ(r.run_index, 31);
  EXPECT_EQ(r.replicate, 1);
  EXPECT_EQ(r.seed, run_seed(1, 31));
  EXPECT_EQ(r.factors, runs[1].factors);
  EXPECT_EQ(r.set["gait.stride_period"], 0.13);
  EXPECT_EQ(r.set["simulation.duration"], 3.0);
  EXPECT_EQ(r.set["battery.mass"], 0.06);  // first factor varies fastest
  EXPECT_EQ(r.set["hip.damping"], 0.0046 * r.factors["hip.stiffness"].get<double>());
  std::set<std::uint64_t> seeds;
  for (const auto& q : runs) seeds.insert(q.seed);
  EXPECT_EQ(seeds.size(), runs.size());
}

TEST_F(StudyFile, LogRangeIsGeometric) {
  json spec = battery_study();
  spec["factors"][2] = {
      {"path", "hip.stiffness"}, {"unit", "N*m/rad"}, {"range", {0.01, 1.0}}, {"count", 3}, {"scale", "log"}};
  const Study s = load(spec);
  EXPECT_EQ(s.factors[2].levels[0], 0.01);
  EXPECT_EQ(s.factors[2].levels[1], 0.1);
  EXPECT_EQ(s.factors[2].levels[2], 1.0);
}

TEST_F(StudyFile, DiscreteStringFactor) {
  json spec = battery_study();
  spec["factors"][0] = {{"path", "contact.friction.law"}, {"unit", ""}, {"levels", {"stick_slip", "regularized"}}};
  const Study s = load(spec);
  EXPECT_FALSE(s.factors[0].continuous);
  EXPECT_EQ(s.canonical["factors"][0]["type"], "discrete");
  EXPECT_EQ(make_request(s, 1).set["contact.friction.law"], "regularized");
}

TEST_F(StudyFile, HashFollowsWhatChangesRuns) {
  const std::string h = load(battery_study()).hash;
  json renamed = battery_study();
  renamed["name"] = "other";
  EXPECT_EQ(load(renamed).hash, h) << "the name changes no run";
  json defaults = battery_study();
  defaults.erase("replicates");  // 1 is the default
  EXPECT_EQ(load(defaults).hash, h);
  json level = battery_study();
  level["factors"][0]["levels"][0] = 0.03;
  EXPECT_NE(load(level).hash, h);
  write_file(dir / "design.json", R"({"hip": {"stiffness": 0.06}})");
  EXPECT_NE(load(battery_study()).hash, h) << "the base design's bytes are part of the hash";
}

TEST_F(StudyFile, TwoLevelFractionUsesTheEndsOfEachFactor) {
  json spec = battery_study();
  spec["factors"].push_back({{"path", "pneumatics.tau"}, {"unit", "s"}, {"levels", {0.01, 0.03}}});
  spec["design"] = {{"type", "fractional_factorial"}, {"generators", {"D=ABC"}}};
  const Study s = load(spec);
  ASSERT_EQ(s.points.size(), 8u);
  EXPECT_EQ(s.points[0][0], 0.02);  // battery.mass low = smallest listed level
  EXPECT_EQ(s.points[1][0], 0.10);
  EXPECT_EQ(s.points[0][1], -0.10);
  EXPECT_EQ(s.points[0][3], 0.01);  // D = ABC = (-1)^3: low
  EXPECT_EQ(s.design_summary["resolution"], 4);
  EXPECT_EQ(s.design_summary["defining_relation"], "I=ABCD");
  EXPECT_EQ(s.design_summary["letters"]["D"], "pneumatics.tau");
}

TEST_F(StudyFile, CentralCompositeAndBoxBehnkenStayInRange) {
  json spec = battery_study();
  spec["design"] = {{"type", "central_composite"}};
  const Study ccd = load(spec);
  EXPECT_EQ(ccd.points.size(), 15u);
  EXPECT_EQ(ccd.points[14][0], 0.06);  // center = midpoint of [0.02, 0.10]
  EXPECT_EQ(ccd.points[14][1], -0.035);
  EXPECT_EQ(ccd.points[8][0], 0.02);  // axial -alpha = -1: the low end
  spec["design"] = {{"type", "box_behnken"}, {"center_points", 3}};
  EXPECT_EQ(load(spec).points.size(), 15u);
  spec["design"] = {{"type", "central_composite"}, {"alpha", "rotatable"}, {"allow_outside", true}};
  const Study outside = load(spec);
  EXPECT_LT(outside.points[8][0].get<double>(), 0.02);
}

TEST_F(StudyFile, LatinHypercubeSpreadsOverEachInterval) {
  json spec = battery_study();
  spec["design"] = {{"type", "latin_hypercube"}, {"samples", 10}};
  const Study s = load(spec);
  ASSERT_EQ(s.points.size(), 10u);
  std::set<int> strata;
  for (const auto& p : s.points) {
    const double u = (p[1].get<double>() + 0.10) / 0.13;  // battery.x on [-0.10, 0.03]
    strata.insert(static_cast<int>(u * 10));
  }
  EXPECT_EQ(strata.size(), 10u);
  spec["seed"] = 2;
  EXPECT_NE(load(spec).points, s.points);
}

TEST_F(StudyFile, MatrixFromCsv) {
  write_file(dir / "points.csv",
             "# hand-picked points\nhip.stiffness,battery.mass,battery.x\n0.05,0.02,-0.1\n0.1, 0.10 ,0.0\n");
  json spec = battery_study();
  spec["design"] = {{"type", "matrix"}, {"csv", "points.csv"}};
  const Study s = load(spec);
  ASSERT_EQ(s.points.size(), 2u);
  EXPECT_EQ(s.points[1], (std::vector<json>{0.10, 0.0, 0.1}));  // in factor order
  const std::string h = s.hash;
  write_file(dir / "points.csv", "hip.stiffness,battery.mass,battery.x\n0.05,0.02,-0.1\n");
  EXPECT_NE(load(spec).hash, h);
}

TEST_F(StudyFile, MatrixCsvErrorsNameTheLine) {
  json spec = battery_study();
  spec["design"] = {{"type", "matrix"}, {"csv", "points.csv"}};
  write_file(dir / "points.csv", "hip.stiffness,battery.mass,battery.x\n0.05,0.02,-0.1\n0.05,heavy,0\n");
  EXPECT_THAT(error_of(spec), HasSubstr("points.csv: key 'line 3, column battery.mass': got \"heavy\""));
  write_file(dir / "points.csv", "hip.stiffness,battery.mass,battery.x\n0.05,0.5,0\n");
  EXPECT_THAT(error_of(spec), HasSubstr("interval [0.02, 0.1]"));
  write_file(dir / "points.csv", "hip.stiffness,battery.mass\n0.05,0.02\n");
  EXPECT_THAT(error_of(spec), HasSubstr("no column for factor 'battery.x'"));
}

struct BadCase {
  const char* name;
  std::function<void(json&)> edit;
  const char* message;  // expected in what()
};

class BadStudy : public StudyFile, public ::testing::WithParamInterface<BadCase> {};

TEST_P(BadStudy, IsAnInputErrorNamingTheKey) {
  json spec = battery_study();
  GetParam().edit(spec);
  EXPECT_THAT(error_of(spec), HasSubstr(GetParam().message));
}

const BadCase kBadCases[] = {
    {"unknown_top_key", [](json& s) { s["replicate"] = 2; }, "study.json: key 'replicate': unknown key"},
    {"unknown_factor_key", [](json& s) { s["factors"][0]["lvls"] = 1; }, "key 'factors[0].lvls': unknown key"},
    {"unknown_design_key", [](json& s) { s["design"]["samples"] = 3; }, "key 'design.samples': unknown key"},
    {"empty_levels",
     [](json& s) {
       s["factors"][1] = {{"path", "battery.x"}, {"unit", "m"}, {"levels", json::array()}};
     },
     "key 'factors[1].levels': got [], expected at least 2 levels"},
    {"repeated_level",
     [](json& s) {
       s["factors"][0]["levels"] = {0.1, 0.1};
     },
     "key 'factors[0].levels[1]'"},
    {"count_below_two", [](json& s) { s["factors"][1]["count"] = 1; },
     "key 'factors[1].count': got 1, expected an integer >= 2"},
    {"log_nonpositive", [](json& s) { s["factors"][1]["scale"] = "log"; },
     "key 'factors[1].range': got [-0.1,0.03], expected positive bounds"},
    {"range_reversed",
     [](json& s) {
       s["factors"][1]["range"] = {0.03, -0.1};
     },
     "key 'factors[1].range'"},
    {"levels_and_range",
     [](json& s) {
       s["factors"][0]["range"] = {0, 1};
     },
     "key 'factors[0]': give either"},
    {"bad_design_type", [](json& s) { s["design"]["type"] = "taguchi"; }, "key 'design.type': got \"taguchi\""},
    {"bad_path", [](json& s) { s["factors"][0]["path"] = "battery.mas"; },
     "key 'factors[0].path': unknown parameter path 'battery.mas'"},
    {"bad_couple_path",
     [](json& s) {
       s["factors"][2]["couple"] = {{"hip.dmping", {{"scale", 1}}}};
     },
     "key 'factors[2].couple.hip.dmping'"},
    {"bad_set_path", [](json& s) { s["base"]["set"]["gait.period"] = 0.1; }, "key 'base.set.gait.period'"},
    {"bad_simulation_key", [](json& s) { s["simulation"]["durations"] = 1; }, "key 'simulation.durations'"},
    {"negative_duration", [](json& s) { s["simulation"]["duration"] = -1; }, "key 'simulation.duration': got -1"},
    {"fraction_letter_beyond",
     [](json& s) {
       s["design"] = {{"type", "fractional_factorial"}, {"generators", {"D=AB"}}};
     },
     "key 'design.generators': generator 'D=AB': letter D is beyond the 3 factors"},
    {"fraction_resolution_two",
     [](json& s) {
       s["design"] = {{"type", "fractional_factorial"}, {"generators", {"C=A"}}};
     },
     "key 'design.generators': the generators give resolution 2"},
    {"fraction_discrete_three_levels",
     [](json& s) {
       s["factors"][0]["type"] = "discrete";
       s["design"] = {{"type", "fractional_factorial"}, {"resolution", 3}};
     },
     "key 'factors[0].levels': got 3 levels"},
    {"fraction_both_keys",
     [](json& s) {
       s["design"] = {{"type", "fractional_factorial"}, {"resolution", 3}, {"generators", {"C=AB"}}};
     },
     "key 'design': give either"},
    {"ccd_outside",
     [](json& s) {
       s["design"] = {{"type", "central_composite"}, {"alpha", "rotatable"}};
     },
     "key 'design.alpha': axial points at alpha = 1.68"},
    {"lhs_discrete",
     [](json& s) {
       s["factors"][2]["type"] = "discrete";
       s["design"] = {{"type", "latin_hypercube"}, {"samples", 5}};
     },
     "key 'factors[2].type': factor 'hip.stiffness' is discrete"},
    {"lhs_no_samples",
     [](json& s) {
       s["design"] = {{"type", "latin_hypercube"}};
     },
     "key 'design.samples': missing"},
    {"box_behnken_two_factors",
     [](json& s) {
       s["factors"].erase(2);
       s["design"] = {{"type", "box_behnken"}};
     },
     "key 'factors': a Box-Behnken design needs at least 3 factors"},
    {"path_twice", [](json& s) { s["base"]["set"]["battery.mass"] = 0.1; },
     "key 'factors[0].path': path 'battery.mass' is already set by key 'base.set.battery.mass'"},
    {"coupled_path_is_a_factor",
     [](json& s) {
       s["factors"][2]["couple"] = {{"battery.x", {{"scale", 1}}}};
     },
     "key 'factors[2].couple.battery.x'"},
    {"couple_on_strings",
     [](json& s) {
       s["factors"][0] = {{"path", "contact.friction.law"},
                          {"unit", ""},
                          {"levels", {"a", "b"}},
                          {"couple", {{"hip.damping", {{"scale", 1}}}}}};
     },
     "key 'factors[0].couple': factor 'contact.friction.law' has non-numeric levels"},
    {"reserved_response", [](json& s) { s["responses"][0] = "status"; },
     "key 'responses[0]': got \"status\", expected a name that is not already a column"},
    {"duplicate_response", [](json& s) { s["responses"][1] = "speed"; }, "key 'responses[1]'"},
    {"no_responses", [](json& s) { s["responses"] = json::array(); }, "key 'responses': got []"},
    {"no_factors", [](json& s) { s.erase("factors"); }, "key 'factors': missing"},
    {"zero_replicates", [](json& s) { s["replicates"] = 0; }, "key 'replicates': got 0"},
    {"negative_seed", [](json& s) { s["seed"] = -1; }, "key 'seed': got -1"},
    {"missing_unit", [](json& s) { s["factors"][0].erase("unit"); }, "key 'factors[0].unit': missing"},
    {"missing_base_design", [](json& s) { s["base"]["design"] = "nowhere.json"; },
     "key 'base.design': cannot read file"},
    {"too_many_runs", [](json& s) { s["replicates"] = 100000; }, "key 'replicates': 30 points x 100000 replicates"},
};

INSTANTIATE_TEST_SUITE_P(Studies, BadStudy, ::testing::ValuesIn(kBadCases),
                         [](const ::testing::TestParamInfo<BadCase>& i) { return i.param.name; });

TEST_F(StudyFile, InvalidJsonNamesTheFile) {
  write_file(dir / "study.json", "{\"name\": ");
  try {
    load_study(dir / "study.json", validator);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("study.json: not valid JSON"));
  }
}

}  // namespace
}  // namespace sprawl::doe
