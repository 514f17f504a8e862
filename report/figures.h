// The figures of `sprawl explain` and `sprawl optimize`, built on the one gnuplot emitter of
// report/plot.h (gnuplot_string, gnuplot_terminal, run_gnuplot), so that their quoting and their
// terminal choice are those of `sprawl plot`. The CLI decides what to say when a figure cannot be
// drawn; these functions only build and render.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace sprawl::plot {

// The gnuplot script of explain's residual figure: the z-scores of every observation for the
// design as given, the calibrated baseline and (when the report has extended_residuals) the
// extended model, one cluster per experiment:observable (a phase-averaged trace's bins are one
// group, labelled once). `report` is the explain report (identify/explain.h); `out_name` is the
// output's file name (.png or .svg, else InputError).
std::string residual_figure_script(const nlohmann::ordered_json& report, const std::string& out_name);

// What the convergence figure's title and axis name.
struct ConvergenceLabels {
  std::string name, algorithm, objective;
  bool maximize = true;
};
// optimize's convergence figure from history.json's rows ({start, objective, feasible}): writes
// DIR/convergence.dat (evaluation, objective, feasible, best feasible so far), then, when some
// point is feasible, DIR/convergence.gp and DIR/convergence.png (a dashed line after each phase of
// a SCREEN+<local> search that is present: screen, surrogate, edge; history order). Returns false, with only the .dat
// written, when no point is feasible (there is nothing to draw); std::runtime_error as run_gnuplot.
bool convergence_figure(const nlohmann::ordered_json& history_rows, const ConvergenceLabels& labels,
                        const std::string& dir);

}  // namespace sprawl::plot
