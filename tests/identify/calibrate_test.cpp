// identify/calibrate.h: J's terms on hand-checkable records, and the search on an analytic
// evaluator (no physics): the same result for --jobs 1 and 2, the same result after a resume from
// a truncated journal, another spec's journal refused, bad spec input an InputError naming the key.
#include "identify/calibrate.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "core/error.h"
#include "core/scenario_io.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;
using sprawl::identify::CalibrationSpec;
using sprawl::identify::joint_cost;
using sprawl::identify::Terms;

sprawl::doe::RunRecord ok_run(double speed, double residual = 0.01, ordered_json extra = ordered_json::object()) {
  sprawl::doe::RunRecord r;
  r.responses = extra;
  r.responses["speed"] = speed;
  r.responses["period1_residual"] = residual;
  return r;
}

sprawl::doe::RunRecord failed_run() {
  sprawl::doe::RunRecord r;
  r.status = "unstable";
  r.failure_reason = "nose_dive: test";
  r.responses = ordered_json::object();
  return r;
}

sprawl::identify::Experiment two_observations() {
  sprawl::identify::Experiment e;
  e.id = "t";
  e.observations = {{"delta_pitch", 1.0, 0.5}, {"mean_pitch", 9.0, 3.0}};
  return e;
}

// Every term by hand: misfit z = (2 - 1)/0.5 = 2 and (6 - 9)/3 = -1 -> 5; band drop: 0.39 m/s at
// an in-band period against 0.95 x 0.40 = 0.38 -> ((0.39 - 0.38)/0.01)^2 = 1; out of band: 0.42
// against v_band = max(0.40, 0.39) -> (0.02/0.01)^2 = 4; level: ((0.42 - 0.40)/0.01)^2 = 4;
// period-1: 3 ln(0.05/0.025) = 3 ln 2; failed: the one failed in-band run, 1000 (the failed
// out-of-band run adds nothing).
TEST(JointCost, EachTermByHand) {
  const sprawl::identify::Weights w;  // 0.01 m/s, 0.42 m/s, 3, 0.025, 5 %
  const ordered_json t2 = {{"delta_pitch", 2.0}, {"mean_pitch", 6.0}};
  const Terms t = joint_cost(two_observations(), w, ok_run(0.40, 0.05, t2), {ok_run(0.39), failed_run()},
                             {ok_run(0.42), failed_run()});
  EXPECT_NEAR(t.misfit_t3, 5.0, 1e-12);
  EXPECT_NEAR(t.shape, 1.0 + 4.0, 1e-9);
  EXPECT_NEAR(t.level, 4.0, 1e-9);
  EXPECT_NEAR(t.period1, 3.0 * std::log(2.0), 1e-12);
  EXPECT_EQ(t.failed, 1000.0);
  EXPECT_NEAR(t.J(), 5.0 + 5.0 + 4.0 + 3.0 * std::log(2.0) + 1000.0, 1e-9);
}

// Slower band edges, a slower outside, a fast reference and a residual inside the margin cost 0.
TEST(JointCost, ZeroWhenEveryTargetHolds) {
  const sprawl::identify::Weights w;
  const ordered_json t2 = {{"delta_pitch", 1.0}, {"mean_pitch", 9.0}};
  const Terms t =
      joint_cost(two_observations(), w, ok_run(0.50, 0.02, t2), {ok_run(0.47), ok_run(0.40)}, {ok_run(0.45)});
  EXPECT_EQ(t.J(), 0.0);
  // The fastest band run sets the out-of-band bar: 0.48 outside against 0.49 inside adds nothing to
  // the band-drop term of 0.49 against 0.95 x 0.50, ((0.49 - 0.475)/0.01)^2 = 1.5^2 ...
  EXPECT_NEAR(joint_cost(two_observations(), w, ok_run(0.50, 0.02, t2), {ok_run(0.49)}, {ok_run(0.48)}).shape,
              1.5 * 1.5, 1e-9);
  // ... and 0.51 outside costs ((0.51 - 0.50)/0.01)^2 = 1.
  EXPECT_NEAR(joint_cost(two_observations(), w, ok_run(0.50, 0.02, t2), {}, {ok_run(0.51)}).shape, 1.0, 1e-9);
}

