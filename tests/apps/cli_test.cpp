// The sprawl CLI as a user runs it: help, exit codes, messages that name the key, JSON out.
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/apps/cli_util.h"

namespace {

using ::testing::HasSubstr;

using Result = sprawl::test::CliResult;

// Runs `sprawl ARGS` with stderr folded into the output.
Result run(const std::string& args) { return sprawl::test::run_cli(args + " 2>&1"); }

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(Cli, HelpForEveryVerb) {
  for (const char* verb :
       {"", "simulate", "step-response", "doe", "analyze", "plot", "score", "optimize", "synth", "design", "params"}) {
    const Result r = run(std::string(verb) + " --help");
    EXPECT_EQ(r.code, 0) << verb;
    EXPECT_THAT(r.out, HasSubstr("Usage")) << verb;
  }
  EXPECT_THAT(run("simulate --help").out, HasSubstr("--set"));
}

TEST(Cli, BadInputExitsTwoNamingTheKey) {
  struct Case {
    std::string name, json, key;
  } cases[] = {
      {"unknown_key.json", R"({"hip": {"stifness": 0.1}})", "hip.stifness"},
      {"negative_mass.json", R"({"body": {"mass": -0.2}})", "body.mass"},
      {"duty.json", R"({"gait": {"duty": 1.5}})", "gait.duty"},
  };
  for (const Case& c : cases) {
    const Result r = run("simulate " + write_temp(c.name, c.json));
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.out;
    EXPECT_THAT(r.out, HasSubstr(c.key)) << c.name;
    EXPECT_THAT(r.out, HasSubstr(c.name)) << "the message names the file";
  }
  const Result malformed = run("simulate " + write_temp("malformed.json", "{\"hip\": "));
  EXPECT_EQ(malformed.code, 2);
  EXPECT_THAT(malformed.out, HasSubstr("malformed JSON"));
  const Result path = run("simulate --set hip.stifnes=0.1");
  EXPECT_EQ(path.code, 2);
  EXPECT_THAT(path.out, HasSubstr("hip.stiffness"));  // nearest valid path
  EXPECT_EQ(run("simulate --set gait.duty=1.5").code, 2);
  EXPECT_EQ(run("simulate /nonexistent.json").code, 2);
  EXPECT_EQ(run("simulate --bogus-option").code, 2);
  EXPECT_EQ(run("step-response --leg 9").code, 2);
}

TEST(Cli, SimulateWritesSummaryAndTrajectory) {
  const std::string out = ::testing::TempDir() + "/summary.json";
  const std::string traj = ::testing::TempDir() + "/traj.csv";
  const Result r = run("simulate --duration 1.5 --set simulation.transient=0.5 --out " + out + " --trajectory " + traj);
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(out);
  const auto j = nlohmann::json::parse(in);
  for (const char* key : {"status", "speed", "speed_min", "speed_max", "period1", "strides", "delta_com_z",
                          "delta_theta_front", "delta_pitch", "mean_pitch", "steps", "dt", "wall_time_s", "units"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["steps"].get<long>(), std::lround(1.5 / j["dt"].get<double>()));
  EXPECT_EQ(j["units"]["speed"], "m/s");
  EXPECT_GT(j["speed"].get<double>(), 0.05);  // it runs forward
  std::ifstream t(traj);
  std::string header;
  std::getline(t, header);
  EXPECT_THAT(header, HasSubstr("t,x,y,z"));
  long rows = 0;
  for (std::string line; std::getline(t, line);) ++rows;
  EXPECT_EQ(rows, 1501);  // 1 kHz over 1.5 s, both ends
}

TEST(Cli, SameDesignSameSummary) {
  auto strip = [](std::string s) {
    nlohmann::json j = nlohmann::json::parse(s.substr(0, s.rfind('}') + 1));
    j.erase("wall_time_s");
    return j.dump();
  };
  const std::string a = run("simulate --duration 1.3 --set simulation.transient=0.5 2>/dev/null").out;
  const std::string b = run("simulate --duration 1.3 --set simulation.transient=0.5 2>/dev/null").out;
  EXPECT_EQ(strip(a), strip(b));
}

TEST(Cli, StepResponseReportsOvershootTime) {
  // The paper's model leg: the flexure alone, without the tubing's drag (which the paper left out).
  const Result r =
      run("step-response --set hip.stiffness=0.094 --set hip.damping=4.324e-4 "
          "--set extensions.hip_tubing_drag.enabled=false 2>/dev/null");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  const double t = j["simulated"]["t_max_overshoot"].get<double>();
  const double ideal = j["oscillator"]["t_max_overshoot"].get<double>();
  EXPECT_NEAR(t, ideal, 0.02 * ideal);
  EXPECT_NEAR(t, 0.055, 0.004);  // paper: maximum overshoot at 55 ms for the 0.094 N*m/rad leg
}

TEST(Cli, StepResponseOscillatorIncludesTheTubingDrag) {
  // With the tubing's drag on (as in the tubing-drag design, sprawlita_tubing_drag.json) the leg is more damped, and
  // the comparison oscillator's damping is the sum of both dampers.
  const Result r =
      run("step-response --leg 2 --set hip.stiffness=0.094 --set hip.damping=4.324e-4 "
          "--set extensions.hip_tubing_drag.enabled=true "
          "--set extensions.hip_tubing_drag.damping=1.25e-3 2>/dev/null");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  const double zeta = j["oscillator"]["damping_ratio"].get<double>();
  // A middle leg (--leg 2): no length offset, so its inertia about the hip is legs.inertia itself.
  EXPECT_NEAR(zeta, (4.324e-4 + 1.25e-3) / (2.0 * std::sqrt(0.094 * 2.8e-5)), 1e-9);
  const double t = j["simulated"]["t_max_overshoot"].get<double>();
  EXPECT_NEAR(t, j["oscillator"]["t_max_overshoot"].get<double>(), 0.03 * t);
  EXPECT_GT(t, 0.060);  // later than the flexure-only 55 ms
}

TEST(Cli, StepResponseOscillatorHasTheLegsOwnInertia) {
  // The shipped design's front legs are 3.3 mm shorter than the middle ones (legs.front.length_offset),
  // so less inertia about the hip: their oscillator must be their own, not legs.inertia's. Nearly
  // undamped, gravity off (the default): the simulated leg is then the linear oscillator up to the
  // rod resting slightly into its stop and the integrator (tests/physics_bullet/hip_vibration_test.cpp).
  const std::string design = std::string(SPRAWL_SOURCE_DIR) + "/data/designs/sprawlita.json";
  std::array<double, 2> ideal{};
  for (int i = 0; i < 2; ++i) {
    const int leg = i == 0 ? 0 : 2;  // L1 (front), L2 (middle)
    const Result r = run("step-response " + design + " --leg " + std::to_string(leg) +
                         " --set hip.stiffness=0.094 --set hip.damping=1e-7 "
                         "--set extensions.hip_tubing_drag.enabled=false 2>/dev/null");
    ASSERT_EQ(r.code, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    const double t = j["simulated"]["t_max_overshoot"].get<double>();
    ideal[i] = j["oscillator"]["t_max_overshoot"].get<double>();
    std::printf("[ measured ] leg %d: first overshoot %.5f s simulated, %.5f s oscillator (%+.3f %%)\n", leg, t,
                ideal[i], 100 * (t / ideal[i] - 1));
    EXPECT_NEAR(t, ideal[i], 0.01 * ideal[i]) << "leg " << leg;
  }
  // sqrt of the inertia ratio: 2.70e-5 / 2.8e-5 kg*m^2 gives 1.7 % sooner for the front leg.
  EXPECT_LT(ideal[0], 0.99 * ideal[1]) << "the front leg's oscillator is the middle leg's: a common inertia";
}

TEST(Cli, DoeRunsAStudyAndAnalyzeReadsIt) {
  const std::string dir = ::testing::TempDir() + "/doe_cli";
  const std::string study = write_temp("tiny_study.json", R"({
    "name": "tiny",
    "base": {"design": ")" + std::string(SPRAWL_SOURCE_DIR) + R"(/data/designs/sprawlita.json"},
    "factors": [{"path": "gait.stride_period", "unit": "s", "levels": [0.10, 0.13]}],
    "design": {"type": "full_factorial"},
    "responses": ["speed", "period1"],
    "simulation": {"duration": 1.6, "transient": 0.8}})");
  std::system(("rm -rf " + dir).c_str());
  const Result r = run("doe " + study + " --out " + dir + " --jobs 2 --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir + "/results.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["rows"].size(), 2u);
  EXPECT_EQ(j["rows"][1]["gait.stride_period"], 0.13);
  EXPECT_GT(j["rows"][1]["speed"].get<double>(), 0.05);
  // Run again: everything is in the journal, nothing is simulated, the table is the same.
  std::ifstream before_file(dir + "/results.csv");
  const std::string before((std::istreambuf_iterator<char>(before_file)), {});
  ASSERT_EQ(run("doe " + study + " --out " + dir + " --quiet").code, 0);
  std::ifstream after_file(dir + "/results.csv");
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(after_file)), {}), before);
  const Result a = run("analyze " + dir + "/results.json");
  EXPECT_EQ(a.code, 0) << a.out;
  EXPECT_THAT(a.out, HasSubstr("gait.stride_period"));
}

