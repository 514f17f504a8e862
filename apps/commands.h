// The CLI verbs. Each registers its options on a CLI11 subcommand; run_selected runs the one
// the user chose and returns the exit code.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/scenario_io.h"

namespace sprawl::cli {

void register_commands(CLI::App& app);
int run_selected(CLI::App& app);

// Verb groups in their own files; run_* returns -1 when none of its verbs was chosen.
void register_doe_commands(CLI::App& app);
int run_doe_commands();
void register_score_commands(CLI::App& app);
int run_score_commands();
void register_optimize_commands(CLI::App& app);
int run_optimize_commands();
void register_synth_commands(CLI::App& app);
int run_synth_commands();
void register_explain_commands(CLI::App& app);
int run_explain_commands();
void register_calibrate_commands(CLI::App& app);
int run_calibrate_commands();
void register_view_commands(CLI::App& app);
int run_view_commands();

// The design a verb runs: DESIGN (or the shipped Sprawlita design when omitted) plus --set
// overrides in order. `source` receives the design's name for the summary.
Scenario resolve_design(const std::string& design, const std::vector<std::string>& sets, std::string* source);

// The shipped data folder (data/ of the source tree, or SPRAWL_DATA_DIR from the environment).
std::string data_dir();

// Writes `text` to `path`, or to stdout when path is empty or "-". Throws InputError if it cannot.
void write_output(const std::string& path, const std::string& text);

}  // namespace sprawl::cli
