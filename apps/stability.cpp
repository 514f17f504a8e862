#include "apps/stability.h"

#include <cmath>

#include "core/robot_model.h"
#include "optimize/floquet.h"
#include "physics_bullet/disturbance.h"
#include "physics_bullet/stride_map.h"

namespace sprawl::cli {

nlohmann::ordered_json stability_summary(const Scenario& s, int jobs) {
  const RobotModel model = compile_model(s);
  const StrideMap map(model);
  const int strides = static_cast<int>(s.simulation.duration / s.gait.stride_period);
  const SimState x0 = map.settle(strides);
  const Eigen::VectorXd r0 = reduce_state(x0);
  const opt::FloquetResult f =
      opt::floquet_multipliers([&](const Eigen::VectorXd& r) { return map(r, x0); }, r0, reduced_steps(), {}, jobs);
  nlohmann::ordered_json j;
  j["floquet_max"] = f.max_magnitude;
  nlohmann::ordered_json mags = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(6, f.multipliers.size()); ++i)
    mags.push_back(std::abs(f.multipliers[i]));
  j["floquet_multipliers"] = mags;
  j["floquet_fixed_point_residual"] = f.fixed_point_residual;

  DisturbanceOptions o;
  o.trials = s.simulation.disturbance_trials;
  o.seed = static_cast<std::uint64_t>(s.simulation.seed) + 1;
  o.settle_strides = strides;
  const DisturbanceResult d = disturbance_rejection(model, o);
  j["disturbance_trials"] = d.trials;
  j["disturbance_survived"] = d.survived_fraction;
  j["disturbance_recovery_strides"] = std::isfinite(d.mean_recovery_strides)
                                          ? nlohmann::ordered_json(d.mean_recovery_strides)
                                          : nlohmann::ordered_json();
  nlohmann::ordered_json detail = nlohmann::ordered_json::array();
  for (const DisturbanceTrial& t : d.detail)
    detail.push_back(
        {{"kind", t.kind}, {"magnitude", t.magnitude}, {"status", t.status}, {"recovery_strides", t.recovery_strides}});
  j["stability_detail"] = {{"reference_speed", d.reference_speed},
                           {"reference_status", d.reference_status},
                           {"trials", detail},
                           {"map_evaluations", f.map_evaluations}};
  return j;
}

}  // namespace sprawl::cli
