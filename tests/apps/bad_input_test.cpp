// The bad-input table of issue 15 (docs/input_limits.md): one row per class of hostile input,
// each run through the CLI as a user would, with the exit code it must give (2 = bad input, 0 =
// a result) and a word its message must contain. Never a signal, never exit 1, never a hang
// (every row runs under `timeout`). Rows use tiny durations so that each takes well under a
// second (the explain row a little more: it fits).
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <ostream>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/apps/cli_util.h"

namespace {

namespace fs = std::filesystem;

std::string g_dir;  // the fixtures' folder, "$T" in a row's arguments

void write(const std::string& name, const std::string& text) {
  std::ofstream(g_dir + "/" + name, std::ios::binary) << text;
}

std::string nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

struct Row {
  const char* name;  // the issue's case
  std::string args;  // after `sprawl`; $T is the fixtures' folder, $D the source tree
  int code;          // expected exit code
  const char* word;  // the message must contain this
};

void PrintTo(const Row& r, std::ostream* os) { *os << r.name; }  // readable test logs

std::string expand(std::string s) {
  for (std::size_t at; (at = s.find("$T")) != std::string::npos;) s.replace(at, 2, g_dir);
  for (std::size_t at; (at = s.find("$D")) != std::string::npos;) s.replace(at, 2, SPRAWL_SOURCE_DIR);
  return s;
}

class BadInput : public ::testing::TestWithParam<Row> {
 public:
  static void SetUpTestSuite() {
    std::string tmpl = ::testing::TempDir() + "sprawl_bad_input_XXXXXX";
    g_dir = mkdtemp(tmpl.data());
    const std::string design = std::string(SPRAWL_SOURCE_DIR) + "/data/designs/sprawlita.json";
    const std::string fast = R"("simulation": {"duration": 0.35, "transient": 0.05})";
    // 1. deep nesting, in every reader
    write("deep.json", "{\"body\":{\"mass\":" + nested(100000) + "}}");
    // 4. a number beyond a double in a file
    write("overflow.json", R"({"hip": {"stiffness": 1e309}})");
    // 6. wrong JSON types
    write("E_name.json", R"({"name": 5, "experiments": [{"id": "a"}], "observables": ["speed"]})");
    write("E_cond.json", R"({"experiments": [{"id": "a", "conditions": 3}], "observables": ["speed"]})");
    write("E_obs.json", R"({"experiments": [{"id": "a"}], "observables": [7]})");
    write("E_trace.json", R"({"experiments": [{"id": "a"}], "observables": ["trace_pitch"]})");
    // an unknown condition path in the last experiment: refused before the first simulation
    write("E_path.json", R"({"experiments": [{"id": "a"}, {"id": "b", "conditions": {"gait.strid_period": 0.1}}],
      "observables": ["speed"], "simulation": {"duration": 100}})");
    write("M_name.json",
          R"({"name": 5, "experiments": [{"id": "a", "observations": {"speed": {"value": 0.3, "sigma": 0.05}}}]})");
    write("M_val.json",
          R"({"experiments": [{"id": "a", "observations": {"speed": {"value": "fast", "sigma": 0.05}}}]})");
    // explain's data: two experiments
    write("M.json", R"({"experiments": [
      {"id": "a", "observations": {"speed": {"value": 0.3, "sigma": 0.05}}},
      {"id": "b", "conditions": {"gait.stride_period": 0.15}, "observations": {"speed": {"value": 0.3, "sigma": 0.05}}}]})");
    // explain's run journal: a first line that is not an explain journal's header
    write("J_garbage.jsonl", "garbage, not a journal header\n");
    // ... and a user's file whose one line has no final '\n' (no torn header: refused, kept)
    write("J_precious.json", R"({"my":"precious"})");
    // ... and headers with a wrong JSON type (no type_error: exit 2 naming the file)
    write("J_type.jsonl", "{\"journal\": 5}\n");
    write("J_version.jsonl", R"({"journal": "sprawl-explain", "version": "1", "design": 3, "hash": "0"})"
                             "\n");
    fs::create_directories(g_dir + "/calt");
    write("calt/runs.jsonl", R"({"journal": "sprawl-calibrate", "version": "1", "hash": "0"})"
                             "\n");
    // 9. unknown names
    write("M_speeed.json", R"({"experiments": [{"id": "a", "observations": {"speeed": {"value": 0.3, "sigma": 0.05}}},
      {"id": "b", "observations": {"speed": {"value": 0.3, "sigma": 0.05}}}]})");
    const std::string study_head =
        R"({"name": "s", "base": {"design": ")" + design +
        R"("}, "factors": [{"path": "hip.stiffness", "unit": "N*m/rad", "levels": [0.1, 0.2]}],
      "design": {"type": "full_factorial"}, )" +
        fast + ", ";
    write("study_metric.json", study_head + R"("responses": ["nonexistent_metric"]})");
    write("study_ok.json", study_head + R"("responses": ["speed"]})");
    write("study_dir.json", R"({"name": "s", "base": {"design": ")" + g_dir +
                                R"("}, "factors": [{"path": "hip.stiffness", "unit": "N*m/rad", "levels": [0.1, 0.2]}],
      "design": {"type": "full_factorial"}, "responses": ["speed"]})");
    write("results_rows.json", R"({"columns": [], "rows": 5})");
    write("results_ok.json", R"({"columns": [{"name": "speed", "unit": "m/s", "role": "response"}], "rows": []})");
    // 3. extreme bounds; 13. no feasible point
    const auto spec = [&](const std::string& bounds, const std::string& objective, const std::string& extra) {
      return R"({"name": "t", "base": {"design": ")" + design +
             R"("}, "variables": [{"path": "hip.stiffness", "bounds": )" + bounds +
             R"(}], "objective": {"maximize": ")" + objective +
             R"("}, "algorithm": "LN_COBYLA", "max_evaluations": 3, "seed": 1, )" + extra + fast + "}";
    };
    write("opt_huge.json", spec("[-1e308, 1e308]", "speed", ""));
    write("opt_half.json", spec("[0.05, 1e308]", "speed", ""));
    write("opt_1e300.json", spec("[0.05, 1e300]", "speed", ""));
    write("opt_speeed.json", spec("[0.05, 0.25]", "speeed", ""));
    // robust design (optimize/uncertainty.h): bad distributions and sample counts
    const auto unc = [&](const std::string& body) {
      return spec("[0.05, 0.25]", "speed", R"("uncertainty": )" + body + ", ");
    };
    write(
        "opt_unc_sd.json",
        unc(R"({"parameters": [{"path": "tether.c", "distribution": "normal", "mean": 0.2, "sd": -0.1}], "samples": 2})"));
    write(
        "opt_unc_bounds.json",
        unc(R"({"parameters": [{"path": "tether.c", "distribution": "uniform", "bounds": [0.3, 0.1]}], "samples": 2})"));
    write(
        "opt_unc_path.json",
        unc(R"({"parameters": [{"path": "tether.cc", "distribution": "uniform", "bounds": [0.1, 0.3]}], "samples": 2})"));
    write("opt_unc_samples.json", unc(R"({"samples": 0})"));
    {  // a confidence level that even N of N stable samples cannot meet: (1 - 0.8)^(1/2) = 0.45 < 0.9
      std::string j = unc(
          R"({"parameters": [{"path": "tether.c", "distribution": "uniform", "bounds": [0.1, 0.3]}], "samples": 2})");
      j.replace(j.find(R"("algorithm")"), 0,
                R"("constraints": [{"response": "stable_fraction", "min": 0.9, "confidence": 0.8}], )");
      write("opt_unc_confidence.json", j);
    }
    // validation samples (optimize/uncertainty.h, "Validation") without a stable_fraction min to check
    write("opt_unc_validation.json",
          unc(R"({"parameters": [{"path": "tether.c", "distribution": "uniform", "bounds": [0.1, 0.3]}], )"
              R"("samples": 20, "validation_samples": 30})"));
    // the surrogate phase of SCREEN+ (optimize/surrogate.h): only with SCREEN+, and within the budget
    write("opt_surrogate_algo.json", spec("[0.05, 0.25]", "speed", R"("surrogate": 2, )"));
    {
      const auto screened = [&](const std::string& file, const std::string& keys) {
        std::string j = spec("[0.05, 0.25]", "speed", keys);
        j.replace(j.find("LN_COBYLA"), 9, "SCREEN+LN_COBYLA");
        write(file, j);
      };
      screened("opt_surrogate_budget.json", R"("screen": 2, "surrogate": 5, )");
      screened("opt_surrogate_negative.json", R"("screen": 2, "surrogate": -1, )");
      screened("opt_surrogate_clusters.json", R"("screen": 2, "surrogate": 5, "surrogate_clusters": 9, )");
      screened("opt_surrogate_clusters_lone.json", R"("screen": 2, "surrogate_clusters": 2, )");
      screened("opt_surrogate_stall_lone.json", R"("screen": 2, "surrogate_stall": 10, )");
      // 30 surrogate points: the local third is points 21..29 (9), so a wait of 9 never fires.
      screened("opt_surrogate_stall_long.json", R"("screen": 2, "surrogate": 30, "surrogate_stall": 9, )");
      // the edge phase with validation samples (it would bisect onto the boundary validation refuses)
      screened("opt_edge_validation.json",
               R"("screen": 2, "edge": 1, "constraints": [{"response": "stable_fraction", "min": 0.5}], )"
               R"("uncertainty": {"parameters": [{"path": "tether.c", "distribution": "uniform", )"
               R"("bounds": [0.1, 0.3]}], "samples": 2, "validation_samples": 3}, )");
    }
    write("opt_infeasible.json",
          spec("[0.05, 0.25]", "speed", R"("constraints": [{"response": "speed", "min": 100}], )"));
    // calibrate (identify/calibrate.h): a valid spec, and the same with one fault each
    const auto cal = [&](const std::string& params, const std::string& extra) {
      return R"({"name": "c", )" + extra + R"("base": {"design": ")" + design +
             R"(", "set": {"simulation.transient": 0.1}, "duration": 0.5},
        "variants": [{"name": "v"}], "parameters": )" +
             params + R"(,
        "table2": {"measured": ")" +
             std::string(SPRAWL_SOURCE_DIR) + R"(/data/measured/paper_table2.json", "experiment": "table2_model"},
        "shape_periods": {"in_band": [0.1], "out_of_band": [0.09]},
        "weights": {"speed_scale": 0.01, "speed_min": 0.42, "period1": 3, "period1_margin": 0.025, "band_drop": 0.05},
        "lhs": {"samples": 2, "seed": 1}, "refine": {"starts": 1, "max_evaluations": 1, "initial_step": 0.1}})";
    };
    const std::string tether = R"([{"path": "tether.c", "bounds": [0.1, 0.5]}])";
    write("cal_ok.json", cal(tether, ""));
    write("cal_key.json", cal(tether, R"("lhs_samples": 3, )"));
    write("cal_bounds.json", cal(R"([{"path": "tether.c", "bounds": [0.5, 0.1]}])", ""));
    write("cal_path.json", cal(R"([{"path": "tether.cc", "bounds": [0.1, 0.5]}])", ""));
    write("cal_period.json", cal(R"([{"path": "gait.stride_period", "bounds": [0.1, 0.2]}])", ""));
    std::string short_run = cal(tether, "");
    short_run.replace(short_run.find("\"duration\": 0.5"), 15, "\"duration\": 0.2");
    write("cal_short.json", short_run);
    // the optional terms and start points (identify/calibrate.h): one fault each
    write("cal_robust.json", cal(tether, R"("robustness": {"samples": 2, "relative": 1.5, "seed": 1, "weight": 3}, )"));
    write("cal_robust_mode.json",
          cal(tether, R"("robustness": {"mode": "one_at_a_time", "samples": 2, "relative": 0.05, "weight": 3}, )"));
    std::string no_fail = cal(tether, "");
    no_fail.replace(no_fail.find("\"out_of_band\": [0.09]"), 21, "\"out_of_band\": [0.09], \"no_failure\": [0.1]");
    write("cal_nofail.json", no_fail);
    std::string start = cal(tether, "");
    start.replace(start.find("\"initial_step\": 0.1}"), 20,
                  "\"initial_step\": 0.1, \"start_points\": [{\"x\": {\"tether.c\": 0.9}}]}");
    write("cal_start.json", start);
    // 12. a 1 MB unknown key
    write("bigkey.json", "{\"" + std::string(1 << 20, 'a') + "\": 1}");
    // 13. view: a trajectory with a bad cell and one with an extra cell
    const auto sim = sprawl::test::run_cli("simulate --duration 0.35 --set simulation.transient=0.05 --trajectory " +
                                           g_dir + "/t.csv --out " + g_dir + "/t.json 2>/dev/null");
    ASSERT_EQ(sim.code, 0);
    std::ifstream in(g_dir + "/t.csv");
    std::string header, row, rest, line;
    std::getline(in, header);
    std::getline(in, row);
    while (std::getline(in, line)) rest += line + "\n";
    const std::string bad_cell = row.substr(0, row.find(',')) + "abc" + row.substr(row.find(','));
    write("t_abc.csv", header + "\n" + row + "\n" + bad_cell + "\n" + rest);
    write("t_extra.csv", header + "\n" + row + ",7\n" + rest);
    // 10. the journal's name taken by a folder (a read-only folder as root cannot be made)
    fs::create_directories(g_dir + "/jd/runs.jsonl");
    fs::create_directories(g_dir + "/ro");
    chmod((g_dir + "/ro").c_str(), 0555);
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    chmod((g_dir + "/ro").c_str(), 0755);
    fs::remove_all(g_dir, ec);
  }
};

