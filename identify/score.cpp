#include "identify/score.h"

#include <algorithm>
#include <vector>

#include "core/error.h"
#include "core/json_io.h"
#include "identify/measured.h"

namespace sprawl::identify {

namespace {

// The table's shape, before anything reads it (type_error.302/306 were exit 1).
void check_table(const nlohmann::json& results, const std::string& rf) {
  if (!results.contains("rows") || !results.contains("columns"))
    throw InputError(rf, "rows", "expected a results.json written by sprawl doe");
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
}

}  // namespace

Ranking score_results(const nlohmann::json& results, const ScoreRequest& rq) {
  check_table(results, rq.results_file);
  const MeasuredData data = load_measured(rq.measured_file, {});
  const Experiment* e = rq.experiment.empty() ? &data.experiments.front() : data.find(rq.experiment);
  if (!e) throw InputError(rq.measured_file, "--experiment", "no experiment '" + rq.experiment + "'");
  std::vector<std::string> factors;
  for (const auto& c : results["columns"])
    if (c.value("role", "") == "factor") factors.push_back(c["name"].get<std::string>());
  for (const Observation& o : e->observations) {
    bool present = false;
    for (const auto& c : results["columns"]) present = present || c["name"] == o.name;
    if (!present)
      throw InputError(rq.results_file, o.name, "the study did not record this response; add it to its responses");
  }
  struct Scored {
    double misfit;
    const nlohmann::json* row;
  };
  std::vector<Scored> scored;
  for (const auto& row : results["rows"]) {
    if (row.value("status", "") != "ok") continue;
    if (rq.require_period1 && !(row.contains("period1") && row["period1"] == true)) continue;
    scored.push_back({misfit(row, *e), &row});
  }
  std::stable_sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.misfit < b.misfit; });
  Ranking out;
  out.measured_name = data.name;
  nlohmann::ordered_json& r = out.report;
  r["results"] = rq.results_file;
  r["measured"] = rq.measured_file;
  r["experiment"] = e->id;
  r["rows_considered"] = scored.size();
  r["require_period1"] = rq.require_period1;
  r["ranked"] = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(scored.size(), rq.top); ++i) {
    const nlohmann::json& row = *scored[i].row;
    nlohmann::ordered_json one;
    one["run_index"] = row["run_index"];
    one["misfit"] = scored[i].misfit;
    nlohmann::ordered_json f, z;
    for (const auto& name : factors) f[name] = row.contains(name) ? row[name] : nlohmann::json();
    const auto zs = z_scores(row, *e);
    for (std::size_t k = 0; k < zs.size(); ++k) z[e->observations[k].name] = zs[k];
    one["factors"] = f;
    one["z"] = z;
    if (row.contains("period1")) one["period1"] = row["period1"];
    if (row.contains("speed")) one["speed"] = row["speed"];
    r["ranked"].push_back(one);
  }
  return out;
}

}  // namespace sprawl::identify
