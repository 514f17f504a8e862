// One simulated run and its summary, as `sprawl simulate` reports it (docs/architecture.md "Run summary").
// The DOE evaluator, the optimizer and the Python module all call this, so a run means the
// same thing everywhere.
#pragma once

#include <nlohmann/json.hpp>

#include "core/metrics.h"
#include "core/scenario.h"
#include "core/trajectory.h"

namespace sprawl {

struct RunResult {
  Trajectory trajectory;
  Metrics metrics;
  double wall_time_s = 0;
};

MetricsOptions metrics_options(const Scenario& s);
RunResult run_scenario(const Scenario& s);

// The summary JSON: metrics (with "units"), steps, dt, duration, wall_time_s.
nlohmann::ordered_json run_summary(const RunResult& r, const Scenario& s);

}  // namespace sprawl