// A failed reference run: misfit 100, the failures counted, no shape, level or period-1 terms.
TEST(JointCost, FailedReference) {
  const sprawl::identify::Weights w;
  const Terms t = joint_cost(two_observations(), w, failed_run(), {failed_run(), ok_run(0.9)}, {ok_run(2.0)});
  EXPECT_EQ(t.misfit_t3, 100.0);
  EXPECT_EQ(t.failed, 2000.0);
  EXPECT_EQ(t.shape + t.level + t.period1, 0.0);
}

// The optional terms by hand (identify/calibrate.h). c(r) = max(0, ln(min(r, 100 m)/m)), m 0.025.
TEST(JointCost, OptionalTermsByHand) {
  sprawl::identify::Weights w;
  EXPECT_EQ(sprawl::identify::period1_shortfall(w, ok_run(0.5, 0.01)), 0.0);
  EXPECT_NEAR(sprawl::identify::period1_shortfall(w, ok_run(0.5, 0.05)), std::log(2.0), 1e-12);
  EXPECT_NEAR(sprawl::identify::period1_shortfall(w, ok_run(0.5, 10.0)), std::log(100.0), 1e-12);  // capped
  EXPECT_NEAR(sprawl::identify::period1_shortfall(w, failed_run()), std::log(100.0), 1e-12);
  sprawl::doe::RunRecord no_residual = ok_run(0.5);
  no_residual.responses.erase("period1_residual");
  EXPECT_NEAR(sprawl::identify::period1_shortfall(w, no_residual), std::log(100.0), 1e-12);

  // no_failure: 25 per failed run, whatever its speed.
  w.no_failure = 25;
  EXPECT_EQ(sprawl::identify::no_failure_cost(w, {ok_run(0.5), failed_run(), failed_run()}), 50.0);
  EXPECT_EQ(sprawl::identify::no_failure_cost(w, {ok_run(0.5)}), 0.0);

  // band_period1: the two in-band periods nearest 130 ms are 125 and 100 ms (200 ms is left out
  // even though it is the least regular); a failed one adds nothing (it is in `failed`).
  w.band_period1 = 2;
  const std::vector<double> band_t = {0.1, 0.125, 0.2};
  EXPECT_NEAR(
      sprawl::identify::band_period1_cost(w, 0.13, band_t, {ok_run(0.5, 0.1), ok_run(0.5, 0.05), ok_run(0.5, 2)}),
      2 * (std::log(4.0) + std::log(2.0)), 1e-12);
  EXPECT_NEAR(sprawl::identify::band_period1_cost(w, 0.13, band_t, {ok_run(0.5, 0.1), failed_run(), ok_run(0.5, 2)}),
              2 * std::log(4.0), 1e-12);

  // robust: the weight times the mean of c over the perturbed runs.
  sprawl::identify::Robustness r;
  r.weight = 3;
  EXPECT_NEAR(
      sprawl::identify::robust_cost(r, w, {ok_run(0.5, 0.01), ok_run(0.5, 0.1), failed_run(), ok_run(0.5, 0.02)}),
      3.0 * (std::log(4.0) + std::log(100.0)) / 4.0, 1e-12);
  EXPECT_EQ(sprawl::identify::robust_cost(r, w, {}), 0.0);

  // J sums the optional terms with the others.
  Terms t;
  t.misfit_t3 = 1;
  t.no_failure = 2;
  t.band_period1 = 4;
  t.robust = 8;
  EXPECT_EQ(t.J(), 15.0);
}

