// Optimize spec files: what is accepted, the canonical form, and bad input as InputError naming
// the file and the key (optimize/spec.h).
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/errors.h"
#include "core/error.h"
#include "optimize/spec.h"
#include "optimize_test_util.h"

namespace sprawl::opt {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using ::testing::HasSubstr;
using testing::ScratchDir;
using ::testing::StartsWith;
using testing::write_file;

// Accepts the paths a tiny scenario has; the message lists them, like the CLI's validator.
void validator(const std::string& path) {
  static const std::vector<std::string> known = {"hip.stiffness", "hip.damping",        "battery.x",
                                                 "battery.mass",  "gait.stride_period", "simulation.duration",
                                                 "simulation.dt"};
  for (const auto& k : known)
    if (k == path) return;
  throw InputError("", "", "unknown parameter path '" + path + "'");
}

json good_spec() {
  return json::parse(R"({
    "name": "fastest_stable",
    "base": {"design": "design.json", "set": {"gait.stride_period": 0.13}},
    "variables": [{"path": "hip.stiffness", "bounds": [0.05, 0.25], "unit": "N*m/rad",
                   "couple": {"hip.damping": {"scale": 0.0046}}},
                  {"path": "battery.x", "bounds": [-0.1, 0.03], "unit": "m"}],
    "objective": {"maximize": "speed"},
    "constraints": [{"response": "period1", "equals": true},
                    {"response": "status_ok", "equals": true},
                    {"response": "speed_min", "min": 0.1, "tolerance": 0.01}],
    "algorithm": "LN_COBYLA",
    "max_evaluations": 150,
    "seed": 1,
    "simulation": {"duration": 3.0}
  })");
}

class SpecFile : public ::testing::Test {
 protected:
  void SetUp() override { write_file(dir_ / "design.json", "{}"); }
  std::string write(const json& spec) {
    write_file(dir_ / "opt.json", spec.dump());
    return dir_ / "opt.json";
  }
  // The message of the InputError that loading `spec` throws; fails the test unless it names the
  // file (so also if the spec loads: "(no error)").
  std::string message_of(const json& spec) {
    const std::string file = write(spec);
    const std::string message = test::error_of([&] { load_spec(file, validator); });
    EXPECT_THAT(message, StartsWith(file + ": ")) << spec.dump();
    return message;
  }
  // A message that names `key` of the spec file: "<file>: key '<key>': ...".
  auto names(const std::string& key) const { return StartsWith(dir_ / "opt.json" + ": key '" + key + "': "); }
  ScratchDir dir_;
};

TEST_F(SpecFile, GoodSpecLoadsWithDefaultsAndCanonicalForm) {
  const Spec s = load_spec(write(good_spec()), validator);
  EXPECT_EQ(s.name, "fastest_stable");
  EXPECT_EQ(s.base_design, dir_ / "design.json");
  ASSERT_EQ(s.variables.size(), 2u);
  EXPECT_EQ(s.variables[0].path, "hip.stiffness");
  EXPECT_DOUBLE_EQ(s.variables[0].start, 0.15);  // the midpoint
  EXPECT_TRUE(s.maximize);
  EXPECT_EQ(s.objective, "speed");
  ASSERT_EQ(s.constraints.size(), 2u);  // status_ok is implied, not a constraint of its own
  EXPECT_EQ(s.constraints[0].label, "period1==true");
  EXPECT_EQ(s.constraints[1].label, "speed_min>=0.1");
  EXPECT_EQ(s.constraints[1].tolerance, 0.01);
  ASSERT_EQ(s.couple.size(), 1u);
  EXPECT_EQ(s.couple[0].variable, 0);
  EXPECT_TRUE(s.native_constraints());
  EXPECT_FALSE(s.multistart);
  EXPECT_EQ(s.max_evaluations, 150);
  EXPECT_EQ(s.xtol_rel, 1e-4);
  EXPECT_EQ(s.ftol_rel, 0);
  EXPECT_EQ(s.max_time_s, 0);
  EXPECT_EQ(s.simulation["duration"], 3.0);
  EXPECT_EQ(s.hash.size(), 16u);
  EXPECT_EQ(s.canonical["algorithm"], "LN_COBYLA");
  EXPECT_EQ(s.canonical["constraints"].size(), 2u);

  // The hash ignores the name and the budget, not the rest.
  json renamed = good_spec();
  renamed["name"] = "other";
  renamed["max_evaluations"] = 300;
  renamed["max_time_s"] = 60;
  EXPECT_EQ(load_spec(write(renamed), validator).hash, s.hash);
  json moved = good_spec();
  moved["variables"][1]["bounds"] = {-0.1, 0.02};
  EXPECT_NE(load_spec(write(moved), validator).hash, s.hash);
  write_file(dir_ / "design.json", "{\"battery\": {}}");
  EXPECT_NE(load_spec(write(good_spec()), validator).hash, s.hash);
}

