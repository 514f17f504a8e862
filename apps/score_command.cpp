// sprawl score RESULTS --measured FILE --experiment ID: ranks a study's runs by their misfit
// against measured observations (the sum of squared z-scores), e.g. a calibration sweep against
// the paper's Table 2 (docs/calibration.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "apps/commands.h"
#include "core/measured.h"
#include "core/json_io.h"

namespace sprawl::cli {
namespace {

struct ScoreArgs {
  std::string results, measured, experiment, out;
  int top = 10;
  bool require_period1 = false;
} g_score;
CLI::App* g_score_cmd = nullptr;

nlohmann::json read_json(const std::string& path) { return load_json_file(path, "results file"); }

int run_score() {
  const nlohmann::json results = read_json(g_score.results);
  if (!results.contains("rows") || !results.contains("columns"))
    throw InputError(g_score.results, "rows", "expected a results.json written by sprawl doe");
  // The table's shape, before anything reads it (type_error.302/306 were exit 1).
  const std::string& rf = g_score.results;
  if (!results["columns"].is_array())
    throw InputError(rf, "columns", "got " + excerpt(results["columns"]) + ", expected a list of {name, unit, role}");
  for (std::size_t i = 0; i < results["columns"].size(); ++i) {
    const nlohmann::json& c = results["columns"][i];
    const std::string key = "columns[" + std::to_string(i) + "]";
    if (!c.is_object() || !c.contains("name") || !c["name"].is_string() ||
        (c.contains("role") && !c["role"].is_string()))
      throw InputError(rf, key, "got " + excerpt(c) + ", expected {\"name\": string, \"unit\", \"role\": string}");
  }
  if (!results["rows"].is_array())
    throw InputError(rf, "rows", "got " + excerpt(results["rows"]) + ", expected a list of run objects");
  for (std::size_t i = 0; i < results["rows"].size(); ++i) {
    const nlohmann::json& row = results["rows"][i];
    const std::string key = "rows[" + std::to_string(i) + "]";
    if (!row.is_object()) throw InputError(rf, key, "got " + excerpt(row) + ", expected an object");
    if (row.contains("status") && !row["status"].is_string())
      throw InputError(rf, key + ".status", "got " + excerpt(row["status"]) + ", expected a string");
    if (!row.contains("run_index") || !row["run_index"].is_number_integer())
      throw InputError(rf, key + ".run_index",
                       "got " + (row.contains("run_index") ? excerpt(row["run_index"]) : std::string("nothing")) +
                           ", expected an integer");
  }
  const MeasuredData data = load_measured(g_score.measured, {});
  const Experiment* e = g_score.experiment.empty() ? &data.experiments.front() : data.find(g_score.experiment);
  if (!e) throw InputError(g_score.measured, "--experiment", "no experiment '" + g_score.experiment + "'");
  std::vector<std::string> factors;
  for (const auto& c : results["columns"])
    if (c.value("role", "") == "factor") factors.push_back(c["name"].get<std::string>());
  for (const Observation& o : e->observations) {
    bool present = false;
    for (const auto& c : results["columns"]) present = present || c["name"] == o.name;
    if (!present)
      throw InputError(g_score.results, o.name, "the study did not record this response; add it to its responses");
  }
  struct Scored {
    double misfit;
    const nlohmann::json* row;
  };
  std::vector<Scored> scored;
  for (const auto& row : results["rows"]) {
    if (row.value("status", "") != "ok") continue;
    if (g_score.require_period1 && !(row.contains("period1") && row["period1"] == true)) continue;
    scored.push_back({misfit(row, *e), &row});
  }
  std::stable_sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.misfit < b.misfit; });
  nlohmann::ordered_json out;
  out["results"] = g_score.results;
  out["measured"] = g_score.measured;
  out["experiment"] = e->id;
  out["rows_considered"] = scored.size();
  out["require_period1"] = g_score.require_period1;
  out["ranked"] = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(scored.size(), g_score.top); ++i) {
    const nlohmann::json& row = *scored[i].row;
    nlohmann::ordered_json r;
    r["run_index"] = row["run_index"];
    r["misfit"] = scored[i].misfit;
    nlohmann::ordered_json f, z;
    for (const auto& name : factors) f[name] = row.contains(name) ? row[name] : nlohmann::json();
    const auto zs = z_scores(row, *e);
    for (std::size_t k = 0; k < zs.size(); ++k) z[e->observations[k].name] = zs[k];
    r["factors"] = f;
    r["z"] = z;
    if (row.contains("period1")) r["period1"] = row["period1"];
    if (row.contains("speed")) r["speed"] = row["speed"];
    out["ranked"].push_back(r);
  }
  if (!g_score.out.empty()) write_output(g_score.out, out.dump(2) + "\n");
  std::printf("%zu runs scored against %s/%s (sum of squared z-scores)%s\n", scored.size(), data.name.c_str(),
              e->id.c_str(), g_score.require_period1 ? ", period-1 runs only" : "");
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