// The perturbations: within +-relative of each value (of the range where the value is 0), clamped
// to the bounds, the same for every call (common random numbers), different for each k.
TEST(JointCost, PerturbationsAreSeededBoundedAndCommon) {
  sprawl::identify::Robustness r;
  r.samples = 8;
  r.relative = 0.05;
  r.seed = 11;
  const std::vector<sprawl::identify::CalParam> ps = {{"a", "", 0.0, 1.0}, {"b", "", -1.0, 1.0}, {"c", "", 0.0, 2.0}};
  const std::vector<double> x = {0.5, 0.0, 2.0};  // c at its upper bound
  bool any_differs = false, c_below = false;
  for (int k = 0; k < r.samples; ++k) {
    const std::vector<double> p = sprawl::identify::perturbed(r, ps, x, k);
    ASSERT_EQ(p.size(), 3u);
    EXPECT_EQ(p, sprawl::identify::perturbed(r, ps, x, k));
    EXPECT_LE(std::fabs(p[0] - 0.5), 0.05 * 0.5 + 1e-15);
    EXPECT_LE(std::fabs(p[1]), 0.05 * 2.0 + 1e-15);  // x = 0: of the range (2)
    EXPECT_LE(p[2], 2.0);
    EXPECT_GE(p[2], 2.0 - 0.05 * 2.0 - 1e-15);
    c_below = c_below || p[2] < 2.0;
    if (k > 0) any_differs = any_differs || p != sprawl::identify::perturbed(r, ps, x, k - 1);
    for (double u : r.offsets(k, 3)) {
      EXPECT_GE(u, -1.0);
      EXPECT_LT(u, 1.0);
    }
  }
  EXPECT_TRUE(any_differs);
  EXPECT_TRUE(c_below);
  // Another seed, other offsets.
  sprawl::identify::Robustness r2 = r;
  r2.seed = 12;
  EXPECT_NE(r.offsets(0, 3), r2.offsets(0, 3));
}

// One at a time (issue 17's neighbours): 2P perturbations, perturbation 2i - then 2i + moves
// parameter i alone by relative x |x_i| (of the range where x_i = 0), not clamped to the bounds.
TEST(JointCost, OneAtATimeNeighbours) {
  sprawl::identify::Robustness r;
  r.mode = sprawl::identify::Robustness::Mode::OneAtATime;
  r.relative = 0.05;
  r.samples = 4;  // ignored in this mode
  const std::vector<sprawl::identify::CalParam> ps = {{"a", "", 0.0, 1.0}, {"b", "", -1.0, 1.0}, {"c", "", 0.0, 2.0}};
  const std::vector<double> x = {0.5, 0.0, 2.0};  // c at its upper bound
  ASSERT_EQ(r.count(ps.size()), 6);
  const std::vector<double> step = {0.05 * 0.5, 0.05 * 2.0, 0.05 * 2.0};
  for (int k = 0; k < 6; ++k) {
    const std::vector<double> p = sprawl::identify::perturbed(r, ps, x, k);
    ASSERT_EQ(p.size(), 3u);
    EXPECT_EQ(p, sprawl::identify::perturbed(r, ps, x, k));  // deterministic
    const std::size_t moved = static_cast<std::size_t>(k / 2);
    for (std::size_t i = 0; i < 3; ++i) {
      if (i != moved) {
        EXPECT_EQ(p[i], x[i]) << "k " << k << " moved parameter " << i;
      } else {
        EXPECT_NEAR(p[i] - x[i], (k % 2 == 0 ? -1.0 : 1.0) * step[i], 1e-15) << "k " << k;
      }
    }
  }
  EXPECT_NEAR(sprawl::identify::perturbed(r, ps, x, 5)[2], 2.1, 1e-15);  // beyond the bound: not clamped
  // At 0 with a lower bound of 0 (a drag, a length) the minus neighbour stops at 0; with a
  // negative lower bound it moves by the range (b above: -0.1).
  EXPECT_EQ(sprawl::identify::perturbed(r, ps, {0.0, 0.0, 1.0}, 0)[0], 0.0);
  EXPECT_NEAR(sprawl::identify::perturbed(r, ps, {0.0, 0.0, 1.0}, 1)[0], 0.05, 1e-15);
  // A negative value moves by its magnitude: minus is more negative.
  EXPECT_NEAR(sprawl::identify::perturbed(r, ps, {0.5, -0.4, 1.0}, 2)[1], -0.42, 1e-15);
  // Random mode keeps its K.
  r.mode = sprawl::identify::Robustness::Mode::Random;
  EXPECT_EQ(r.count(ps.size()), 4);
}