TEST_F(SpecFile, MultistartNeedsStartsAndALocalAlgorithm) {
  json spec = good_spec();
  spec["algorithm"] = "MULTISTART:LN_SBPLX";
  spec["starts"] = 5;
  const Spec s = load_spec(write(spec), validator);
  EXPECT_TRUE(s.multistart);
  EXPECT_EQ(s.nlopt_algorithm, "LN_SBPLX");
  EXPECT_EQ(s.starts, 5);
  EXPECT_FALSE(s.native_constraints());

  spec.erase("starts");
  EXPECT_THAT(message_of(spec), names("starts"));
  spec["starts"] = 0;
  EXPECT_THAT(message_of(spec), names("starts"));
  spec["starts"] = 200;  // more starts than evaluations
  EXPECT_THAT(message_of(spec), names("max_evaluations"));
  spec["starts"] = 5;
  spec["algorithm"] = "MULTISTART:GN_DIRECT_L";
  EXPECT_THAT(message_of(spec), names("algorithm"));
  spec["algorithm"] = "MULTISTART:LN_SBPLX";
  spec["variables"][0]["start"] = 0.1;
  EXPECT_THAT(message_of(spec), names("variables[0].start"));
  json single = good_spec();
  single["starts"] = 3;
  EXPECT_THAT(message_of(single), names("starts"));
}

TEST_F(SpecFile, UnknownKeysAreErrors) {
  json top = good_spec();
  top["max_evals"] = 10;
  const std::string unknown = message_of(top);
  EXPECT_THAT(unknown, names("max_evals"));  // the file (opt.json) and the key
  EXPECT_THAT(unknown, HasSubstr("unknown key"));

  json var = good_spec();
  var["variables"][1]["step"] = 0.01;
  EXPECT_THAT(message_of(var), names("variables[1].step"));
  json con = good_spec();
  con["constraints"][0]["tol"] = 0;
  EXPECT_THAT(message_of(con), names("constraints[0].tol"));
  json base = good_spec();
  base["base"]["sett"] = json::object();
  EXPECT_THAT(message_of(base), names("base.sett"));
  json couple = good_spec();
  couple["variables"][0]["couple"]["hip.damping"]["offset"] = 0;
  EXPECT_THAT(message_of(couple), names("variables[0].couple.hip.damping.offset"));
  json objective = good_spec();
  objective["objective"] = {{"maximise", "speed"}};
  EXPECT_THAT(message_of(objective), names("objective.maximise"));
}

TEST_F(SpecFile, BadBoundsAreErrors) {
  for (const json& bounds :
       {json{0.25, 0.05}, json{0.1, 0.1}, json{0.1}, json{0.1, "x"}, json("0.1"), json{0.1, 0.2, 0.3}}) {
    json spec = good_spec();
    spec["variables"][0]["bounds"] = bounds;
    // The key is the bounds or a part of them.
    EXPECT_THAT(message_of(spec), StartsWith(dir_ / "opt.json" + ": key 'variables[0].bounds")) << bounds.dump();
  }
  json spec = good_spec();
  spec["variables"][0]["bounds"] = {0.25, 0.05};
  EXPECT_THAT(message_of(spec), HasSubstr("lo < hi"));
  spec["variables"][0]["bounds"] = {0.2, 0.8};
  spec["variables"][0]["integer"] = true;  // no integer in [0.2, 0.8]
  EXPECT_THAT(message_of(spec), names("variables[0].bounds"));
  spec["variables"][0]["integer"] = false;
  spec["variables"][0]["start"] = 0.9;  // outside
  EXPECT_THAT(message_of(spec), names("variables[0].start"));
}