TEST(Cli, RunOverItsWallTimeLimitIsATimeoutRowNotAStop) {
  const std::string dir = ::testing::TempDir() + "/doe_timeout";
  const std::string study = write_temp("timeout_study.json", R"({
    "name": "timeout",
    "factors": [{"path": "gait.stride_period", "unit": "s", "levels": [0.10, 0.13]}],
    "design": {"type": "full_factorial"},
    "responses": ["speed"],
    "simulation": {"duration": 1.6, "transient": 0.8, "max_wall_s": 1e-9}})");
  std::system(("rm -rf " + dir).c_str());
  const Result r = run("doe " + study + " --out " + dir + " --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir + "/results.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["rows"].size(), 2u);
  for (const auto& row : j["rows"]) {
    EXPECT_EQ(row["status"], "timeout");
    EXPECT_THAT(row["failure_reason"].get<std::string>(), HasSubstr("timeout"));
  }
}

// A backward runner (the Fig. 7 study's cell with the legs' intersection 4 cm behind the middle
// hips, tests/physics_bullet/backward_runner_test.cpp) is a DOE row of status "unstable" whose
// reason starts with the metrics' "backward" (apps/evaluator.h), not an ok row with a fast speed;
// the cell 6 cm ahead of the hips runs nose first, status ok.
TEST(Cli, DoeCountsABackwardRunnerUnstable) {
  const std::string dir = ::testing::TempDir() + "/doe_backward";
  const std::string study = write_temp("backward_study.json", R"({
    "name": "backward",
    "base": {"design": ")" + std::string(SPRAWL_SOURCE_DIR) + R"(/data/designs/outdoor_sprawl.json",
             "set": {"hip.stiffness": 0.094, "hip.damping": 4.324e-4, "legs.intersection.z": 0.24}},
    "factors": [{"path": "legs.intersection.x", "unit": "m", "levels": [-0.04, 0.06]}],
    "design": {"type": "full_factorial"},
    "responses": ["speed"],
    "simulation": {"duration": 6.0, "transient": 4.0}})");
  std::system(("rm -rf " + dir).c_str());
  const Result r = run("doe " + study + " --out " + dir + " --jobs 2 --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir + "/results.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["rows"].size(), 2u);
  for (const auto& row : j["rows"]) {
    const bool back = row["legs.intersection.x"].get<double>() < 0;
    EXPECT_EQ(row["status"], back ? "unstable" : "ok") << row.dump();
    if (back) {
      EXPECT_THAT(row["failure_reason"].get<std::string>(), HasSubstr("backward: ")) << row.dump();
      EXPECT_LT(row["speed"].get<double>(), -0.4) << row.dump();
    } else {
      EXPECT_GT(row["speed"].get<double>(), 0.4) << row.dump();
    }
  }
}

