#include "doe/results.h"

#include "doe/spec_reader.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "doe/csv.h"

namespace sprawl::doe {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;

ordered_json column(const std::string& name, const std::string& unit, const char* role) {
  return {{"name", name}, {"unit", unit}, {"role", role}};
}

ordered_json columns(const Study& study) {
  ordered_json c = ordered_json::array();
  c.push_back(column("run_index", "-", "meta"));
  c.push_back(column("replicate", "-", "meta"));
  for (const auto& f : study.factors) c.push_back(column(f.path, f.unit, "factor"));
  c.push_back(column("seed", "-", "meta"));
  c.push_back(column("status", "", "meta"));
  c.push_back(column("failure_reason", "", "meta"));
  for (const auto& r : study.responses) c.push_back(column(r.name, r.unit, "response"));
  return c;
}

ordered_json row(const Study& study, const json& record) {
  ordered_json r = {{"run_index", record.at("run_index")}, {"replicate", record.at("replicate")}};
  for (const auto& f : study.factors) r[f.path] = record.at("factors").at(f.path);
  r["seed"] = record.at("seed");
  r["status"] = record.at("status");
  r["failure_reason"] = record.at("failure_reason");
  for (const auto& resp : study.responses) r[resp.name] = record.at("responses").at(resp.name);
  return r;
}

std::string csv_value(const ordered_json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return csv_field(v.get<std::string>());
  return v.dump();
}

}  // namespace

void write_atomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  const bool ok = f && std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0 &&
                  ::fsync(::fileno(f)) == 0;
  if (f) std::fclose(f);
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
}

ordered_json results_json(const Study& study, const std::vector<json>& records) {
  ordered_json s = study.canonical;
  s["hash"] = study.hash;
  s["design_summary"] = study.design_summary;
  ordered_json rows = ordered_json::array();
  for (const auto& record : records) rows.push_back(row(study, record));
  return {{"schema_version", kResultsSchemaVersion}, {"study", s}, {"columns", columns(study)}, {"rows", rows}};
}

std::string results_csv(const ordered_json& results) {
  std::string out;
  const auto& cols = results["columns"];
  for (std::size_t c = 0; c < cols.size(); ++c) out += (c ? "," : "") + csv_field(cols[c]["name"].get<std::string>());
  out += "\n";
  for (const auto& r : results["rows"]) {
    for (std::size_t c = 0; c < cols.size(); ++c)
      out += (c ? "," : "") + csv_value(r.at(cols[c].at("name").get<std::string>()));
    out += "\n";
  }
  return out;
}

ordered_json timing_json(const Study& study, const std::vector<json>& records) {
  ordered_json runs = ordered_json::array();
  double total = 0;  // [s] summed over runs, not elapsed: runs overlap on several jobs
  for (const auto& r : records) {
    runs.push_back({{"run_index", r.at("run_index")}, {"wall_time_s", r.at("wall_time_s")}});
    total += r.at("wall_time_s").get<double>();
  }
  return {{"schema_version", kResultsSchemaVersion},
          {"study_hash", study.hash},
          {"total_wall_time_s", total},
          {"runs", runs}};
}

void write_tables(const std::string& dir, const Study& study, const std::vector<json>& records) {
  const std::filesystem::path d(dir);
  const ordered_json results = results_json(study, records);
  write_atomically((d / "results.json").string(), results.dump(2) + "\n");
  write_atomically((d / "results.csv").string(), results_csv(results));
  write_atomically((d / "timing.json").string(), timing_json(study, records).dump(2) + "\n");
}

const TableColumn* ResultTable::find(const std::string& name) const {
  for (const auto& c : columns)
    if (c.name == name) return &c;
  return nullptr;
}

std::vector<TableColumn> ResultTable::with_role(const std::string& role) const {
  std::vector<TableColumn> out;
  for (const auto& c : columns)
    if (c.role == role) out.push_back(c);
  return out;
}

ResultTable read_result_table(const nlohmann::json& results, const std::string& source) {
  const spec::Reader in(source);
  if (!results.is_object()) in.expected("", results, "a results table object (results.json of `sprawl doe`)");
  in.require(results, "", "columns");
  in.require(results, "", "rows");
  ResultTable t;
  t.source = source;
  if (results.contains("study") && results["study"].is_object()) {
    const nlohmann::json& study = results["study"];
    if (study.contains("name") && study["name"].is_string()) t.study = study["name"].get<std::string>();
    if (study.contains("hash") && study["hash"].is_string()) t.hash = study["hash"].get<std::string>();
  }
  const nlohmann::json& columns = in.array(results["columns"], "columns");
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const std::string key = spec::item("columns", i);
    in.object(columns[i], key);
    in.only_keys(columns[i], key, {"name", "unit", "role"});
    for (const char* k : {"name", "role"}) in.require(columns[i], key, k);
    TableColumn c;
    c.name = in.string(columns[i]["name"], spec::child(key, "name"));
    c.role = in.string(columns[i]["role"], spec::child(key, "role"));
    if (c.role != "factor" && c.role != "response" && c.role != "meta")
      in.expected(spec::child(key, "role"), columns[i]["role"], "\"factor\", \"response\" or \"meta\"");
    if (columns[i].contains("unit")) c.unit = in.string(columns[i]["unit"], spec::child(key, "unit"));
    t.columns.push_back(std::move(c));
  }
  const nlohmann::json& rows = in.array(results["rows"], "rows");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string key = spec::item("rows", i);
    in.object(rows[i], key);
    in.require(rows[i], key, "status");
    in.string(rows[i]["status"], spec::child(key, "status"));
  }
  t.rows = rows;
  return t;
}

}  // namespace sprawl::doe
