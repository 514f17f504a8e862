// Stability measures of a design's gait (issue "optimize", section 1), joining the robot's
// stroboscopic map (physics_bullet/stride_map.h) to the Floquet computation
// (optimize/floquet.h) and the seeded disturbances (physics_bullet/disturbance.h).
#pragma once

#include <nlohmann/json.hpp>

#include "core/scenario.h"

namespace sprawl::cli {

// Keys (added to a run summary): floquet_max [-] (largest multiplier magnitude, < 1 locally
// stable), floquet_multipliers (the 6 largest magnitudes), floquet_fixed_point_residual [-]
// (|P(x0) - x0| in finite-difference steps: above ~1 the gait is not period-1 and the
// multipliers describe a point, not an orbit), disturbance_survived [-] (fraction of the seeded
// trials survived), disturbance_recovery_strides [strides], disturbance_trials, and
// "stability_detail" with every trial. The gait is settled for the whole run's duration first.
nlohmann::ordered_json stability_summary(const Scenario& s, int jobs);

}  // namespace sprawl::cli
