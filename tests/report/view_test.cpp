// sprawl view (report/view.h, docs/viewer.md): the page inlines three.js and embeds every frame,
// draws the design's geometry, splits contact forces into normal and friction, shows a failed
// run's status, and bad input is an InputError (exit 2) that names the file.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/files.h"
#include <nlohmann/json.hpp>

#include "report/view.h"
#include "core/error.h"
#include "core/robot_model.h"
#include "core/trajectory_io.h"
#include "tests/apps/cli_util.h"

namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using namespace sprawl;

const char* kFakeThree = "/* fake three.js */ var THREE = {REVISION: '111-test'};";

Trajectory walking(int rows, double dt = 1e-3) {
  Trajectory tr;
  for (int i = 0; i < rows; ++i) {
    Sample s;
    s.t = i * dt;
    s.pos = {0.3 * s.t, 0.0, 0.03};
    s.vel = {0.3, 0.0, 0.0};
    s.valve = {1, 0, 0, 1, 1, 0};
    s.contact_force[0] = {0.5, 0.1, 2.0};
    s.penetration[0] = 1e-4;
    s.contact_point[0] = {0.06, 0.05, 0.0};
    tr.samples.push_back(s);
  }
  return tr;
}

view::RunPage page_of(const Trajectory& tr, double duration) {
  view::RunPage p;
  p.trajectory = tr;
  p.trajectory_source = "walk.csv";
  p.design.simulation.duration = duration;
  p.design_source = "test design";
  p.three_js = kFakeThree;
  return p;
}

// The JSON embedded in a page.
nlohmann::json embedded(const std::string& page) {
  const std::string open = "<script type=\"application/json\" id=\"sprawl-data\">";
  const std::size_t a = page.find(open);
  EXPECT_NE(a, std::string::npos);
  const std::size_t b = page.find("</script>", a);
  return nlohmann::json::parse(page.substr(a + open.size(), b - a - open.size()));
}

std::string temp_path(const std::string& name) { return ::testing::TempDir() + "/view_test_" + name; }

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = temp_path(name);
  std::ofstream(path) << text;
  return path;
}

using sprawl::test::read_file;

TEST(View, PageInlinesThreeAndEmbedsEveryFrame) {
  const std::string page = view::build_run_page(page_of(walking(501), 0.5));
  EXPECT_THAT(page, HasSubstr(kFakeThree));
  EXPECT_THAT(page, Not(HasSubstr("/*@SPRAWL")));   // every placeholder filled
  EXPECT_THAT(page, Not(HasSubstr("src=\"http")));  // nothing from the network
  const nlohmann::json d = embedded(page);
  EXPECT_EQ(d["meta"]["frames"], 501);
  EXPECT_EQ(d["meta"]["stride"], 1);
  EXPECT_EQ(d["frames"]["t"].size(), 501u);
  EXPECT_EQ(d["frames"]["pos"].size(), 3u * 501);
  EXPECT_EQ(d["frames"]["hip_q"].size(), 6u * 501);
  EXPECT_EQ(d["frames"]["fn"].size(), 10u * 501);
  EXPECT_EQ(d["frames"]["ff"].size(), 30u * 501);
  EXPECT_FALSE(d["meta"]["failed"]);
  EXPECT_NEAR(d["frames"]["pos"][3 * 500].get<double>(), 0.15, 1e-5);
}

TEST(View, LongRunsAreDecimatedKeepingTheLastRow) {
  const int rows = 2 * view::kMaxFrames + 8;  // k = 3; row 12007 is off the grid of every 3rd
  const nlohmann::json d = view::run_page_data(page_of(walking(rows, 1e-4), (rows - 1) * 1e-4));
  const int stride = d["meta"]["stride"];
  EXPECT_EQ(stride, 3);
  EXPECT_EQ(d["meta"]["frames"], (rows + stride - 1) / stride + 1);  // ceil(rows/k) plus the last row
  EXPECT_NEAR(d["frames"]["t"].back().get<double>(), (rows - 1) * 1e-4, 1e-9);
  EXPECT_LE(d["meta"]["frames"].get<int>(), view::kMaxFrames + 1);
}

