#include "report/figures.h"

#include <fstream>
#include <sstream>
#include <vector>

#include "core/metrics.h"
#include "report/plot.h"

namespace sprawl::plot {

using nlohmann::ordered_json;

std::string residual_figure_script(const ordered_json& report, const std::string& out_name) {
  const auto& given = report["baseline"]["residuals_as_given"];
  const auto& cal = report["baseline"]["residuals"];
  const ordered_json* ext = report.contains("extended_residuals") ? &report["extended_residuals"] : nullptr;
  std::ostringstream gp;
  gp << gnuplot_terminal(out_name, 1200, 600) << "set title "
     << gnuplot_string("sprawl explain: z-scores (simulated - measured) / sigma, cause: " +
                       report["cause"].get<std::string>())
     << "\nset style data histogram\nset style histogram clustered gap 1\n"
     << "set style fill solid 0.8 border -1\nset boxwidth 0.9\nset xtics rotate by -45 scale 0 font ',8'\n"
     << "set ylabel 'z'\nset grid ytics\nset key top left\nset yrange [*:*]\n$d << EOD\n";
  for (std::size_t i = 0; i < given.size(); ++i) {
    auto z = [](const ordered_json& r) { return r["z"].is_number() ? r["z"].get<double>() : 0.0; };
    // A phase-averaged trace's bins (trace_<name>_<k>) are one group of bars, labelled once at
    // its bin 0, so that a few traces of many bins keep the labels readable.
    const std::string obs = given[i]["observable"].get<std::string>();
    int trace = 0, bin = 0;
    const bool is_bin = parse_trace_metric(obs, &trace, &bin) && bin >= 0;
    const std::string label =
        !is_bin    ? given[i]["experiment"].get<std::string>() + ":" + obs
        : bin == 0 ? given[i]["experiment"].get<std::string>() + ":" + obs.substr(0, obs.rfind('_')) + " (bins)"
                   : std::string();
    gp << gnuplot_string(label) << " " << z(given[i]) << " " << z(cal[i]) << " " << (ext ? z((*ext)[i]) : 0.0) << "\n";
  }
  gp << "EOD\nplot $d using 2:xtic(1) title 'design as given', '' using 3 title 'calibrated baseline'"
     << (ext ? ", '' using 4 title 'extended model'" : "") << "\n";
  return gp.str();
}

bool convergence_figure(const ordered_json& history_rows, const ConvergenceLabels& labels, const std::string& dir) {
  const std::string dat = dir + "/convergence.dat", gp = dir + "/convergence.gp";
  std::ofstream d(dat);
  d << "# evaluation objective feasible best_so_far (" << labels.objective << ")\n";
  bool have = false;
  double best = 0;
  int i = 0;
  for (const auto& row : history_rows) {
    const bool feasible = row.value("feasible", false);
    const auto& obj = row.contains("objective") ? row["objective"] : ordered_json();
    if (feasible && obj.is_number()) {
      const double v = obj.get<double>();
      if (!have || (labels.maximize ? v > best : v < best)) best = v;
      have = true;
    }
    d << i++ << " " << (obj.is_number() ? obj.dump() : "NaN") << " " << (feasible ? 1 : 0) << " "
      << (have ? std::to_string(best) : "NaN") << "\n";
  }
  d.close();
  if (!have) return false;  // gnuplot would fail on an all-NaN column
  // SCREEN+<local>: a dashed line after each of its phases, in their order in the history: the
  // screen (rows of start -1), the surrogate (start -2) and the edge phase (start -3), each right
  // after the one before, then the local searches.
  struct Phase {
    int start;
    const char* name;
    int rows = 0;
  };
  Phase phases[] = {{-1, "screen"}, {-2, "surrogate"}, {-3, "edge"}};
  for (const auto& row : history_rows)
    for (Phase& p : phases) p.rows += row.value("start", 0) == p.start;
  std::ostringstream g;
  const auto divider = [&](int at, const std::string& label, double height, const char* justify) {
    g << "set arrow from " << at - 0.5 << ", graph 0 to " << at - 0.5 << ", graph 1 nohead dt 2 lc rgb 'gray40'\n"
      << "set label " << gnuplot_string(label) << " at " << at - 0.5 << ", graph " << height << " " << justify
      << " front\n";
  };
  if (phases[0].rows > 0) {
    std::vector<const Phase*> present;
    for (const Phase& p : phases)
      if (p.rows > 0) present.push_back(&p);
    int at = 0;
    for (std::size_t k = 0; k < present.size(); ++k) {
      at += present[k]->rows;
      const bool last = k + 1 == present.size();
      const std::string label =
          std::string(present[k]->name) + " | " + (last ? "local searches" : present[k + 1]->name);
      // Near the right edge (the local searches may have little or no budget) the last label ends at its line.
      const bool near_end = k > 0 && last && at > 0.8 * i;
      divider(at, label, 0.97 - 0.05 * static_cast<double>(k), near_end ? "right" : "center");
    }
  }
  g << gnuplot_terminal("convergence.png", 900, 560) << "set title "
    << gnuplot_string(labels.name + ": " + labels.algorithm + ", " + (labels.maximize ? "maximize " : "minimize ") +
                      labels.objective)
    << "\nset xlabel 'evaluation'\nset ylabel " << gnuplot_string(labels.objective) << "\nset grid\n"
    << "set key bottom right\n"
    << "plot 'convergence.dat' using 1:($3==1?$2:1/0) with points pt 7 ps 0.6 lc rgb '#1f77b4' title 'feasible', \\\n"
    << "     'convergence.dat' using 1:($3==0?$2:1/0) with points pt 2 ps 0.6 lc rgb '#d62728' title 'infeasible', \\\n"
    << "     'convergence.dat' using 1:4 with steps lw 2 lc rgb 'black' title 'best feasible so far'\n";
  run_gnuplot(gp, g.str(), dir + "/convergence.png");
  return true;
}

}  // namespace sprawl::plot
