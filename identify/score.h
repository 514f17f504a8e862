// `sprawl score RESULTS --measured FILE --experiment ID`: a study's runs ranked by their misfit
// against one measured experiment (identify/measured.h: the sum of squared z-scores), e.g. a
// calibration sweep against the paper's Table 2 (docs/calibration.md). No physics: it reads a
// results table (doe/results.h's format) that a study already wrote.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace sprawl::identify {

struct ScoreRequest {
  std::string results_file;   // names the table in messages and in the ranking
  std::string measured_file;  // measured data (read here)
  std::string experiment;     // its id; "" = the file's first experiment
  int top = 10;               // how many runs the ranking lists
  bool require_period1 = false;
};

struct Ranking {
  // {results, measured, experiment, rows_considered, require_period1,
  //  ranked: [{run_index, misfit, factors: {PATH: V}, z: {metric: z}, period1?, speed?}]}
  nlohmann::ordered_json report;
  std::string measured_name;  // the measured data's name, for the CLI's summary line
};

// Checks the table's shape first (InputError naming results_file and the key: columns of
// {name, role}, rows that are objects with an integer run_index and a string status), then the
// measured file and the experiment, and that the table records every observed metric. Only ok
// runs (and, with require_period1, period-1 runs) are ranked; ties keep run order.
Ranking score_results(const nlohmann::json& results, const ScoreRequest& request);

}  // namespace sprawl::identify