TEST(Cli, OptimizeWritesABestDesignThatSimulateRunsAndResumesFromItsJournal) {
  const std::string dir = ::testing::TempDir() + "/opt_cli";
  std::system(("rm -rf " + dir).c_str());
  const std::string spec = write_temp("tiny_opt.json", R"({
    "name": "tiny",
    "base": {"design": ")" + std::string(SPRAWL_SOURCE_DIR) +
                                                           R"(/data/designs/sprawlita.json"},
    "variables": [{"path": "gait.stride_period", "bounds": [0.10, 0.16]}],
    "objective": {"maximize": "speed"},
    "algorithm": "LN_COBYLA", "max_evaluations": 4,
    "simulation": {"duration": 1.6, "transient": 0.8}})");
  const Result r = run("optimize " + spec + " --out " + dir + " --quiet");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir + "/result.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["found"].get<bool>());
  EXPECT_EQ(j["simulated"].get<int>(), 4);
  const double p = j["best_point"]["gait.stride_period"].get<double>();
  EXPECT_GE(p, 0.10);
  EXPECT_LE(p, 0.16);
  // The best design is a design file: simulate runs it and finds the same speed.
  const Result sim = sprawl::test::run_cli("simulate " + dir + "/best_design.json 2>/dev/null");
  ASSERT_EQ(sim.code, 0) << sim.out;
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(sim.out)["speed"].get<double>(), j["best_objective"].get<double>());
  std::ifstream png(dir + "/convergence.png", std::ios::binary);
  EXPECT_TRUE(png.good()) << "no convergence figure";
  // Started again, every point comes from the journal: nothing is simulated.
  const Result again = run("optimize " + spec + " --out " + dir + " --quiet");
  ASSERT_EQ(again.code, 0) << again.out;
  std::ifstream in2(dir + "/result.json");
  const auto j2 = nlohmann::json::parse(in2);
  EXPECT_EQ(j2["simulated"].get<int>(), 0);
  EXPECT_EQ(j2["best_point"], j["best_point"]);
  // A bad spec is exit 2 naming the key.
  const Result bad = run("optimize " + write_temp("bad_opt.json", R"({"name": "b",
    "variables": [{"path": "gait.stride_period", "bounds": [0.16, 0.10]}]})") +
                         " --out " + dir + "_bad");
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_THAT(bad.out, HasSubstr("bounds"));
}