TEST_F(SpecFile, UnknownAlgorithmIsAnError) {
  for (const json& a : {json("GN_DIRECT"), json("LD_LBFGS"), json("ln_sbplx"), json(3), json("MULTISTART:")}) {
    json spec = good_spec();
    spec["algorithm"] = a;
    EXPECT_THAT(message_of(spec), names("algorithm")) << a.dump();
  }
  json spec = good_spec();
  spec["algorithm"] = "LD_LBFGS";
  EXPECT_THAT(message_of(spec), HasSubstr("GN_DIRECT_L"));  // lists the choices
  spec["algorithm"] = "LN_BOBYQA";
  spec["variables"].erase(1);  // NLopt's BOBYQA needs 2 variables
  EXPECT_THAT(message_of(spec), names("algorithm"));
}

TEST_F(SpecFile, UnknownPathsAreRejectedByTheValidator) {
  json var = good_spec();
  var["variables"][0]["path"] = "hip.stifness";
  const std::string unknown = message_of(var);
  EXPECT_THAT(unknown, names("variables[0].path"));
  EXPECT_THAT(unknown, HasSubstr("unknown parameter path 'hip.stifness'"));
  json couple = good_spec();
  couple["variables"][0]["couple"] = {{"hip.dampin", {{"scale", 1}}}};
  EXPECT_THAT(message_of(couple), names("variables[0].couple.hip.dampin"));
  json base = good_spec();
  base["base"]["set"]["gait.period"] = 0.1;
  EXPECT_THAT(message_of(base), names("base.set.gait.period"));
  json sim = good_spec();
  sim["simulation"]["durration"] = 3.0;
  EXPECT_THAT(message_of(sim), names("simulation.durration"));
  // Without a validator every path is accepted.
  EXPECT_NO_THROW(load_spec(write(sim), nullptr));
}

// The coupling moved from a top-level "couple" with "of" into its variable (as in a study
// factor); the hashed canonical form did not change, so a journal written before still resumes.
// The hash below is what the reader gave for the old form of this spec (design file "{}").
TEST_F(SpecFile, CouplingInTheVariableKeepsTheOldFormsHash) {
  write_file(dir_ / "design.json", "{}");
  const json spec = json::parse(R"({
    "name": "fastest_stable",
    "base": {"design": "design.json", "set": {"gait.stride_period": 0.13}},
    "variables": [{"path": "hip.stiffness", "bounds": [0.05, 0.25], "unit": "N*m/rad",
                   "couple": {"hip.damping": {"scale": 0.0046}}},
                  {"path": "battery.x", "bounds": [-0.1, 0.03], "unit": "m"}],
    "objective": {"maximize": "speed"},
    "constraints": [{"response": "period1", "equals": true},
                    {"response": "speed_min", "min": 0.1, "tolerance": 0.01}],
    "algorithm": "LN_COBYLA",
    "max_evaluations": 2,
    "seed": 1,
    "simulation": {"duration": 0.3}
  })");
  const Spec s = load_spec(write(spec), nullptr);
  EXPECT_EQ(s.hash, "a6d369cdd9005bca");
  ASSERT_EQ(s.couple.size(), 1u);
  EXPECT_EQ(s.couple[0].path, "hip.damping");
  EXPECT_EQ(s.couple[0].of, "hip.stiffness");
  EXPECT_EQ(s.canonical["couple"], ordered_json::parse(R"({"hip.damping": {"scale": 0.0046, "of": "hip.stiffness"}})"));
}

TEST_F(SpecFile, EmptyOrMissingVariablesAreErrors) {
  json empty = good_spec();
  empty["variables"] = json::array();
  EXPECT_THAT(message_of(empty), names("variables"));
  json missing = good_spec();
  missing.erase("variables");
  EXPECT_THAT(message_of(missing), names("variables"));
  json not_array = good_spec();
  not_array["variables"] = {{"path", "hip.stiffness"}};
  EXPECT_THAT(message_of(not_array), names("variables"));
}

