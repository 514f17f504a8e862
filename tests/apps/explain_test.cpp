// `sprawl explain` on the simulator with an effect hidden in synthetic data (docs/explain.md,
// "Hidden-effect tests"): data synthesized by `sprawl synth` from the calibrated Table 2 design
// plus one candidate at a realistic magnitude with 2 % noise; explain from that design must name
// the candidate, fit its parameter within 25 % and at least halve the held-out cost. Short runs
// (1.6 s, three stride periods) keep each case near half a minute on two cores.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/apps/cli_util.h"

namespace {

namespace fs = std::filesystem;
using sprawl::test::run_cli;

// run_cli with environment assignments (NAME=VALUE ...) before the command.
sprawl::test::CliResult run_cli_env(const std::string& env, const std::string& args) {
  return sprawl::test::run_shell((env.empty() ? "" : "env " + env + " ") + std::string(SPRAWL_CLI) + " " + args);
}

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

// `--journal FILE` (docs/explain.md "Journal and resume") on a tiny physical case: two experiments,
// two candidates, one start each and no nuisance shift (100 runs, not 170: the journal's contract
// does not depend on how many phases the explain has), 0.45 s runs (the same 100 runs and cause as 0.6 s). The reports
// compared are the report files minus what depends on the invocation (wall times; the runs read back or simulated now).
std::string invocation_free(const fs::path& report) {
  std::ifstream in(report);
  nlohmann::ordered_json r = nlohmann::ordered_json::parse(in);
  for (const char* k : {"elapsed_s", "run_seconds_by_phase", "runs_journaled", "runs_simulated"}) r.erase(k);
  return r.dump(1);
}

nlohmann::json report_of(const fs::path& report) {
  std::ifstream in(report);
  return nlohmann::json::parse(in);
}

std::string text_of(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

long lines_of(const fs::path& file) {
  const std::string t = text_of(file);
  return static_cast<long>(std::count(t.begin(), t.end(), '\n'));
}

TEST(ExplainCli, AJournalResumesACrashedOrStoppedRunToTheSameReport) {
  const fs::path d = scratch("journal");
  std::ofstream(d / "M.json") << R"({"name": "tiny", "experiments": [
      {"id": "a", "conditions": {"gait.stride_period": 0.13}, "observations": {"speed": {"value": 0.3, "sigma": 0.05}}},
      {"id": "b", "conditions": {"gait.stride_period": 0.15}, "observations": {"speed": {"value": 0.3, "sigma": 0.05}}}]})";
  const std::string base = "explain " + kDesign +
                           " --set simulation.duration=0.45 --set simulation.transient=0.1 --measured " +
                           (d / "M.json").string() +
                           " --scan 2 --fold-evaluations 1 --max-evaluations 3 --candidates com_offset,valve_delay "
                           "--starts 1 --nuisance none --propose gait.stride_period=0.13 --figure " +
                           (d / "f.png").string();
  const auto explain = [&](const std::string& name, const std::string& args, const std::string& env = "") {
    return run_cli_env(
        env, base + " --out " + (d / (name + ".json")).string() + " " + args + " 2>" + (d / (name + ".err")).string());
  };
  // The uninterrupted run without a journal.
  auto r = explain("plain", "--jobs 2");
  ASSERT_EQ(r.code, 0) << text_of(d / "plain.err");
  const std::string plain = invocation_free(d / "plain.json");
  const long runs = report_of(d / "plain.json")["runs"].get<long>();
  ASSERT_GT(runs, 20);
  // (a) with a new journal: the same report, every run recorded once (+ the header line).
  const fs::path j1 = d / "j1.jsonl";
  r = explain("fresh", "--jobs 2 --journal " + j1.string());
  ASSERT_EQ(r.code, 0) << text_of(d / "fresh.err");
  EXPECT_EQ(invocation_free(d / "fresh.json"), plain);
  EXPECT_EQ(report_of(d / "fresh.json")["runs_journaled"], 0);
  EXPECT_EQ(lines_of(j1), runs + 1);
  EXPECT_NE(r.out.find("0 read back from the journal"), std::string::npos) << r.out;
  // (e) --jobs 1 with its own journal: the same report.
  r = explain("one_job", "--jobs 1 --journal " + (d / "j1b.jsonl").string());
  ASSERT_EQ(r.code, 0) << text_of(d / "one_job.err");
  EXPECT_EQ(invocation_free(d / "one_job.json"), plain);
  // (b) killed (SIGKILL) right after its 25th journal line, then rerun on the same journal: the
  // same report, 25 runs read back and only the others simulated.
  const fs::path j2 = d / "j2.jsonl";
  r = explain("killed", "--jobs 2 --journal " + j2.string(), "SPRAWL_EXPLAIN_TEST_DIE_AFTER=25");
  EXPECT_NE(r.code, 0);
  EXPECT_FALSE(fs::exists(d / "killed.json"));
  ASSERT_EQ(lines_of(j2), 26);
  r = explain("resumed", "--jobs 2 --journal " + j2.string());
  ASSERT_EQ(r.code, 0) << text_of(d / "resumed.err");
  EXPECT_EQ(invocation_free(d / "resumed.json"), plain);
  EXPECT_EQ(report_of(d / "resumed.json")["runs_journaled"], 25);
  EXPECT_EQ(report_of(d / "resumed.json")["runs_simulated"], runs - 25);
  EXPECT_NE(text_of(d / "resumed.err").find("resumed 25 runs"), std::string::npos) << text_of(d / "resumed.err");
  EXPECT_EQ(lines_of(j2), runs + 1);
  // (b) stopped by --max-time, then resumed without it: the same report (how far the first got
  // depends on the machine; the resumed report does not). 0.2 s: the whole explain takes 1.5 s at
  // load 6 on 2 cores (0.6 s estimated idle), and the first runs start before any limit is checked.
  const fs::path j3 = d / "j3.jsonl";
  r = explain("stopped", "--jobs 2 --max-time 0.2 --journal " + j3.string());
  ASSERT_EQ(r.code, 0) << text_of(d / "stopped.err");
  EXPECT_EQ(report_of(d / "stopped.json")["time_limit_reached"], true) << "the premise: --max-time stopped it";
  r = explain("stopped_resumed", "--jobs 2 --journal " + j3.string());
  ASSERT_EQ(r.code, 0) << text_of(d / "stopped_resumed.err");
  EXPECT_EQ(invocation_free(d / "stopped_resumed.json"), plain);
  const auto sr = report_of(d / "stopped_resumed.json");
  EXPECT_EQ(sr["runs_journaled"].get<long>() + sr["runs_simulated"].get<long>(), runs);
  EXPECT_GT(sr["runs_journaled"].get<long>(), 0) << "the stopped explain journaled some runs";
  EXPECT_LT(sr["runs_journaled"].get<long>(), runs) << "and not all of them";
  // (c) a torn last line (a kill mid-write): dropped with a note, that one run simulated again.
  const std::string whole = text_of(j1);
  std::ofstream(d / "j4.jsonl", std::ios::binary) << whole.substr(0, whole.size() - 30);
  r = explain("torn", "--jobs 2 --journal " + (d / "j4.jsonl").string());
  ASSERT_EQ(r.code, 0) << text_of(d / "torn.err");
  EXPECT_NE(text_of(d / "torn.err").find("incomplete (interrupted write)"), std::string::npos);
  EXPECT_EQ(invocation_free(d / "torn.json"), plain);
  EXPECT_EQ(report_of(d / "torn.json")["runs_simulated"], 1);
  EXPECT_EQ(lines_of(d / "j4.jsonl"), runs + 1) << "the run redone is recorded again";
  // (d) the journal of another design (here: another --set) is refused, naming the file.
  r = explain("foreign", "--set hip.stiffness=0.2 --journal " + j1.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(text_of(d / "foreign.err").find(j1.string() + ": key 'hash'"), std::string::npos)
      << text_of(d / "foreign.err");
  EXPECT_NE(text_of(d / "foreign.err").find("another design"), std::string::npos);
  // A file of the user's whose only line lacks its '\n' is no torn journal header (it is no
  // prefix of the header): refused, naming the file, and left as it was.
  const fs::path precious = d / "precious.txt";  // not precious.json: that is the --out
  std::ofstream(precious, std::ios::binary) << R"({"my":"precious"})";
  r = explain("precious", "--journal " + precious.string());
  EXPECT_EQ(r.code, 2) << text_of(d / "precious.err");
  EXPECT_NE(text_of(d / "precious.err").find(precious.string() + ": key 'line 1'"), std::string::npos)
      << text_of(d / "precious.err");
  EXPECT_EQ(text_of(precious), R"({"my":"precious"})");
  // Damaged lines inside the journal (not its last line) are refused, naming the file and the
  // line, before any run: a record of the wrong JSON type (a number as its status), a line that
  // is no record, and a run recorded twice (the first copy is not silently preferred).
  const std::string header = whole.substr(0, whole.find('\n') + 1);
  const std::string rec2 = whole.substr(header.size(), whole.find('\n', header.size()) + 1 - header.size());
  const std::string rec3 = whole.substr(
      header.size() + rec2.size(), whole.find('\n', header.size() + rec2.size()) + 1 - header.size() - rec2.size());
  nlohmann::ordered_json bad = nlohmann::ordered_json::parse(rec2);  // a real run's key: it would be read back
  bad["summary"]["status"] = 5;
  const std::string typed = bad.dump();
  for (const auto& [name, body, word] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"typed", typed + "\n" + rec3, "line 2"},
           {"middle", "garbage\n" + rec3, "line 2"},
           {"twice", rec2 + rec2 + rec3, "line 3': a run appears twice"}}) {
    const fs::path jd = d / ("j_" + name + ".jsonl");
    std::ofstream(jd, std::ios::binary) << header + body;
    r = explain(name, "--journal " + jd.string());
    EXPECT_EQ(r.code, 2) << name << ": " << text_of(d / (name + ".err"));
    EXPECT_NE(text_of(d / (name + ".err")).find(jd.string() + ": key '" + word), std::string::npos)
        << text_of(d / (name + ".err"));
    EXPECT_EQ(text_of(jd), header + body) << name << ": a refused journal is left as it was";
  }
  // A second process on a journal in use is refused (the test holds its lock).
  const int fd = ::open(j1.c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  r = explain("locked", "--journal " + j1.string());
  ::close(fd);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(text_of(d / "locked.err").find("locked"), std::string::npos) << text_of(d / "locked.err");
  EXPECT_EQ(text_of(j1), whole) << "a refused journal is left as it was";
  fs::remove_all(d);
}