// The optimize and calibrate journals of version 1 (before the signed speed, 2026-12-24) are
// refused like the doe one (tests/doe/runner_test.cpp): exit 2 with the reason and the advice,
// before any simulation, and the journal is left as it is.
TEST(Cli, OptimizeAndCalibrateRefuseAJournalThatPredatesTheSignedSpeed) {
  const std::string design = std::string(SPRAWL_SOURCE_DIR) + "/data/designs/sprawlita.json";
  const std::string opt = write_temp("v1_opt.json", R"({"name": "v1", "base": {"design": ")" + design + R"("},
    "variables": [{"path": "gait.stride_period", "bounds": [0.10, 0.16]}], "objective": {"maximize": "speed"},
    "algorithm": "LN_COBYLA", "max_evaluations": 2, "simulation": {"duration": 0.5, "transient": 0.1}})");
  const std::string cal =
      write_temp("v1_cal.json", R"({"name": "c", "base": {"design": ")" + design +
                                    R"(", "set": {"simulation.transient": 0.1}, "duration": 0.5},
    "variants": [{"name": "v"}], "parameters": [{"path": "tether.c", "bounds": [0.1, 0.5]}],
    "table2": {"measured": ")" + std::string(SPRAWL_SOURCE_DIR) +
                                    R"(/data/measured/paper_table2.json", "experiment": "table2_model"},
    "shape_periods": {"in_band": [0.1], "out_of_band": [0.09]},
    "weights": {"speed_scale": 0.01, "speed_min": 0.42, "period1": 3, "period1_margin": 0.025, "band_drop": 0.05},
    "lhs": {"samples": 2, "seed": 1}, "refine": {"starts": 1, "max_evaluations": 1, "initial_step": 0.1}})");
  struct Case {
    std::string verb, spec, kind, file;
  };
  for (const Case& c :
       {Case{"optimize", opt, "optimize", "evaluations.jsonl"}, Case{"calibrate", cal, "calibrate", "runs.jsonl"}}) {
    const std::string dir = ::testing::TempDir() + "/v1_" + c.verb;
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    const std::string header = R"({"journal":"sprawl-)" + c.kind +
                               R"(","version":1,"hash":"0"})"
                               "\n";
    std::ofstream(dir + "/" + c.file) << header;
    const Result r = run(c.verb + " " + c.spec + " --out " + dir + " --quiet");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_THAT(r.out, HasSubstr("a sprawl " + c.kind +
                                 " journal of version 1, older than this build's version 2: it predates the signed "
                                 "speed (2026-12-24"));
    EXPECT_THAT(r.out, HasSubstr("use another output directory, or delete the journal to start over"));
    std::ifstream in(dir + "/" + c.file);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), header) << c.verb << ": the journal is untouched";
  }
}

