// Scenario JSON: round trip, strict keys, value ranges, parameter paths.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include "core/scenario_io.h"
#include "common/errors.h"

namespace sprawl {
namespace {

using ::testing::HasSubstr;

using test::error_of;

TEST(ScenarioIo, DefaultsAreThePapersValues) {
  const Scenario s;
  EXPECT_EQ(s.hip.stiffness, 0.05);  // N*m/rad, paper
  EXPECT_EQ(s.hip.damping, 2.3e-4);  // N*m*s/rad, paper
  EXPECT_EQ(s.contact.k, 62600.0);   // eq. 3
  EXPECT_EQ(s.contact.n, 2.0);
  EXPECT_EQ(s.contact.b, 10.0);
  EXPECT_EQ(s.contact.friction.mu_s, 1.2);
  EXPECT_EQ(s.contact.friction.mu_d, 1.08);
  EXPECT_EQ(s.piston.spring_k, 55.0);  // Table 1
  EXPECT_EQ(s.piston.preload, 1.5);
  EXPECT_EQ(s.piston.damping, 0.002);
  EXPECT_EQ(s.piston.bore, 0.004);
  EXPECT_EQ(s.piston.stroke, 0.020);
  EXPECT_EQ(s.gait.stride_period, 0.130);
}

TEST(ScenarioIo, RoundTripGivesTheSameScenario) {
  Scenario s;
  s.hip.stiffness = 0.094;
  s.contact.friction.law = "stick_slip";
  s.tether.enabled = false;
  s.simulation.analysis_strides = 7;
  const Json j = scenario_to_json(s);
  const Scenario back = scenario_from_json(j, "test");
  EXPECT_EQ(scenario_to_json(back).dump(), j.dump());
  EXPECT_EQ(back.contact.friction.law, "stick_slip");
  EXPECT_FALSE(back.tether.enabled);
  EXPECT_EQ(back.simulation.analysis_strides, 7);
}

TEST(ScenarioIo, PartialFileKeepsDefaults) {
  const Scenario s = scenario_from_json(Json::parse(R"({"hip": {"stiffness": 0.1}})"), "d.json");
  EXPECT_EQ(s.hip.stiffness, 0.1);
  EXPECT_EQ(s.hip.damping, Scenario{}.hip.damping);
}

TEST(ScenarioIo, UnknownKeyIsNamedWithSuggestions) {
  const std::string m = error_of([] { scenario_from_json(Json::parse(R"({"hip": {"stifness": 0.1}})"), "d.json"); });
  EXPECT_THAT(m, HasSubstr("d.json"));
  EXPECT_THAT(m, HasSubstr("hip.stifness"));
  EXPECT_THAT(m, HasSubstr("unknown key"));
  EXPECT_THAT(m, HasSubstr("hip.stiffness"));  // the nearest valid key
}

TEST(ScenarioIo, InvalidValuesAreRejectedWithKeyValueAndExpectation) {
  struct Case {
    const char* json;
    const char* key;
    const char* expect;
  } cases[] = {
      {R"({"body": {"mass": -0.2}})", "body.mass", "> 0"},
      {R"({"gait": {"duty": 1.5}})", "gait.duty", "(0, 1)"},
      {R"({"piston": {"stroke": 0}})", "piston.stroke", "> 0"},
      {R"({"hip": {"stiffness": "stiff"}})", "hip.stiffness", "finite number"},
      {R"({"contact": {"friction": {"law": "glue"}}})", "contact.friction.law", "\"stick_slip\""},
      {R"({"tether": {"enabled": 1}})", "tether.enabled", "true or false"},
      {R"({"simulation": {"analysis_strides": 2.5}})", "simulation.analysis_strides", "integer"},
      {R"({"hip": 3})", "hip", "JSON object"},
  };
  for (const Case& c : cases) {
    const std::string m = error_of([&] { scenario_from_json(Json::parse(c.json), "f.json"); });
    EXPECT_THAT(m, HasSubstr(std::string("'") + c.key + "'")) << c.json;
    EXPECT_THAT(m, HasSubstr(c.expect)) << c.json;
    EXPECT_THAT(m, HasSubstr("f.json")) << c.json;
  }
}

TEST(ScenarioIo, CrossFieldChecks) {
  EXPECT_THAT(error_of([] { scenario_from_json(Json::parse(R"({"contact": {"friction": {"mu_d": 1.3}}})"), "f"); }),
              HasSubstr("contact.friction.mu_d"));
  EXPECT_THAT(error_of([] { scenario_from_json(Json::parse(R"({"legs": {"inertia": 1e-6}})"), "f"); }),
              HasSubstr("legs.inertia"));
  EXPECT_THAT(error_of([] { scenario_from_json(Json::parse(R"({"simulation": {"duration": 1.1}})"), "f"); }),
              HasSubstr("simulation.duration"));
}

TEST(ScenarioIo, MalformedAndMissingFiles) {
  const std::string path = ::testing::TempDir() + "/malformed.json";
  { std::ofstream(path) << "{\"hip\": {"; }
  EXPECT_THAT(error_of([&] { load_scenario(path); }), HasSubstr("malformed JSON"));
  EXPECT_THAT(error_of([] { load_scenario("/nonexistent/x.json"); }), HasSubstr("cannot open"));
}

TEST(ScenarioIo, SaveThenLoad) {
  Scenario s;
  s.battery.mass = 0.1;
  const std::string path = ::testing::TempDir() + "/saved.json";
  save_scenario(s, path);
  EXPECT_EQ(scenario_to_json(load_scenario(path)).dump(), scenario_to_json(s).dump());
}

TEST(ParameterPaths, SetOverridesByPath) {
  const Scenario s = apply_overrides(
      Scenario{}, {parse_set_argument("hip.stiffness=0.094"), parse_set_argument("contact.friction.law=stick_slip"),
                   parse_set_argument("tether.enabled=false")});
  EXPECT_EQ(s.hip.stiffness, 0.094);
  EXPECT_EQ(s.contact.friction.law, "stick_slip");
  EXPECT_FALSE(s.tether.enabled);
}

TEST(ParameterPaths, UnknownPathListsNearest) {
  const std::string m = error_of([] { apply_overrides(Scenario{}, {parse_set_argument("hip.stifnes=1")}); });
  EXPECT_THAT(m, HasSubstr("unknown parameter path"));
  EXPECT_THAT(m, HasSubstr("hip.stiffness"));
  EXPECT_THAT(error_of([] { parse_set_argument("hip.stiffness"); }), HasSubstr("PATH=VALUE"));
  // A path to an object, not a parameter, is unknown too.
  EXPECT_THAT(error_of([] { apply_overrides(Scenario{}, {parse_set_argument("hip=1")}); }),
              HasSubstr("unknown parameter path"));
}

TEST(ParameterPaths, InvalidValueThroughSetIsRejected) {
  EXPECT_THAT(error_of([] { apply_overrides(Scenario{}, {parse_set_argument("gait.duty=1.5")}); }),
              HasSubstr("gait.duty"));
}

// simulation.integrator (docs/timestep.md, "Integrators"): one of two names, and the linearly
// implicit one lifts the explicit limits of the modes it treats (stop, foot normal, friction) only.
TEST(ParameterPaths, IntegratorKeyAndItsStepLimits) {
  EXPECT_THAT(error_of([] { apply_overrides(Scenario{}, {parse_set_argument("simulation.integrator=rk4")}); }),
              HasSubstr("simulation.integrator"));
  EXPECT_THAT(error_of([] { apply_overrides(Scenario{}, {parse_set_argument("simulation.dt=5e-4")}); }),
              HasSubstr("simulation.dt"));
  EXPECT_EQ(error_of([] {
              apply_overrides(Scenario{}, {parse_set_argument("simulation.integrator=linearly_implicit"),
                                           parse_set_argument("simulation.dt=5e-4")});
            }),
            "(no error)");
  // The stick-slip anchor spring is not treated implicitly: its limit still applies.
  EXPECT_THAT(error_of([] {
                apply_overrides(Scenario{}, {parse_set_argument("simulation.integrator=linearly_implicit"),
                                             parse_set_argument("contact.friction.law=stick_slip"),
                                             parse_set_argument("simulation.dt=5e-3")});
              }),
              HasSubstr("simulation.dt"));
}

TEST(ParameterPaths, ListCoversEveryLeafWithUnits) {
  const auto& list = parameter_list();
  EXPECT_GT(list.size(), 60u);
  const ParamInfo* p = find_parameter("legs.intersection.x");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->unit, "m");
  EXPECT_EQ(find_parameter("hip.stiffness")->unit, "N*m/rad");
  EXPECT_EQ(find_parameter("nope"), nullptr);
}

}  // namespace
}  // namespace sprawl