// The committed specs do not use the optional keys: their hash (and so their journals) is what it
// was before the keys existed (measured 2026-12-19 with the code before them).
TEST(JointCost, CommittedSpecsKeepTheirHash) {
  const auto hash_of = [](const std::string& name) {
    return sprawl::identify::load_calibration_spec(std::string(SPRAWL_SOURCE_DIR) + "/data/calibration/" + name,
                                                   [](const std::string& p) { sprawl::check_parameter_path(p, "t"); })
        .hash;
  };
  EXPECT_EQ(hash_of("joint.json"), "79c0318ba2946888");
  EXPECT_EQ(hash_of("paper_damping.json"), "0d52c9095dbd69c9");
  const CalibrationSpec v2 = sprawl::identify::load_calibration_spec(
      std::string(SPRAWL_SOURCE_DIR) + "/data/calibration/paper_damping_v2.json",
      [](const std::string& p) { sprawl::check_parameter_path(p, "t"); });
  EXPECT_EQ(v2.no_failure.size(), 3u);
  EXPECT_EQ(v2.robustness.samples, 4);
  ASSERT_EQ(v2.start_points.size(), 1u);
  EXPECT_EQ(v2.start_points[0].x.size(), v2.params.size());
  EXPECT_EQ(v2.robustness.mode, sprawl::identify::Robustness::Mode::Random);
  // v3: the one-at-a-time neighbours, from the shipped v2 design.
  const CalibrationSpec v3 = sprawl::identify::load_calibration_spec(
      std::string(SPRAWL_SOURCE_DIR) + "/data/calibration/paper_damping_v3.json",
      [](const std::string& p) { sprawl::check_parameter_path(p, "t"); });
  EXPECT_EQ(v3.robustness.mode, sprawl::identify::Robustness::Mode::OneAtATime);
  EXPECT_EQ(v3.robustness.count(v3.params.size()), 26);
  EXPECT_NE(v3.hash, v2.hash);
  EXPECT_EQ(v3.hash, "7270e1598e93c9f3");  // the journal of the 2026-12-20 search (docs/calibration.md, v3) resumes
}

// The analytic "robot": one parameter x = tether.c in [0, 1], speed peaking at 130 ms and rising
// with x, Table 2 metrics off the paper's by amounts that shrink toward x = 0.6, period-1 residual
// smallest there; x > 0.7 nose-dives at 130 and 160 ms (one LHS point of four always does) (a failure penalty inside
// the bounds).
std::atomic<int> g_calls{0};
sprawl::doe::RunRecord analytic(const sprawl::doe::RunRequest& r) {
  ++g_calls;
  const double x = r.set.at("tether.c").get<double>();
  const double T = r.set.at("gait.stride_period").get<double>();
  sprawl::doe::RunRecord rec;
  if (x > 0.7 && T > 0.125) {
    rec.status = "unstable";
    // The request's index in the text: a record that depended on the order of the runs or on
    // what was already journaled would break the --jobs and resume checks below.
    rec.failure_reason = "nose_dive: analytic, request " + std::to_string(r.run_index);
    rec.responses = ordered_json::object();
    return rec;
  }
  const double d = x - 0.6;
  rec.responses["speed"] = 0.45 + 0.05 * x - 8.0 * (T - 0.13) * (T - 0.13);
  rec.responses["period1_residual"] = 0.01 + 0.2 * d * d;
  rec.responses["delta_com_z"] = 0.0019 * (1 + d);
  rec.responses["delta_theta_front"] = 40.4 * (1 - d);
  rec.responses["delta_theta_middle"] = 30.6;
  rec.responses["delta_theta_rear"] = 15.5 + 10 * d * d;
  rec.responses["delta_pitch"] = 1.3;
  rec.responses["mean_pitch"] = 9.6 * (1 + 0.5 * d);
  rec.responses["wall_time_s"] = 1e-6 * g_calls;  // not deterministic: must not reach the result
  return rec;
}

