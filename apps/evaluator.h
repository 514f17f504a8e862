// The simulator as the DOE engine's (and the optimizer's) evaluator: a RunRequest's `set`
// applied to the base design, one fresh simulation, the run summary as responses.
#pragma once

#include <string>

#include "doe/runner.h"
#include "doe/study.h"

namespace sprawl::cli {

// `base_design` is a design file ("" = the shipped Sprawlita design). The request's seed is
// reduced to simulation.seed (which only matters when simulation.perturbation > 0). Status:
// ok -> ok; nose_dive, flip, backward, stall -> unstable; nonfinite -> nonfinite; timeout (over
// simulation.max_wall_s) -> timeout; anything else -> failed;
// the metrics status leads failure_reason ("nose_dive: ...").
doe::Evaluator make_simulation_evaluator(const std::string& base_design);

// Every response name of `study` must be a run-summary metric (the evaluator's responses):
// checked before the first run, so a misspelt response does not fail every run after the work
// (InputError naming `file` and "responses[i]").
void check_study_responses(const doe::Study& study, const std::string& file);

// A PathValidator over the scenario's parameter paths (throws InputError with the nearest paths).
doe::PathValidator scenario_path_validator();

}  // namespace sprawl::cli
