#include "physics_bullet/disturbance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>

#include "core/metrics.h"
#include "physics_bullet/stride_map.h"

namespace sprawl {
namespace {

constexpr const char* kKinds[] = {"push_forward", "push_back", "push_left", "push_right",
                                  "push_down",    "state",     "step_up",   "step_down"};
constexpr int kKindCount = 8;

double uniform(std::mt19937_64& rng) { return (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0; }
double normal(std::mt19937_64& rng) {
  return std::sqrt(-2.0 * std::log(uniform(rng))) * std::cos(2.0 * M_PI * uniform(rng));
}

double heading_of(const SimState& st) {
  const Eigen::Quaterniond q(st.quat[0], st.quat[1], st.quat[2], st.quat[3]);
  const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

struct Stride {
  double speed;
  bool front_hit;
};

// The run summary's nose-dive, backward and stall criteria (core/metrics.h "Status"), for the
// reference run and every trial.
const MetricsOptions kCriteria;

// The status of strides that ran without a flip or a non-finite state: of their second half,
// "nose_dive" if a front body corner hit harder than the nose-dive threshold, "backward" if the
// mean speed is <= -stall_speed, "stall" if |mean speed| < stall_speed, else "ok".
std::string strides_status(const std::vector<Stride>& strides) {
  bool hit = false;
  double tail = 0;
  for (std::size_t k = strides.size() / 2; k < strides.size(); ++k) {
    hit = hit || strides[k].front_hit;
    tail += strides[k].speed;
  }
  tail /= std::max<std::size_t>(1, strides.size() - strides.size() / 2);
  if (hit) return "nose_dive";
  const std::string f = speed_failure(tail, kCriteria);
  return f.empty() ? "ok" : f;
}

// Runs `strides` strides from `start`, recording each stride's speed and whether a front body
// corner hit the ground harder than the nose-dive threshold; stops early on a failure.
std::string run_strides(const RobotModel& model, const SimState& start, int strides, long steps,
                        std::vector<Stride>* out) {
  RobotSim rs(model);
  rs.set_state(start);
  const Scenario& s = model.scenario;
  const double weight = model.total_mass * s.environment.gravity;
  const double dt = s.simulation.dt, T = s.gait.stride_period;
  const double flip = s.simulation.flip_deg * M_PI / 180.0;
  for (int k = 0; k < strides; ++k) {
    const Sample a = rs.sample();  // RobotSim sums the heading (Sample::heading_cum_*) at every step
    double front_impulse = 0;
    for (long n = 0; n < steps; ++n) {
      rs.step();
      const Sample smp = rs.sample();
      front_impulse += (std::abs(smp.contact_force[6][2]) + std::abs(smp.contact_force[7][2])) * dt;
      if (n % 50 == 0) {
        if (!rs.finite()) return "nonfinite";
        if (std::abs(smp.roll) > flip || std::abs(smp.pitch) > flip) return "flip";
      }
    }
    const Sample b = rs.sample();
    out->push_back({heading_speed(a.pos, b.pos, b.t - a.t, accumulated_heading(a, b)),
                    front_impulse > kCriteria.nose_impulse_frac * weight * T});
  }
  return "ok";
}

}  // namespace

DisturbanceResult disturbance_rejection(const RobotModel& model, const DisturbanceOptions& o) {
  const StrideMap map(model);
  const long steps = map.steps_per_stride();
  const SimState settled = map.settle(o.settle_strides);
  DisturbanceResult result;
  std::vector<Stride> reference;
  std::string ref_status = run_strides(model, settled, o.strides_after, steps, &reference);
  if (ref_status == "ok") ref_status = strides_status(reference);
  double sum = 0;
  for (const Stride& s : reference) sum += s.speed;
  result.reference_speed = reference.empty() ? 0.0 : sum / reference.size();
  std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ULL + 7);
  const Eigen::VectorXd h = reduced_steps();
  double recovery_sum = 0;
  for (int t = 0; t < o.trials; ++t) {
    DisturbanceTrial trial;
    trial.kind = kKinds[t % kKindCount];
    const double scale = 0.5 + 0.5 * uniform(rng);
    SimState st = settled;
    const double psi = heading_of(st);
    const double push = scale * o.push_speed;
    RobotModel trial_model = model;
    if (trial.kind == "step_up" || trial.kind == "step_down") {
      // A step across the path, just ahead of the front feet.
      Ground& g = trial_model.scenario.environment.ground;
      g.step_x = st.pos[0] + 0.12;
      g.step_height = (trial.kind == "step_up" ? 1.0 : -1.0) * scale * o.step_height;
      trial.magnitude = g.step_height;
    } else if (trial.kind == "state") {
      Eigen::VectorXd r = reduce_state(st);
      for (int j = 0; j < r.size(); ++j) r[j] += scale * o.state_scale * 10.0 * h[j] * normal(rng);
      st = expand_state(r, settled);
      trial.magnitude = scale * o.state_scale;
    } else {
      double fwd = 0, lat = 0, up = 0;
      if (trial.kind == "push_forward") fwd = push;
      if (trial.kind == "push_back") fwd = -push;
      if (trial.kind == "push_left") lat = push;
      if (trial.kind == "push_right") lat = -push;
      if (trial.kind == "push_down") up = -push;
      st.vel[0] += fwd * std::cos(psi) - lat * std::sin(psi);
      st.vel[1] += fwd * std::sin(psi) + lat * std::cos(psi);
      st.vel[2] += up;
      trial.magnitude = push;
    }
    std::vector<Stride> after;
    trial.status = run_strides(trial_model, st, o.strides_after, steps, &after);
    if (trial.status == "ok") trial.status = strides_status(after);
    trial.survived = trial.status == "ok";
    if (trial.survived) {
      ++result.survived;
      const double band = o.recovery_tol * std::abs(result.reference_speed);  // [m/s], >= 0 either way
      int last_out = -1;
      for (std::size_t k = 0; k < after.size(); ++k)
        if (std::abs(after[k].speed - result.reference_speed) > band) last_out = static_cast<int>(k);
      if (last_out + 1 < static_cast<int>(after.size())) {
        trial.recovery_strides = last_out + 1;
        ++result.recovered;
        recovery_sum += trial.recovery_strides;
      }
    }
    result.detail.push_back(trial);
  }
  result.trials = o.trials;
  result.survived_fraction = o.trials > 0 ? static_cast<double>(result.survived) / o.trials : 0.0;
  result.mean_recovery_strides =
      result.recovered > 0 ? recovery_sum / result.recovered : std::numeric_limits<double>::quiet_NaN();
  result.reference_status = ref_status;
  return result;
}

}  // namespace sprawl