// A refused run's reason is journaled with a fixed label for the design, not its path: the hash
// ignores where the design file is, so a journal read back from another path must not carry
// (or report) the old one.
TEST(ExplainCli, AJournaledRefusalNamesNoDesignPath) {
  const fs::path d = scratch("journal_label");
  std::ofstream(d / "M.json") << R"({"experiments": [
      {"id": "a", "observations": {"speed": {"value": 0.3, "sigma": 0.05}}},
      {"id": "b", "conditions": {"gait.stride_period": 0.15}, "observations": {"speed": {"value": 0.3, "sigma": 0.05}}}]})";
  const fs::path j = d / "j.jsonl";
  const auto r =
      run_cli("explain " + kDesign + " --set simulation.duration=0.35 --set simulation.transient=0.05 --measured " +
              (d / "M.json").string() +
              " --scan 2 --fold-evaluations 1 --max-evaluations 3 --candidates com_offset,valve_delay "
              "--propose gait.stride_period=0.13 --calibrate piston.stop_stiffness=1e4:1e9 --jobs 2 "
              "--figure " +
              (d / "f.png").string() + " --journal " + j.string() + " --out " + (d / "r.json").string() + " 2>" +
              (d / "err").string());
  ASSERT_EQ(r.code, 0) << text_of(d / "err");
  const std::string journal = text_of(j);
  const std::string body = journal.substr(journal.find('\n') + 1);  // the header names the design
  EXPECT_NE(body.find(R"("failure_reason":"design: key 'simulation.dt')"), std::string::npos)
      << "the premise: a stiff piston stop refuses some runs";
  EXPECT_EQ(body.find(kDesign), std::string::npos) << "a record names the design's path";
  fs::remove_all(d);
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