TEST(View, ContactForceSplitsIntoNormalAndFriction) {
  nlohmann::json d = view::run_page_data(page_of(walking(3), 0.002));
  EXPECT_NEAR(d["frames"]["fn"][0].get<double>(), 2.0, 1e-9);
  EXPECT_NEAR(d["frames"]["ff"][0].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(d["frames"]["ff"][1].get<double>(), 0.1, 1e-9);
  EXPECT_NEAR(d["frames"]["ff"][2].get<double>(), 0.0, 1e-9);
  EXPECT_EQ(d["frames"]["fn"][1], 0.0);  // a sphere out of contact

  view::RunPage p = page_of(walking(3), 0.002);  // on a 10 deg incline the normal tilts about y
  p.design.environment.ground.incline_deg = 10.0;
  d = view::run_page_data(p);
  const double a = 10.0 * M_PI / 180.0, fn = -0.5 * std::sin(a) + 2.0 * std::cos(a);
  EXPECT_NEAR(d["frames"]["fn"][0].get<double>(), fn, 1e-3);
  const double fx = d["frames"]["ff"][0], fz = d["frames"]["ff"][2];
  EXPECT_NEAR(-fx * std::sin(a) + fz * std::cos(a), 0.0, 2e-3) << "friction lies in the ground plane";
}

TEST(View, GeometryComesFromTheDesign) {
  view::RunPage p = page_of(walking(3), 0.002);
  p.design.body.length = 0.21;
  p.design.legs.length = 0.071;
  p.design.hips.y = 0.036;
  const RobotModel m = compile_model(p.design);
  const nlohmann::json g = view::run_page_data(p)["geometry"];
  EXPECT_DOUBLE_EQ(g["body"]["length"].get<double>(), 0.21);
  EXPECT_DOUBLE_EQ(g["leg_length"].get<double>(), 0.071);
  for (int i = 0; i < kLegs; ++i)
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(g["legs"][i]["hip"][a].get<double>(), m.legs[i].hip[a], 1e-6);
      EXPECT_NEAR(g["legs"][i]["dir"][a].get<double>(), m.legs[i].dir[a], 1e-6);
      EXPECT_NEAR(g["legs"][i]["axis"][a].get<double>(), m.legs[i].axis[a], 1e-6);
    }
}

TEST(View, FailedRunShowsItsStatusAndTheMoment) {
  view::RunPage p = page_of(walking(200), 3.0);  // 0.2 s of a 3 s run
  p.summary = {{"status", "flip"}, {"failure_reason", "pitch 61 deg > 60 deg"}, {"speed", nullptr}};
  const std::string page = view::build_run_page(p);
  const nlohmann::json d = embedded(page);
  EXPECT_EQ(d["meta"]["status"], "flip");
  EXPECT_TRUE(d["meta"]["failed"]);
  EXPECT_TRUE(d["meta"]["ended_early"]);
  EXPECT_NEAR(d["meta"]["failed_at"].get<double>(), 0.199, 1e-9);
  EXPECT_EQ(d["meta"]["failure_reason"], "pitch 61 deg > 60 deg");
  EXPECT_EQ(d["summary"]["status"], "flip");

  view::RunPage stall = page_of(walking(3001), 3.0);  // the full duration, but the summary says stall
  stall.summary = {{"status", "stall"}};
  const nlohmann::json s = view::run_page_data(stall);
  EXPECT_TRUE(s["meta"]["failed"]);
  EXPECT_FALSE(s["meta"]["ended_early"]);
  EXPECT_TRUE(s["meta"]["failed_at"].is_null());
}

TEST(View, ScriptEndingTextIsEscaped) {
  view::RunPage p = page_of(walking(2), 0.001);
  p.trajectory_source = "</script><b>x.csv";
  const std::string page = view::build_run_page(p);
  EXPECT_THAT(page, Not(HasSubstr("</script><b>")));
  EXPECT_EQ(embedded(page)["meta"]["trajectory_source"], "</script><b>x.csv");
  EXPECT_EQ(view::script_safe("a</SCRIPT>b<!--c"), "a<\\/SCRIPT>b\\u003c!--c");
}

TEST(View, StudyPageEmbedsRowsAndLinks) {
  const nlohmann::json results = {{"columns", {{{"name", "run_index"}, {"unit", "-"}, {"role", "meta"}}}},
                                  {"rows", {{{"run_index", 0}}, {{"run_index", 1}}}}};
  const std::string page = view::build_study_page(results, {"", "runs/1.html"}, "mystudy");
  const nlohmann::json d = embedded(page);
  EXPECT_EQ(d["rows"].size(), 2u);
  EXPECT_EQ(d["links"][1], "runs/1.html");
  EXPECT_EQ(d["title"], "mystudy");
}

// ---- the CLI ----------------------------------------------------------------------------------

sprawl::test::CliResult cli(const std::string& args) { return sprawl::test::run_cli(args + " 2>&1"); }