// A robust spec whose explicit uniform interval excludes the design's own value (sprawlita's
// pneumatics.tau = 0.02344 s outside [0.05, 0.06] s) is run with a warning: on stderr even under
// --quiet, and in result.json "warnings" (optimize/uncertainty.h Uncertainty::warnings).
TEST(Cli, OptimizeWarnsOfAnUncertainIntervalThatMissesTheDesignsValue) {
  const std::string dir = ::testing::TempDir() + "/robust_warn";
  std::system(("rm -rf " + dir).c_str());
  const std::string spec = write_temp("robust_warn.json", R"({"name": "rw",
    "base": {"design": ")" + std::string(SPRAWL_SOURCE_DIR) +
                                                              R"(/data/designs/sprawlita.json"},
    "variables": [{"path": "gait.stride_period", "bounds": [0.10, 0.16]}],
    "objective": {"maximize": "speed", "statistic": "mean"},
    "uncertainty": {"parameters": [{"path": "pneumatics.tau", "distribution": "uniform", "bounds": [0.05, 0.06]}],
      "samples": 1, "seed": 1, "fresh_samples": 1},
    "algorithm": "LN_COBYLA", "max_evaluations": 1, "simulation": {"duration": 0.5, "transient": 0.1}})");
  const std::string err = ::testing::TempDir() + "/robust_warn.err";
  const Result r = sprawl::test::run_cli("optimize " + spec + " --out " + dir + " --quiet >/dev/null 2>" + err);
  ASSERT_EQ(r.code, 0);
  std::ifstream e(err);
  const std::string stderr_text((std::istreambuf_iterator<char>(e)), std::istreambuf_iterator<char>());
  const std::string what =
      "uncertainty.parameters[0]: pneumatics.tau: the design's nominal value 0.02344 lies "
      "outside the uniform's bounds [0.05, 0.06]";
  EXPECT_THAT(stderr_text, HasSubstr("sprawl optimize: warning: "));
  EXPECT_THAT(stderr_text, HasSubstr(what));
  std::ifstream in(dir + "/result.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("warnings"));
  ASSERT_EQ(j["warnings"].size(), 1u);
  EXPECT_THAT(j["warnings"][0].get<std::string>(), HasSubstr(what));
}

TEST(Cli, ScoreAndPlotReadAStudy) {
  const std::string dir = ::testing::TempDir() + "/score_cli";
  std::system(("rm -rf " + dir).c_str());
  const std::string study = write_temp("score_study.json", R"({
    "name": "score",
    "factors": [{"path": "gait.stride_period", "unit": "s", "levels": [0.10, 0.13, 0.16]}],
    "design": {"type": "full_factorial"},
    "responses": ["speed", "speed_min", "speed_max", "period1", "delta_com_z", "delta_theta_front",
                  "delta_theta_middle", "delta_theta_rear", "delta_pitch", "mean_pitch"],
    "simulation": {"duration": 1.6, "transient": 0.8}})");
  ASSERT_EQ(run("doe " + study + " --out " + dir + " --quiet").code, 0);
  const Result score = run("score " + dir + "/results.json --measured " + std::string(SPRAWL_SOURCE_DIR) +
                           "/data/measured/paper_table2.json --experiment table2_model --top 2");
  ASSERT_EQ(score.code, 0) << score.out;
  EXPECT_THAT(score.out, HasSubstr("3 runs scored"));
  EXPECT_THAT(score.out, HasSubstr("delta_theta_front"));
  EXPECT_EQ(run("score " + dir + "/results.json --measured " + std::string(SPRAWL_SOURCE_DIR) +
                "/data/measured/paper_table2.json --experiment nope")
                .code,
            2);
  const Result plot = run("plot " + dir + "/results.json --figure stride_period --out " + dir + "/fig4.png");
  ASSERT_EQ(plot.code, 0) << plot.out;
  std::ifstream png(dir + "/fig4.png", std::ios::binary);
  char sig[8] = {};
  png.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  EXPECT_EQ(run("plot " + dir + "/results.json --figure fig99").code, 2);
}

