// sprawl score RESULTS --measured FILE --experiment ID: ranks a study's runs by their misfit
// against measured observations (the sum of squared z-scores), e.g. a calibration sweep against
// the paper's Table 2 (docs/calibration.md). The ranking is identify/score.h; this file reads the
// table, writes --out and prints the ranking.
#include <cmath>
#include <cstdio>

#include "apps/commands.h"
#include "core/json_io.h"
#include "identify/score.h"

namespace sprawl::cli {
namespace {

struct ScoreArgs {
  std::string results, measured, experiment, out;
  int top = 10;
  bool require_period1 = false;
} g_score;
CLI::App* g_score_cmd = nullptr;

int run_score() {
  const nlohmann::json results = load_json_file(g_score.results, "results file");
  const identify::Ranking ranking = identify::score_results(
      results, {g_score.results, g_score.measured, g_score.experiment, g_score.top, g_score.require_period1});
  const nlohmann::ordered_json& out = ranking.report;
  if (!g_score.out.empty()) write_output(g_score.out, out.dump(2) + "\n");
  std::printf("%zu runs scored against %s/%s (sum of squared z-scores)%s\n", out["rows_considered"].get<std::size_t>(),
              ranking.measured_name.c_str(), out["experiment"].get<std::string>().c_str(),
              g_score.require_period1 ? ", period-1 runs only" : "");
  for (const auto& r : out["ranked"]) {
    std::printf("run %5lld  misfit %8.2f", r["run_index"].get<long long>(), r["misfit"].get<double>());
    if (r.contains("speed") && r["speed"].is_number()) std::printf("  speed %.3f", r["speed"].get<double>());
    if (r.contains("period1")) std::printf("  period1 %s", r["period1"] == true ? "yes" : "no");
    std::printf("\n   z:");
    for (auto it = r["z"].begin(); it != r["z"].end(); ++it)
      std::printf(" %s %+.2f", it.key().c_str(), it->is_number() ? it->get<double>() : NAN);
    std::printf("\n   at:");
    for (auto it = r["factors"].begin(); it != r["factors"].end(); ++it)
      std::printf(" %s=%s", it.key().c_str(), it->dump().c_str());
    std::printf("\n");
  }
  return 0;
}

}  // namespace

void register_score_commands(CLI::App& app) {
  g_score_cmd = app.add_subcommand("score",
                                   "rank a study's runs by their misfit against measured observations "
                                   "(calibration, docs/calibration.md)");
  g_score_cmd->add_option("RESULTS", g_score.results, "a results.json written by sprawl doe")->required();
  g_score_cmd->add_option("--measured", g_score.measured, "measured data (data/measured/*.json)")->required();
  g_score_cmd->add_option("--experiment", g_score.experiment, "experiment id (default: the first)");
  g_score_cmd->add_option("--top", g_score.top, "how many runs to list")->capture_default_str();
  g_score_cmd->add_flag("--require-period1", g_score.require_period1, "consider only period-1 runs");
  g_score_cmd->add_option("--out", g_score.out, "also write the ranking as JSON here");
}

int run_score_commands() { return g_score_cmd->parsed() ? run_score() : -1; }

}  // namespace sprawl::cli