// `sprawl ARGS` with one environment variable set (ENV=VALUE).
sprawl::test::CliResult cli_env(const std::string& env, const std::string& args) {
  const std::string cmd = env + " " + SPRAWL_CLI + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string fake_three() { return write_file("three.js", kFakeThree); }

TEST(ViewCli, Help) {
  const auto r = cli("view --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("--summary"));
  EXPECT_THAT(r.out, HasSubstr("results.json"));
}

TEST(ViewCli, RunPageFromASimulation) {
  const std::string csv = temp_path("run.csv"), json = temp_path("run.json"), html = temp_path("run.html");
  ASSERT_EQ(cli("simulate --duration 0.3 --set simulation.transient=0 --set legs.length=0.07 --trajectory " + csv +
                " --out " + json)
                .code,
            0);
  const auto r = cli("view " + csv + " --summary " + json + " --out " + html);
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string page = read_file(html);
  EXPECT_THAT(page, HasSubstr("REVISION=\"111\"")) << "Debian's three.js r111, inlined";
  std::ifstream in(csv);
  const Trajectory tr = read_trajectory_csv(in, csv);
  const nlohmann::json d = embedded(page);
  EXPECT_EQ(d["meta"]["frames"].get<std::size_t>(), tr.samples.size());
  EXPECT_DOUBLE_EQ(d["geometry"]["leg_length"].get<double>(), 0.07) << "the design as run, from the summary";
  EXPECT_EQ(d["summary"].count("scenario"), 0u);
}

TEST(ViewCli, BadInputIsExitTwoNamingTheFile) {
  const std::string out = " --out " + temp_path("bad.html");
  auto r = cli_env("SPRAWL_THREE_JS=" + fake_three(), "view /nonexistent/run.csv" + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr("/nonexistent/run.csv"));

  const std::string bad_csv = write_file("bad.csv", "t,x,y\n0,1,2\n");
  r = sprawl::test::run_cli("view " + bad_csv + out + " 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr(bad_csv));

  std::ostringstream good;
  write_trajectory_csv(walking(5), good);
  const std::string csv = write_file("ok.csv", good.str());
  const std::string no_scenario = write_file("noscenario.json", R"({"status": "ok"})");
  r = cli("view " + csv + " --summary " + no_scenario + out);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr(no_scenario));
  EXPECT_THAT(r.out, HasSubstr("scenario"));

  const std::string malformed = write_file("malformed.json", "{\"status\": ");
  r = cli("view " + csv + " --summary " + malformed + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.out, HasSubstr(malformed));

  r = sprawl::test::run_cli("view " + ::testing::TempDir() + out + " 2>&1");  // a folder without results.json
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("results.json"));
}

// An optimizer's folder: the history table, and the best point's row linked to a run page that is
// the best design simulated again, bit for bit the optimizer's evaluation.
TEST(ViewCli, OptimizerFolderLinksTheBestRun) {
  // A folder of this run's own: the test's temp dir is shared by every build on the machine.
  std::string tmpl = temp_path("opt_XXXXXX");
  const std::string dir = std::string(mkdtemp(tmpl.data())) + "/opt";
  const std::string spec =
      write_file("opt_spec.json", R"({"name": "view_test", "base": {"design": ")" + std::string(SPRAWL_SOURCE_DIR) +
                                      R"(/data/designs/sprawlita.json"},
    "variables": [{"path": "hip.stiffness", "bounds": [0.05, 0.12]}],
    "objective": {"maximize": "speed"}, "algorithm": "LN_COBYLA", "max_evaluations": 3, "seed": 1,
    "simulation": {"duration": 0.4, "transient": 0.1}})");
  auto r = sprawl::test::run_cli("optimize " + spec + " --out " + dir + " --jobs 1 2>&1");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string html = temp_path("opt.html");
  r = cli_env("SPRAWL_THREE_JS=" + fake_three(), "view " + dir + " --out " + html);
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string page = read_file(html);
  EXPECT_THAT(page, HasSubstr("best_run.html"));
  EXPECT_THAT(page, HasSubstr("hip.stiffness"));
  const nlohmann::json result = nlohmann::json::parse(read_file(dir + "/result.json"));
  const nlohmann::json best = nlohmann::json::parse(read_file(dir + "/best_run.json"));
  ASSERT_TRUE(result["found"].get<bool>());
  EXPECT_EQ(best["speed"].get<double>(), result["best_objective"].get<double>());
  EXPECT_THAT(read_file(dir + "/best_run.html"), HasSubstr("sprawl-data"));

  std::remove((dir + "/result.json").c_str());  // a search that did not finish
  r = cli_env("SPRAWL_THREE_JS=" + fake_three(), "view " + dir + " --out " + html);
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("result.json"));
}

TEST(ViewCli, MissingThreeJsIsExitTwoNamingThePath) {
  std::ostringstream good;
  write_trajectory_csv(walking(5), good);
  const std::string csv = write_file("ok2.csv", good.str());
  const auto r = cli_env("SPRAWL_THREE_JS=/nonexistent/three.min.js", "view " + csv + " --out " + temp_path("x.html"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("/nonexistent/three.min.js"));
  EXPECT_THAT(r.out, HasSubstr("libjs-three"));
}

}  // namespace