class CalibrateSearch : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "sprawl_calibrate_XXXXXX";
    dir_ = mkdtemp(tmpl.data());
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write_spec(const std::string& name, int seed, const std::string& extra = "") {
    const std::string src = SPRAWL_SOURCE_DIR;
    const std::string text =
        R"({"name": "tiny", )" + extra + R"("base": {"design": ")" + src +
        R"(/data/designs/sprawlita_tubing_drag.json", "set": {"simulation.transient": 0.1}, "duration": 0.5},
      "variants": [{"name": "a"}, {"name": "b", "set": {"hip.damping": 1e-4}}],
      "parameters": [{"path": "tether.c", "unit": "N*s/m", "bounds": [0.0, 1.0]}],
      "table2": {"measured": ")" +
        src + R"(/data/measured/paper_table2.json", "experiment": "table2_model"},
      "shape_periods": {"in_band": [0.1, 0.16], "out_of_band": [0.09]},
      "weights": {"speed_scale": 0.01, "speed_min": 0.42, "period1": 3.0, "period1_margin": 0.025, "band_drop": 0.05},
      "lhs": {"samples": 4, "seed": )" +
        std::to_string(seed) + R"(},
      "refine": {"starts": 1, "max_evaluations": 6, "initial_step": 0.1}})";
    const std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  // The spec of write_spec with `edit` applied to its JSON.
  std::string write_edited(const std::string& name, int seed, const std::function<void(json&)>& edit) {
    const std::string path = write_spec(name, seed);
    json j;
    {
      std::ifstream in(path);
      std::stringstream ss;
      ss << in.rdbuf();
      j = json::parse(ss.str());
    }
    edit(j);
    std::ofstream(path, std::ios::trunc) << j.dump();
    return path;
  }
  CalibrationSpec load(const std::string& path) {
    return sprawl::identify::load_calibration_spec(path,
                                                   [](const std::string& p) { sprawl::check_parameter_path(p, "t"); });
  }
  sprawl::identify::Outcome run(const CalibrationSpec& s, const std::string& out, int jobs) {
    fs::create_directories(out);
    sprawl::identify::Options o;
    o.jobs = jobs;
    o.quiet = true;
    o.out_dir = out;
    return sprawl::identify::calibrate(s, analytic, o);
  }
  std::string dir_;
};

TEST_F(CalibrateSearch, SameResultForAnyJobsAndAfterResume) {
  const CalibrationSpec s = load(write_spec("s.json", 7));
  const auto a = run(s, dir_ + "/a", 1);
  const auto b = run(s, dir_ + "/b", 2);
  EXPECT_EQ(a.result.dump(), b.result.dump());
  // 2 variants x 4 LHS points, then 2 refinements of at most 6 evaluations, then the best again.
  const auto& evals = a.result["evaluations"];
  EXPECT_GE(evals.size(), 8u + 2u + 1u);
  EXPECT_LE(evals.size(), 8u + 12u + 1u);
  EXPECT_EQ(a.result["best"]["J"], a.result["refined"][0]["J"]);
  for (const auto& e : evals) EXPECT_GE(e["J"].get<double>(), a.best_J);
  EXPECT_TRUE(a.best_set.contains("tether.c"));
  EXPECT_EQ(a.best_set["gait.stride_period"], 0.13);
  EXPECT_EQ(a.journaled, 0u);

  // A kill mid-run: half of the journal, then a torn line. The restart runs the rest only.
  std::ifstream in(dir_ + "/a/runs.jsonl");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 4u);
  fs::create_directories(dir_ + "/c");
  {
    std::ofstream out(dir_ + "/c/runs.jsonl");
    for (std::size_t i = 0; i < lines.size() / 2; ++i) out << lines[i] << "\n";
    out << lines[lines.size() / 2].substr(0, lines[lines.size() / 2].size() / 2);  // torn, no newline
  }
  const int before = g_calls;
  const auto c = run(s, dir_ + "/c", 2);
  EXPECT_EQ(c.result.dump(), a.result.dump());
  EXPECT_EQ(c.journaled, lines.size() / 2 - 1);  // the header is not a run
  EXPECT_EQ(static_cast<std::size_t>(g_calls - before), a.simulated - c.journaled);
  // A kill after the first run: every later run of that LHS chunk is requested at another place.
  fs::create_directories(dir_ + "/e");
  std::ofstream(dir_ + "/e/runs.jsonl") << lines[0] << "\n" << lines[1] << "\n";
  EXPECT_EQ(run(s, dir_ + "/e", 2).result.dump(), a.result.dump());
  // Run again on a complete journal: nothing is simulated.
  const auto d = run(s, dir_ + "/a", 1);
  EXPECT_EQ(d.simulated, 0u);
  EXPECT_EQ(d.result.dump(), a.result.dump());
}

