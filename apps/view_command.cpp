// sprawl view FILE.csv [--summary RUN.json] [--design DESIGN.json] --out run.html
// sprawl view STUDY_DIR --out study.html
// sprawl view OPTIMIZE_DIR --out optimize.html
// One self-contained HTML page (docs/viewer.md): a run played in 3-D with its plots and metrics,
// or a study's result table whose rows link to the runs' pages (runs/<run_index>.html).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "apps/api.h"
#include "apps/commands.h"
#include "report/view.h"
#include "core/trajectory_io.h"
#include "core/json_io.h"

namespace sprawl::cli {
namespace {

namespace fs = std::filesystem;

struct ViewArgs {
  std::string input, summary, design, out;
} g_view;
CLI::App* g_view_cmd = nullptr;

nlohmann::json read_json_file(const std::string& path, const std::string& what) { return load_json_file(path, what); }

// The run page of trajectory `csv`: the design from `design` if given, else the summary's
// "scenario", else the shipped design with `fallback_sets`.
std::string run_page(const std::string& csv, const std::string& summary_path, const std::string& design_path,
                     const std::vector<std::pair<std::string, Json>>& fallback_sets, const std::string& three_js) {
  view::RunPage p;
  p.three_js = three_js;
  p.trajectory_source = csv;
  {
    std::ifstream in(csv);
    if (!in) throw InputError(csv, "", "cannot open the trajectory file");
    p.trajectory = read_trajectory_csv(in, csv);
  }
  if (p.trajectory.samples.empty())
    throw InputError(csv, "", "the trajectory has no rows (expected the CSV of sprawl simulate --trajectory)");
  if (!summary_path.empty()) {
    p.summary = read_json_file(summary_path, "run summary");
    if (!p.summary.is_object()) throw InputError(summary_path, "", "expected the JSON object of sprawl simulate --out");
    if (p.summary.contains("status") && !p.summary["status"].is_string())
      throw InputError(summary_path, "status", "expected a string");
  }
  if (!design_path.empty()) {
    p.design = load_scenario(design_path);
    p.design_source = design_path;
  } else if (!summary_path.empty()) {
    if (!p.summary.contains("scenario") || !p.summary["scenario"].is_object())
      throw InputError(summary_path, "scenario",
                       "missing: expected the design as run (sprawl simulate --out writes it), or pass --design");
    p.design = scenario_from_json(p.summary["scenario"], summary_path + " scenario");
    p.design_source = summary_path + " (scenario)";
  } else {
    std::string source;
    p.design = resolve_design("", {}, &source);
    p.design = apply_overrides(p.design, fallback_sets, csv);
    p.design_source = source;
  }
  return view::build_run_page(p);
}

// Where `target` is seen from the page written to `out` (stdout: from the current directory).
std::string link_from(const std::string& out, const fs::path& target) {
  std::error_code ec;
  const fs::path base = (out.empty() || out == "-") ? fs::current_path() : fs::absolute(out).parent_path();
  const fs::path rel = fs::relative(fs::absolute(target), base, ec);
  return (ec || rel.empty() ? target : rel).generic_string();
}

int run_study_view(const std::string& dir, const std::string& three_js) {
  const fs::path results_path = fs::path(dir) / "results.json";
  if (!fs::exists(results_path))
    throw InputError(dir, "", "a directory without results.json (expected a sprawl doe study folder)");
  const nlohmann::json results = read_json_file(results_path.string(), "study results");
  const std::string rp = results_path.string();
  if (!results.is_object() || !results.contains("rows") || !results["rows"].is_array())
    throw InputError(rp, "rows", "expected the result table of sprawl doe (doe/results.h)");
  if (!results.contains("columns") || !results["columns"].is_array())
    throw InputError(rp, "columns", "expected a list of {name, unit, role}");
  std::vector<std::string> factor_paths;
  for (const auto& c : results["columns"])
    if (c.is_object() && c.value("role", "") == "factor" && c.contains("name") && c["name"].is_string() &&
        find_parameter(c["name"].get<std::string>()))
      factor_paths.push_back(c["name"].get<std::string>());

  std::vector<std::string> links;
  int built = 0;
  for (std::size_t r = 0; r < results["rows"].size(); ++r) {
    const nlohmann::json& row = results["rows"][r];
    if (!row.is_object() || !row.contains("run_index") || !row["run_index"].is_number_integer())
      throw InputError(rp, "rows[" + std::to_string(r) + "].run_index", "expected an integer");
    const std::string idx = std::to_string(row["run_index"].get<long>());
    const fs::path runs = fs::path(dir) / "runs";
    const fs::path html = runs / (idx + ".html"), csv = runs / (idx + ".csv"), summary = runs / (idx + ".json");
    if (!fs::exists(html) && fs::exists(csv)) {
      std::vector<std::pair<std::string, Json>> sets;
      for (const std::string& f : factor_paths)
        if (row.contains(f) && !row[f].is_null()) sets.emplace_back(f, row[f]);
      write_output(html.string(),
                   run_page(csv.string(), fs::exists(summary) ? summary.string() : "", "", sets, three_js));
      ++built;
    }
    links.push_back(fs::exists(html) ? link_from(g_view.out, html) : "");
  }
  std::string title = fs::path(dir).filename().string();
  if (title.empty()) title = fs::absolute(dir).parent_path().filename().string();
  write_output(g_view.out, view::build_study_page(results, links, title));
  std::cerr << "sprawl view: " << results["rows"].size() << " runs, "
            << std::count_if(links.begin(), links.end(), [](const std::string& l) { return !l.empty(); })
            << " with a run page (" << built << " built from runs/<run_index>.csv)\n";
  return 0;
}

// An optimizer's folder (sprawl optimize --out DIR: history.json, result.json, best_design.json):
// the table of every simulated point, and the best point's row linked to its run page
// DIR/best_run.html, which is built the first time by simulating best_design.json
// (DIR/best_run.csv and DIR/best_run.json keep that run).
int run_optimize_view(const std::string& dir, const std::string& three_js) {
  const fs::path history_path = fs::path(dir) / "history.json", result_path = fs::path(dir) / "result.json";
  if (!fs::exists(result_path))
    throw InputError(dir, "",
                     "an optimizer folder without result.json (the search did not finish; rerun sprawl "
                     "optimize with the same --out to resume it)");
  const nlohmann::json history = read_json_file(history_path.string(), "optimization history");
  const nlohmann::json result = read_json_file(result_path.string(), "optimization result");
  const std::string hp = history_path.string(), rp = result_path.string();
  if (!history.is_object() || !history.contains("rows") || !history["rows"].is_array())
    throw InputError(hp, "rows", "expected the history table of sprawl optimize");
  if (!history.contains("columns") || !history["columns"].is_array())
    throw InputError(hp, "columns", "expected a list of {name, unit, role}");
  if (!result.is_object() || !result.contains("found") || !result["found"].is_boolean())
    throw InputError(rp, "found", "expected the result of sprawl optimize (true or false)");
  std::vector<std::string> links(history["rows"].size());
  const fs::path best_design = fs::path(dir) / "best_design.json";
  bool built = false;
  if (result["found"].get<bool>() && fs::exists(best_design)) {
    if (!result.contains("best_index") || !result["best_index"].is_number_integer())
      throw InputError(rp, "best_index", "expected an integer");
    const long best = result["best_index"].get<long>();
    const fs::path html = fs::path(dir) / "best_run.html";
    if (!fs::exists(html)) {
      const fs::path csv = fs::path(dir) / "best_run.csv", summary = fs::path(dir) / "best_run.json";
      std::string source;
      const Scenario s = api::resolve_design(best_design.string(), {}, &source);
      RunResult r;
      const nlohmann::ordered_json sum = api::simulate_summary(s, source, &r);
      {
        std::ofstream out(csv);
        if (!out) throw InputError(csv.string(), "", "cannot write the best run's trajectory");
        write_trajectory_csv(r.trajectory, out);
      }
      write_output(summary.string(), sum.dump(2) + "\n");
      write_output(html.string(), run_page(csv.string(), summary.string(), "", {}, three_js));
      built = true;
    }
    for (std::size_t i = 0; i < history["rows"].size(); ++i) {
      const nlohmann::json& row = history["rows"][i];
      if (row.is_object() && row.contains("index") && row["index"].is_number_integer() &&
          row["index"].get<long>() == best)
        links[i] = link_from(g_view.out, html);
    }
  }
  std::string title = fs::path(dir).filename().string();
  if (title.empty()) title = fs::absolute(dir).parent_path().filename().string();
  write_output(g_view.out, view::build_study_page(history, links, title + " (optimizer)"));
  std::cerr << "sprawl view: " << history["rows"].size() << " simulated points; "
            << (result["found"].get<bool>() ? std::string("the best point's row links to best_run.html") +
                                                  (built ? " (simulated now from best_design.json)" : "")
                                            : std::string("no feasible point, so no best run"))
            << "\n";
  return 0;
}

int run_view() {
  const std::string& in = g_view.input;
  if (!fs::exists(in)) throw InputError(in, "", "no such file or directory");
  const std::string three_js = view::load_three_js();
  if (fs::is_directory(in)) {
    if (!fs::exists(fs::path(in) / "results.json") && fs::exists(fs::path(in) / "history.json"))
      return run_optimize_view(in, three_js);
    return run_study_view(in, three_js);
  }
  const std::string page = run_page(in, g_view.summary, g_view.design, {}, three_js);
  write_output(g_view.out, page);
  std::cerr << "sprawl view: wrote " << (g_view.out.empty() ? "stdout" : g_view.out) << " (" << page.size() / 1024
            << " KiB)\n";
  return 0;
}

}  // namespace

void register_view_commands(CLI::App& app) {
  g_view_cmd = app.add_subcommand("view",
                                  "one self-contained HTML page that plays a run (FILE.csv from simulate "
                                  "--trajectory) or tables a study (a folder with results.json)");
  g_view_cmd
      ->add_option("INPUT", g_view.input,
                   "trajectory CSV, a study folder holding results.json, or a sprawl optimize --out folder")
      ->required();
  g_view_cmd->add_option("--summary", g_view.summary,
                         "the run's summary JSON (simulate --out): status, metrics and the design as run");
  g_view_cmd->add_option("--design", g_view.design,
                         "design file for the robot's geometry (default: the summary's, else the shipped design)");
  g_view_cmd->add_option("--out", g_view.out, "write the HTML here (default: stdout)");
}

int run_view_commands() { return g_view_cmd->parsed() ? run_view() : -1; }

}  // namespace sprawl::cli
