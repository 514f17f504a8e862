// The paper's figures from a study's result table (docs/architecture.md, "Result table" and
// `sprawl plot RESULTS --figure NAME [--out FILE.png]`), drawn by gnuplot.
//
// Figures (each picks its factors by parameter path from the results' factor columns):
//   stride_period      Fig. 4: speed against gait.stride_period [ms].
//   hip_stiffness      Fig. 6: speed against hip.stiffness.
//   leg_angles         Fig. 7: the legs.intersection.x x legs.intersection.z grid; two circles per
//                      stable point (radius proportional to speed_min and speed_max), unstable cells
//                      shaded, body, hips, and the legs' lines of action to the fastest stable point.
//   stiffness_x_angle  Fig. 8 a-e: one Fig. 7 panel per hip.stiffness level (up to 6), the peak
//                      stable speed and the fraction of stable period-1 configurations against it.
//   battery            battery.mass x battery.x interaction: speed against battery.x, one line per mass.
// Conventions shared by all of them:
//   - a run is stable when its status is "ok"; any other status (unstable, failed, timeout,
//     nonfinite) is drawn as a failure, never averaged into a mean;
//   - replicates of a design point are pooled: mean speed over its ok runs, error bars from the
//     smallest to the largest ok speed; a grid point (Figs. 7, 8) is stable only if every one of
//     its runs is ok, and period-1 only if every run is;
//   - factors of the study that the figure does not use and that take more than one value become
//     one line per combination (sweep figures) or are refused (grid figures: the message says
//     which figure fits).
//
// Files: render(results, figure, "dir/fig.png") writes
//   dir/fig.png       the figure (PNG: pngcairo if the gnuplot has it, else png; or SVG for .svg)
//   dir/fig.png.gp    the gnuplot script, self-contained (its data is inlined as named datablocks);
//                     edit it and rerun `gnuplot fig.png.gp` in dir to restyle
//   dir/fig.png.dat   the same data as plain whitespace-separated tables, one gnuplot index per
//                     block, each introduced by a comment naming it and its columns, for other tools.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sprawl::plot {

// The valid values of `figure`, in the order above.
std::vector<std::string> figure_names();

// A figure as text: the gnuplot script (data inlined) and the data as a plain table file.
struct Figure {
  std::string script;
  std::string data;
};

// Builds `figure` from a parsed results.json. `out_file` is written verbatim into the script's
// `set output`; it must end in .png or .svg. `results_file` only names the results in messages.
// Throws InputError (core/error.h) for an unknown figure (the message lists the valid ones), an
// unsupported extension, or results that lack a factor or response the figure needs (the
// message names it and lists what the results have).
Figure build_figure(const nlohmann::json& results, const std::string& figure, const std::string& out_file,
                    const std::string& results_file = "");

// build_figure(...).script.
std::string figure_script(const nlohmann::json& results, const std::string& figure, const std::string& out_file,
                          const std::string& results_file = "");

// Writes out_file.gp and out_file.dat next to out_file, runs gnuplot (Debian package
// gnuplot-nox; `gnuplot` on PATH) in out_file's folder, and checks that out_file exists and is
// not empty. Throws InputError as build_figure does, and std::runtime_error if gnuplot is not on
// PATH, fails (the message carries its stderr), or leaves no output.
void render(const nlohmann::json& results, const std::string& figure, const std::string& out_file,
            const std::string& results_file = "");

// ---- The one gnuplot emitter: every figure of the CLI (plot, optimize's convergence, explain's
// residuals) is written through these, so quoting and the terminal choice are the same everywhere.
// A gnuplot double-quoted string literal of s (backslash escapes; terminals run noenhanced).
std::string gnuplot_string(const std::string& s);
// "set terminal ..." (pngcairo when the gnuplot has it, else png; or svg for .svg) and
// "set output" for `out_name` (a file name relative to the script's folder; .png or .svg, else
// InputError).
std::string gnuplot_terminal(const std::string& out_name, int width, int height);
// Writes `script` to script_file and runs gnuplot on it in that file's folder (the shell quoting
// is safe for any path). Throws std::runtime_error when gnuplot is missing, fails (its stderr is
// in the message) or leaves `out_file` missing or empty.
void run_gnuplot(const std::string& script_file, const std::string& script, const std::string& out_file);

}  // namespace sprawl::plot