TEST_P(BadInput, ExitCodeAndMessage) {
  const Row& r = GetParam();
  const auto res = sprawl::test::run_cli_timed(expand(r.args) + " 2>&1", 60);
  EXPECT_EQ(res.code, r.code) << r.name << ": sprawl " << expand(r.args) << "\n" << res.out.substr(0, 2000);
  EXPECT_NE(res.out.find(r.word), std::string::npos) << r.name << ": the message lacks '" << r.word << "':\n"
                                                     << res.out.substr(0, 2000);
  EXPECT_EQ(res.out.find("internal error"), std::string::npos) << res.out.substr(0, 2000);
  EXPECT_LT(res.out.size(), 20000u) << r.name << ": the message echoes too much";
}

const std::string kExplain =
    "explain --set simulation.duration=0.35 --set simulation.transient=0.05 --measured $T/M.json --scan 2 "
    "--fold-evaluations 1 --max-evaluations 3 --candidates com_offset,valve_delay --propose gait.stride_period=0.13 "
    "--figure $T/B.png";

INSTANTIATE_TEST_SUITE_P(
    Issue15, BadInput,
    ::testing::Values(
        // 1. deep nesting: every reader
        Row{"1 design", "design $T/deep.json", 2, "nested deeper than 64"},
        Row{"1 --set", "design --set 'hip.stiffness=" + nested(200) + "'", 2, "nested deeper than 64"},
        Row{"1 study", "doe $T/deep.json --out $T/deep_doe", 2, "nested deeper than 64"},
        Row{"1 optimizer spec", "optimize $T/deep.json --out $T/deep_opt", 2, "nested deeper than 64"},
        Row{"1 measured", "explain --measured $T/deep.json", 2, "nested deeper than 64"},
        Row{"1 experiments", "synth --experiments $T/deep.json", 2, "nested deeper than 64"},
        Row{"1 results (plot)", "plot $T/deep.json --figure stride_period --out $T/x.png", 2, "nested deeper than 64"},
        Row{"1 results (analyze)", "analyze $T/deep.json", 2, "nested deeper than 64"},
        Row{"1 results (score)", "score $T/deep.json --measured $T/M.json", 2, "nested deeper than 64"},
        Row{"1 run summary (view)", "view $T/t.csv --summary $T/deep.json --out $T/v.html", 2, "nested deeper than 64"},
        // 2. a refused point inside explain's worker threads and NLopt: a failed evaluation
        Row{"2 explain --jobs 2", kExplain + " --calibrate piston.stop_stiffness=1e4:1e9 --jobs 2 --out $T/B2.json", 0,
            "cause:"},
        Row{"2 explain --jobs 1", kExplain + " --calibrate piston.stop_stiffness=1e4:1e9 --jobs 1 --out $T/B1.json", 0,
            "cause:"},
        // 3. every search has a wall-clock limit it honours: explain's --max-time
        Row{"3 explain --max-time", kExplain + " --max-time 0.2 --out $T/B3.json", 0, "cause: incomplete"},
        Row{"3 explain --max-time -1", kExplain + " --max-time -1", 2, "--max-time"},
        Row{"3 explain --max-time nan", kExplain + " --max-time nan", 2, "--max-time"},
        Row{"3 explain --max-time abc", kExplain + " --max-time abc", 2, "max-time"},
        // 10. explain's run journal (docs/explain.md "Journal and resume"): refused before any run
        Row{"10 explain --journal folder", kExplain + " --journal $T", 2, "key '--journal': cannot create the journal"},
        Row{"10 explain --journal unwritable", kExplain + " --journal $T/nowhere/j.jsonl", 2, "nowhere/j.jsonl"},
        Row{"10 explain --journal garbage header", kExplain + " --journal $T/J_garbage.jsonl", 2,
            "not a sprawl explain journal"},
        Row{"10 explain --journal = --out", kExplain + " --journal $T/J_out.json --out $T/./J_out.json", 2,
            "also the --out file"},
        Row{"10 explain --journal header type", kExplain + " --journal $T/J_type.jsonl", 2, "J_type.jsonl"},
        Row{"10 explain --journal version type", kExplain + " --journal $T/J_version.jsonl", 2, "J_version.jsonl"},
        Row{"10 calibrate journal version type", "calibrate $T/cal_ok.json --out $T/calt", 2, "calt/runs.jsonl"},
        Row{"10 explain --journal unterminated user file", kExplain + " --journal $T/J_precious.json", 2,
            "not a sprawl explain journal"},
        // 3. extreme bounds
        Row{"3 bounds +-1e308", "optimize $T/opt_huge.json --out $T/o1 --quiet", 2, "range of hip.stiffness"},
        Row{"3 bounds [0.05, 1e308]", "optimize $T/opt_half.json --out $T/o2 --quiet", 2, "range of hip.stiffness"},
        Row{"3 bounds [0.05, 1e300]", "optimize $T/opt_1e300.json --out $T/o3 --quiet", 2, "variables[0].bounds"},
        // 4. numbers beyond a double
        Row{"4 --set 1e309", "design --set hip.stiffness=1e309", 2, "beyond the range of a double"},
        Row{"4 file 1e309", "design $T/overflow.json", 2, "beyond the range of a double"},
        // 5. a directory as a file
        Row{"5 design", "design $T", 2, "directory"}, Row{"5 simulate", "simulate $T", 2, "directory"},
        Row{"5 step-response", "step-response $T", 2, "directory"},
        Row{"5 score", "score $T --measured $T/M.json", 2, "directory"},
        Row{"5 synth", "synth --experiments $T", 2, "directory"},
        Row{"5 explain --measured", "explain --measured $T", 2, "directory"},
        Row{"5 plot", "plot $T --figure stride_period", 2, "directory"},
        Row{"5 study base.design", "doe $T/study_dir.json --out $T/sd", 2, "base.design"},
        // 6. wrong JSON types; invalid UTF-8 in --set
        Row{"6 experiments name", "synth --experiments $T/E_name.json", 2, "name"},
        Row{"6 experiments conditions", "synth --experiments $T/E_cond.json", 2, "conditions"},
        Row{"6 experiments observables", "synth --experiments $T/E_obs.json", 2, "observables[0]"},
        Row{"6 experiments trace without phase_bins", "synth --experiments $T/E_trace.json", 2,
            "simulation.phase_bins"},
        Row{"8 phase_bins 2", "simulate --set simulation.phase_bins=2", 2, "simulation.phase_bins"},
        Row{"8 phase_bins 51", "simulate --set simulation.phase_bins=51", 2, "phase_bins"},
        Row{"8 phase_bins 4.5", "simulate --set simulation.phase_bins=4.5", 2, "phase_bins"},
        Row{"8 rtol 0", "simulate --set simulation.integrator=cvode_bdf --set simulation.rtol=0", 2, "simulation.rtol"},
        Row{"8 rtol 1", "simulate --set simulation.rtol=1", 2, "simulation.rtol"},
        Row{"8 atol nan", "simulate --set simulation.atol=nan", 2, "simulation.atol"},
        Row{"8 atol 0.5", "simulate --set simulation.atol=0.5", 2, "simulation.atol"},
        Row{"8 cvode stick_slip",
            "simulate --set simulation.integrator=cvode_bdf --set contact.friction.law=stick_slip", 2,
            "contact.friction.law"},
        Row{"8 cvode stability", "simulate --stability --set simulation.integrator=cvode_bdf", 2,
            "simulation.stability"},
        Row{"9 experiments condition path", "synth --experiments $T/E_path.json", 2, "gait.stride_period"},
        Row{"6 measured name", "explain --measured $T/M_name.json", 2, "name"},
        Row{"6 measured value", "explain --measured $T/M_val.json", 2, "value"},
        Row{"6 results rows", "score $T/results_rows.json --measured $T/M.json", 2, "rows"},
        Row{"6 --set UTF-8", "design --set \"hip.stiffness=$(printf '\\377\\376')\"", 2, "UTF-8"},
        // 7. runs too big for memory
        Row{"7 --duration 1e6", "simulate --duration 1e6", 2, "steps"},
        Row{"7 stride_period 1e-9", "simulate --set gait.stride_period=1e-9", 2, "GiB"},
        // 8. silent overflow and nan
        Row{"8 --duration 1e300", "simulate --duration 1e300", 2, "simulation.duration"},
        Row{"8 dt 1e-300", "simulate --set simulation.dt=1e-300", 2, "steps"},
        Row{"8 --duration nan", "simulate --duration nan", 2, "simulation.duration"},
        Row{"8 step-response nan", "step-response --deflection-deg nan", 2, "deflection"},
        Row{"8 step-response 1e300", "step-response --duration 1e300", 2, "--duration"},
        // 9. names checked before the first simulation
        Row{"9 study response", "doe $T/study_metric.json --out $T/sm --quiet", 2, "run-summary metric"},
        Row{"9 explain observable", "explain --measured $T/M_speeed.json", 2, "speeed"},
        Row{"9 score observable", "score $T/results_ok.json --measured $T/M_speeed.json", 2, "speeed"},
        Row{"9 optimize --measured", "optimize $T/opt_infeasible.json --measured $T/M_speeed.json --out $T/om", 2,
            "speeed"},
        Row{"9 optimize objective", "optimize $T/opt_speeed.json --out $T/os", 2, "speeed"},
        Row{"9 optimize uncertainty sd < 0", "optimize $T/opt_unc_sd.json --out $T/ou1", 2, "parameters[0].sd"},
        Row{"9 optimize uncertainty bounds reversed", "optimize $T/opt_unc_bounds.json --out $T/ou2", 2,
            "parameters[0].bounds"},
        Row{"9 optimize uncertainty unknown path", "optimize $T/opt_unc_path.json --out $T/ou3", 2, "tether.cc"},
        Row{"9 optimize uncertainty samples 0", "optimize $T/opt_unc_samples.json --out $T/ou4", 2,
            "uncertainty.samples"},
        Row{"9 optimize confidence unreachable", "optimize $T/opt_unc_confidence.json --out $T/ou5", 2,
            "at least 16 samples"},
        Row{"9 optimize validation without stable_fraction", "optimize $T/opt_unc_validation.json --out $T/ou6", 2,
            "uncertainty.validation_samples"},
        Row{"9 optimize surrogate without SCREEN", "optimize $T/opt_surrogate_algo.json --out $T/osa", 2,
            "'surrogate'"},
        Row{"9 optimize surrogate beyond the budget", "optimize $T/opt_surrogate_budget.json --out $T/osb", 2,
            "screen + surrogate"},
        Row{"9 optimize surrogate < 0", "optimize $T/opt_surrogate_negative.json --out $T/osn", 2, "'surrogate'"},
        Row{"9 optimize surrogate_clusters > 5", "optimize $T/opt_surrogate_clusters.json --out $T/osc", 2,
            "'surrogate_clusters'"},
        Row{"9 optimize surrogate_clusters without surrogate",
            "optimize $T/opt_surrogate_clusters_lone.json --out $T/osl", 2, "'surrogate_clusters'"},
        Row{"9 optimize surrogate_stall without surrogate", "optimize $T/opt_surrogate_stall_lone.json --out $T/osst",
            2, "'surrogate_stall'"},
        Row{"9 optimize surrogate_stall as long as the local third",
            "optimize $T/opt_surrogate_stall_long.json --out $T/osstl", 2,
            "'surrogate_stall': 9 must be less than the 9 points of the surrogate's local third"},
        Row{"9 optimize edge with validation_samples", "optimize $T/opt_edge_validation.json --out $T/oev", 2,
            "'edge': does not combine with \"uncertainty.validation_samples\""},
        // 10. output folders
        Row{"10 doe journal", "doe $T/study_ok.json --out $T/jd --quiet", 2, "journal"},
        Row{"10 plot folder", "plot $T/results_rows.json --figure stride_period --out $T/nowhere/x.png", 2, "nowhere"},
        // calibrate: every fault named before the first run
        Row{"1 calibration spec", "calibrate $T/deep.json --out $T/deep_cal", 2, "nested deeper than 64"},
        Row{"5 calibrate", "calibrate $T --out $T/cal5", 2, "directory"},
        Row{"5 calibrate --score", "calibrate $T/cal_ok.json --score $T --out $T/cal5s", 2, "directory"},
        Row{"9 calibrate unknown key", "calibrate $T/cal_key.json --out $T/calk", 2, "lhs_samples"},
        Row{"9 calibrate path", "calibrate $T/cal_path.json --out $T/calp", 2, "parameters[0].path"},
        Row{"6 calibrate bounds", "calibrate $T/cal_bounds.json --out $T/calb", 2, "parameters[0].bounds"},
        Row{"6 calibrate stride period", "calibrate $T/cal_period.json --out $T/calt", 2, "set by the calibration"},
        Row{"8 calibrate duration", "calibrate $T/cal_short.json --out $T/cals", 2, "simulation.duration"},
        Row{"6 calibrate robustness.relative", "calibrate $T/cal_robust.json --out $T/calr", 2, "robustness.relative"},
        Row{"6 calibrate robustness samples one at a time", "calibrate $T/cal_robust_mode.json --out $T/calrm", 2,
            "robustness.samples"},
        Row{"6 calibrate no_failure in the band", "calibrate $T/cal_nofail.json --out $T/caln", 2,
            "shape_periods.no_failure[0]"},
        Row{"6 calibrate start point outside its bounds", "calibrate $T/cal_start.json --out $T/calsp", 2,
            "refine.start_points[0].x.tether.c"},
        Row{"10 calibrate journal", "calibrate $T/cal_ok.json --out $T/jd --quiet", 2, "journal"},
        Row{"13 calibrate --jobs 0", "calibrate $T/cal_ok.json --jobs 0 --out $T/calj", 2, "--jobs"},
        // 12. a 1 MB unknown key: capped in time and echo (the size check above)
        Row{"12 1 MB key", "design $T/bigkey.json", 2, "unknown key"},
        // 13. minor
        Row{"13 view 0.12abc", "view $T/t_abc.csv --out $T/v1.html", 2, "expected a number"},
        Row{"13 calibrate 0.1abc",
            "explain --measured $T/M.json --calibrate pneumatics.p_max=2e5abc:3e5 --out $T/c.json", 2,
            "must be numbers"},
        Row{"13 view extra cell", "view $T/t_extra.csv --out $T/v2.html", 2, "columns of the header"},
        Row{"13 --out \"\"", "design --out ''", 2, "empty path"},
        Row{"13 no feasible point", "optimize $T/opt_infeasible.json --out $T/oi", 0, "no feasible point"},
        // 14. per-pair geometry beyond what a leg or the body can be (data/parameters.md)
        Row{"14 pair offset range", "design --set legs.middle.length_offset=0.2", 2, "legs.middle.length_offset"},
        Row{"14 pair leg under its piston", "design --set legs.length=0.06 --set legs.front.length_offset=-0.04", 2,
            "piston.stroke + contact.foot_radius"},
        Row{"14 pair leg under its COM", "design --set legs.rear.length_offset=-0.05", 2, "legs.com_distance"},
        Row{"14 pair splay", "design --set legs.rear.splay_offset_deg=70", 2, "legs.rear.splay_offset_deg"},
        Row{"14 pair hip below the body", "design --set hips.front_z_offset=-0.005", 2, "body box"}),
    [](const ::testing::TestParamInfo<Row>& p) {
      std::string n;
      for (char c : std::string(p.param.name)) n += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return n + "_" + std::to_string(p.index);
    });

}  // namespace