TEST(Cli, SynthSimulatesMeasuredDataWithSeededNoise) {
  const std::string exp = write_temp("experiments.json", R"({
    "experiments": [{"id": "T100", "conditions": {"gait.stride_period": 0.10}},
                    {"id": "T130", "conditions": {"gait.stride_period": 0.13}}],
    "observables": ["speed", "mean_pitch"], "simulation": {"duration": 1.6, "transient": 0.8}})");
  const std::string exact = ::testing::TempDir() + "/synth0.json", noisy = ::testing::TempDir() + "/synth1.json";
  ASSERT_EQ(run("synth --experiments " + exp + " --noise 0 --out " + exact).code, 0);
  ASSERT_EQ(run("synth --experiments " + exp + " --noise 0.05 --seed 7 --out " + noisy).code, 0);
  std::ifstream a(exact), b(noisy);
  const auto ja = nlohmann::json::parse(a), jb = nlohmann::json::parse(b);
  // Without noise the observation is the simulation's value at that condition.
  const Result sim = sprawl::test::run_cli(
      "simulate --set gait.stride_period=0.13 --duration 1.6 --set simulation.transient=0.8 2>/dev/null");
  EXPECT_EQ(ja["experiments"][1]["observations"]["speed"]["value"].get<double>(),
            nlohmann::json::parse(sim.out)["speed"].get<double>());
  // With noise the value moves by about sigma = 5 % of it, and the same seed gives the same data.
  const double v0 = ja["experiments"][1]["observations"]["speed"]["value"].get<double>();
  const double v1 = jb["experiments"][1]["observations"]["speed"]["value"].get<double>();
  const double sigma = jb["experiments"][1]["observations"]["speed"]["sigma"].get<double>();
  EXPECT_NEAR(sigma, 0.05 * v0, 1e-12);
  EXPECT_NE(v1, v0);
  EXPECT_LT(std::abs(v1 - v0), 5 * sigma);
  EXPECT_EQ(run("synth --experiments " + exp + " --noise 0.05 --seed 7").out,
            run("synth --experiments " + exp + " --noise 0.05 --seed 7").out);
  // Bad input names the key.
  const Result bad = run("synth --experiments " + write_temp("bad_exp.json", R"({"experiments": [{"id": "a"}],
    "observables": ["sped"]})"));
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_THAT(bad.out, HasSubstr("sped"));
  EXPECT_EQ(run("synth --experiments " + write_temp("bad_exp2.json", R"({"observables": ["speed"]})")).code, 2);
}

TEST(Cli, BadStudyExitsTwoNamingTheKey) {
  const Result path = run("doe " + write_temp("bad_path.json", R"({"name": "b",
    "factors": [{"path": "hip.stifness", "unit": "N*m/rad", "levels": [0.05, 0.1]}],
    "design": {"type": "full_factorial"}, "responses": ["speed"]})") +
                          " --out " + ::testing::TempDir() + "/bad1");
  EXPECT_EQ(path.code, 2) << path.out;
  EXPECT_THAT(path.out, HasSubstr("hip.stiffness"));  // the nearest valid path
  const Result empty = run("doe " + write_temp("empty_levels.json", R"({"name": "b",
    "factors": [{"path": "hip.stiffness", "unit": "N*m/rad", "levels": []}],
    "design": {"type": "full_factorial"}, "responses": ["speed"]})") +
                           " --out " + ::testing::TempDir() + "/bad2");
  EXPECT_EQ(empty.code, 2) << empty.out;
  EXPECT_THAT(empty.out, HasSubstr("levels"));
  EXPECT_EQ(run("analyze /nonexistent/results.json").code, 2);
}

}  // namespace