TEST_F(SpecFile, OtherBadValuesAreErrors) {
  const auto message_after = [&](const std::function<void(json&)>& change) {
    json spec = good_spec();
    change(spec);
    return message_of(spec);
  };
  EXPECT_THAT(message_after([](json& s) {
                s["objective"] = {{"maximize", "speed"}, {"minimize", "speed"}};
              }),
              names("objective"));
  EXPECT_THAT(message_after([](json& s) { s["objective"] = {{"maximize", 3}}; }), names("objective.maximize"));
  EXPECT_THAT(message_after([](json& s) { s["constraints"][0]["min"] = 1; }),
              names("constraints[0]"));  // equals and min
  EXPECT_THAT(message_after([](json& s) { s["constraints"][0] = {{"response", "period1"}}; }), names("constraints[0]"));
  EXPECT_THAT(message_after([](json& s) { s["constraints"][0]["equals"] = "yes"; }), names("constraints[0].equals"));
  EXPECT_THAT(message_after([](json& s) { s["constraints"][2]["tolerance"] = -1; }), names("constraints[2].tolerance"));
  EXPECT_THAT(message_after([](json& s) { s["constraints"][1]["equals"] = false; }),
              names("constraints[1]"));  // status_ok
  EXPECT_THAT(message_after([](json& s) {
                s["constraints"].push_back({{"response", "period1"}, {"equals", true}});
              }),
              names("constraints[3]"));  // a repeat
  // The old top-level form is refused with a message that says where a coupling goes now.
  EXPECT_THAT(message_after([](json& s) {
                s["couple"] = {{"hip.damping", {{"scale", 0.0046}, {"of", "hip.stiffness"}}}};
              }),
              names("couple"));
  EXPECT_THAT(message_after([](json& s) {
                s["variables"][1]["couple"] = {{"hip.stiffness", {{"scale", 1}}}};
              }),
              names("variables[1].couple.hip.stiffness"));  // already a variable
  EXPECT_THAT(message_after([](json& s) { s["variables"][0]["couple"]["hip.damping"]["scale"] = "big"; }),
              names("variables[0].couple.hip.damping.scale"));
  EXPECT_THAT(message_after([](json& s) { s["base"]["set"]["hip.stiffness"] = 0.1; }),
              names("variables[0].path"));  // set twice
  EXPECT_THAT(message_after([](json& s) { s["max_evaluations"] = 0; }), names("max_evaluations"));
  EXPECT_THAT(message_after([](json& s) { s["max_evaluations"] = 1.5; }), names("max_evaluations"));
  EXPECT_THAT(message_after([](json& s) { s["max_time_s"] = -1; }), names("max_time_s"));
  EXPECT_THAT(message_after([](json& s) { s["xtol_rel"] = "small"; }), names("xtol_rel"));
  EXPECT_THAT(message_after([](json& s) { s["seed"] = -1; }), names("seed"));
  EXPECT_THAT(message_after([](json& s) { s["simulation"]["duration"] = 0; }), names("simulation.duration"));
  EXPECT_THAT(message_after([](json& s) { s["base"]["design"] = "missing.json"; }), names("base.design"));
  EXPECT_THAT(message_after([](json& s) { s["variables"][0]["integer"] = 1; }), names("variables[0].integer"));
  EXPECT_THAT(message_after([](json& s) { s["variables"][0]["path"] = ""; }), names("variables[0].path"));
  // No key: the document itself is wrong.
  EXPECT_EQ(message_after([](json& s) { s = json::array(); }), dir_ / "opt.json" + ": got [], expected an object");
}

TEST_F(SpecFile, FileErrorsNameTheFile) {
  const std::string missing = test::error_of([&] { load_spec(dir_ / "nope.json", validator); });
  EXPECT_THAT(missing, StartsWith(dir_ / "nope.json" + ": "));
  EXPECT_THAT(missing, HasSubstr("cannot open"));
  write_file(dir_ / "bad.json", "{\"variables\": [");
  const std::string bad = test::error_of([&] { load_spec(dir_ / "bad.json", validator); });
  EXPECT_THAT(bad, StartsWith(dir_ / "bad.json" + ": "));
  EXPECT_THAT(bad, HasSubstr("not valid JSON"));
}

}  // namespace
}  // namespace sprawl::opt