// Without the optional keys the terms are the five of joint.json; with them, J holds the new
// terms, every point runs the extra periods and perturbations, the start point is evaluated first,
// and the search is still the same for any --jobs and after a resume.
TEST_F(CalibrateSearch, OptionalTermsAndStartPoints) {
  const auto plain = run(load(write_spec("p.json", 7)), dir_ + "/p", 1);
  for (const auto& e : plain.result["evaluations"]) {
    EXPECT_EQ(e["terms"].size(), 5u);
    EXPECT_FALSE(e.contains("robust_runs"));
  }
  const std::string path = write_edited("o.json", 7, [](json& j) {
    j["robustness"] = {{"samples", 3}, {"relative", 0.05}, {"seed", 5}, {"weight", 3}};
    j["refine"]["start_points"] = json::array({{{"variant", "b"}, {"x", {{"tether.c", 0.65}}}}});
    j["shape_periods"]["no_failure"] = {0.2, 0.09};
    j["weights"]["no_failure"] = 25;
    j["weights"]["band_period1"] = 1;
  });
  const CalibrationSpec s = load(path);
  ASSERT_EQ(s.start_points.size(), 1u);
  EXPECT_EQ(s.start_points[0].variant, 1u);
  const auto a = run(s, dir_ + "/oa", 1);
  const auto b = run(s, dir_ + "/ob", 2);
  EXPECT_EQ(a.result.dump(), b.result.dump());
  const auto& evals = a.result["evaluations"];
  ASSERT_GT(evals.size(), 3u);
  EXPECT_EQ(evals[0]["phase"], "start");
  EXPECT_EQ(evals[0]["x"]["tether.c"], 0.65);
  for (const auto& e : evals) {
    const auto& t = e["terms"];
    ASSERT_TRUE(t.contains("no_failure") && t.contains("band_period1") && t.contains("robust")) << t.dump();
    double sum = 0;
    for (const auto& [k, v] : t.items()) sum += v.get<double>();
    EXPECT_NEAR(e["J"].get<double>(), sum, 1e-9 * std::max(1.0, sum));
    EXPECT_EQ(e["robust_runs"].size(), 3u);
    EXPECT_EQ(e["no_failure_status"].size(), 2u);
    // The analytic robot fails at 200 ms above x = 0.7: exactly then no_failure is 25.
    const double x = e["x"]["tether.c"].get<double>();
    EXPECT_EQ(t["no_failure"].get<double>(), x > 0.7 ? 25.0 : 0.0) << x;
    EXPECT_EQ(e["no_failure_status"]["0.2"], x > 0.7 ? "unstable" : "ok");
    EXPECT_EQ(e["no_failure_status"]["0.09"], "ok");
  }
  // Runs: per point 130, 100, 160, 90 (out of band and no_failure: one run), 200 ms and 3 perturbations.
  std::ifstream in(dir_ + "/oa/runs.jsonl");
  std::size_t lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_EQ(lines - 1, a.simulated);
  EXPECT_GT(a.simulated, plain.simulated);
  // Resume from half of the journal: the same result.
  std::ifstream in2(dir_ + "/oa/runs.jsonl");
  std::vector<std::string> ls;
  for (std::string l; std::getline(in2, l);) ls.push_back(l);
  fs::create_directories(dir_ + "/oc");
  {
    std::ofstream out(dir_ + "/oc/runs.jsonl");
    for (std::size_t i = 0; i < ls.size() / 2; ++i) out << ls[i] << "\n";
  }
  EXPECT_EQ(run(s, dir_ + "/oc", 2).result.dump(), a.result.dump());
}

// robustness.mode: "random" named is the default (same hash, same result); "one_at_a_time" runs
// the 2 neighbours of the one parameter, records which parameter moved and where, and its robust
// term is the weight times the mean c(r) of those two runs, for any --jobs.
TEST_F(CalibrateSearch, OneAtATimeRobustness) {
  const json random = {{"samples", 3}, {"relative", 0.05}, {"seed", 5}, {"weight", 3}};
  const auto with = [&](const std::string& name, const json& rob) {
    return load(write_edited(name, 7, [&](json& j) { j["robustness"] = rob; }));
  };
  json named = random;
  named["mode"] = "random";
  EXPECT_EQ(with("r1.json", random).hash, with("r2.json", named).hash);
  const json oat = {{"mode", "one_at_a_time"}, {"relative", 0.05}, {"weight", 3}};
  const CalibrationSpec s = with("o.json", oat);
  EXPECT_NE(s.hash, with("r1.json", random).hash);
  const auto a = run(s, dir_ + "/a", 1);
  const auto b = run(s, dir_ + "/b", 2);
  EXPECT_EQ(a.result.dump(), b.result.dump());
  sprawl::identify::Weights w;
  for (const auto& e : a.result["evaluations"]) {
    const double x = e["x"]["tether.c"].get<double>();
    ASSERT_EQ(e["robust_runs"].size(), 2u);
    EXPECT_EQ(e["robust_runs"][0]["moved"]["path"], "tether.c");
    // The step is 5 % of |x|, of the range [0, 1] at x = 0, where the minus neighbour stops at 0.
    const double minus = x != 0 ? 0.95 * x : 0.0, plus = x != 0 ? 1.05 * x : 0.05;
    EXPECT_NEAR(e["robust_runs"][0]["moved"]["value"].get<double>(), minus, 1e-12);
    EXPECT_NEAR(e["robust_runs"][1]["moved"]["value"].get<double>(), plus, 1e-12);
    // The analytic robot's residual at the two neighbours, by hand (failed above 0.7 at 130 ms).
    double c = 0;
    for (double xn : {minus, plus}) {
      const double r = 0.01 + 0.2 * (xn - 0.6) * (xn - 0.6);
      c += xn > 0.7 ? std::log(100.0) : std::max(0.0, std::log(std::min(r, 2.5) / 0.025));
    }
    EXPECT_NEAR(e["terms"]["robust"].get<double>(), 3.0 * c / 2.0, 1e-9) << x;
  }
}

// lhs.samples 0 with a start point: only the start point's Nelder-Mead.
TEST_F(CalibrateSearch, StartPointsAlone) {
  const std::string path = write_edited("z.json", 7, [](json& j) {
    j["lhs"]["samples"] = 0;
    j["refine"]["start_points"] = json::array({{{"variant", "a"}, {"x", {{"tether.c", 0.3}}}}});
  });
  const auto a = run(load(path), dir_ + "/z", 2);
  const auto& evals = a.result["evaluations"];
  EXPECT_EQ(evals[0]["phase"], "start");
  for (std::size_t i = 1; i + 1 < evals.size(); ++i) EXPECT_EQ(evals[i]["phase"], "refine");
  EXPECT_EQ(a.result["refined"].size(), 1u);
  EXPECT_LE(a.best_J, evals[0]["J"].get<double>());
}

TEST_F(CalibrateSearch, RefusesTheJournalOfAnotherSpec) {
  run(load(write_spec("s.json", 7)), dir_ + "/a", 2);
  const CalibrationSpec other = load(write_spec("t.json", 8));  // another LHS seed
  try {
    run(other, dir_ + "/a", 2);
    FAIL() << "another spec's journal was accepted";
  } catch (const sprawl::InputError& e) {
    EXPECT_EQ(e.key(), "hash");
    EXPECT_NE(std::string(e.what()).find("different calibration spec"), std::string::npos) << e.what();
  }
  // The description does not change the hash: the same journal resumes.
  const CalibrationSpec described = load(write_spec("u.json", 7, R"("description": "same search", )"));
  EXPECT_EQ(run(described, dir_ + "/a", 1).simulated, 0u);
}

TEST_F(CalibrateSearch, BadSpecNamesTheKey) {
  const auto key_of = [&](const std::string& extra) {
    try {
      load(write_spec("bad.json", 7, extra));
    } catch (const sprawl::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
      return e.key();
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(key_of(R"("lhs_samples": 3, )"), "lhs_samples");
  EXPECT_EQ(key_of(R"("simulation": {"dt": -1}, )"), "simulation.dt");
  EXPECT_EQ(key_of(R"("simulation": {"dtt": 1e-4}, )"), "simulation.dtt");
  // The optional keys, one fault each.
  const auto edited = [&](const std::function<void(json&)>& edit) {
    try {
      load(write_edited("bad.json", 7, edit));
    } catch (const sprawl::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
      return e.key();
    }
    return std::string("(accepted)");
  };
  const auto rob = [&](const json& body) { return edited([&](json& j) { j["robustness"] = body; }); };
  const json r_ok = {{"samples", 2}, {"relative", 0.05}, {"seed", 1}, {"weight", 3}};
  EXPECT_EQ(rob(r_ok), "(accepted)");
  const auto r_with = [&](const char* k, const json& v) {
    json b = r_ok;
    b[k] = v;
    return b;
  };
  EXPECT_EQ(rob(r_with("samples", 0)), "robustness.samples");
  EXPECT_EQ(rob(r_with("relative", 0)), "robustness.relative");
  EXPECT_EQ(rob(r_with("relative", 1)), "robustness.relative");
  EXPECT_EQ(rob(r_with("seed", -1)), "robustness.seed");
  EXPECT_EQ(rob(r_with("weight", -3)), "robustness.weight");
  EXPECT_EQ(rob(r_with("k", 1)), "robustness.k");
  json r_missing = r_ok;
  r_missing.erase("weight");
  EXPECT_EQ(rob(r_missing), "robustness.weight");
  const json oat = {{"mode", "one_at_a_time"}, {"relative", 0.05}, {"weight", 3}};
  EXPECT_EQ(rob(oat), "(accepted)");
  json oat_samples = oat;
  oat_samples["samples"] = 4;
  EXPECT_EQ(rob(oat_samples), "robustness.samples");  // no K one at a time
  json oat_seed = oat;
  oat_seed["seed"] = 1;
  EXPECT_EQ(rob(oat_seed), "robustness.seed");
  EXPECT_EQ(rob(r_with("mode", "all_at_once")), "robustness.mode");
  EXPECT_EQ(rob(r_with("mode", 1)), "robustness.mode");
  EXPECT_EQ(rob(r_with("mode", "random")), "(accepted)");
  json oat_missing = oat;
  oat_missing.erase("relative");
  EXPECT_EQ(rob(oat_missing), "robustness.relative");
  const auto nf = [&](const json& list) { return edited([&](json& j) { j["shape_periods"]["no_failure"] = list; }); };
  EXPECT_EQ(nf({0.2, 0.09}), "(accepted)");                           // 0.09 is also out of band: one run
  EXPECT_EQ(nf({0.2, 0.1}), "shape_periods.no_failure[1]");           // an in-band period
  EXPECT_EQ(nf(json::array({0.13})), "shape_periods.no_failure[0]");  // the reference
  EXPECT_EQ(nf({0.2, 0.2}), "shape_periods.no_failure[1]");           // twice
  EXPECT_EQ(nf(json::array({-0.2})), "shape_periods.no_failure[0]");
  EXPECT_EQ(nf(json::array()), "shape_periods.no_failure");
  const auto wt = [&](const char* k, const json& v) { return edited([&](json& j) { j["weights"][k] = v; }); };
  EXPECT_EQ(wt("no_failure", 0), "weights.no_failure");
  EXPECT_EQ(wt("band_period1", -1), "weights.band_period1");
  EXPECT_EQ(wt("band_period1", 0), "(accepted)");
  const auto sp = [&](const json& points, int samples = 4) {
    return edited([&](json& j) {
      j["lhs"]["samples"] = samples;
      j["refine"]["start_points"] = points;
    });
  };
  const auto point = [](const char* variant, const json& x) {
    json p = {{"x", x}};
    if (variant) p["variant"] = variant;
    return json::array({p});
  };
  EXPECT_EQ(sp(point("a", {{"tether.c", 0.5}}), 0), "(accepted)");
  EXPECT_EQ(sp(point(nullptr, {{"tether.c", 0.5}})), "refine.start_points[0]");  // two variants: which?
  EXPECT_EQ(sp(point("c", {{"tether.c", 0.5}})), "refine.start_points[0].variant");
  EXPECT_EQ(sp(point("a", {{"tether.c", 1.5}})), "refine.start_points[0].x.tether.c");
  EXPECT_EQ(sp(point("a", json::object())), "refine.start_points[0].x");
  EXPECT_EQ(sp(point("a", {{"tether.c", 0.5}, {"hip.damping", 1e-4}})), "refine.start_points[0].x.hip.damping");
  EXPECT_EQ(sp(json::array(), 0), "lhs.samples");  // no LHS and no start point: nothing to search
}

}  // namespace
