// Metrics: the run summary computed from a recorded Trajectory (core/trajectory.h), and the
// leg step-response analysis. Pure functions, no Bullet; the names are the keys of
// `sprawl simulate`'s summary and of study responses (docs/architecture.md, "Run summary").
//
// Paper: IMECE2004-62117 (Sprawl dynamic model). Where a definition comes from the paper it is cited
// below; everything else is this project's definition, stated here.
//
// ---- Analysis window --------------------------------------------------------------------------
// Stride k spans [tr.strobe[k].t, tr.strobe[k+1].t] (tripod A's valve opens at each strobe time).
// A stride is analysable if it starts at or after `transient` and both of its strobe samples exist
// (a run that ended early has no closing strobe for its last stride). The last `analysis_strides`
// analysable strides are analysed; they are consecutive, and the window is
// [analysis_start, analysis_end] = [start of the first, end of the last]. Sample-based quantities use
// the tr.samples whose t lies in the stride (ends included) or in the window.
//
// ---- Period-1 (THE project definition) -----------------------------------------------------------
// A gait is period-1 when its stroboscopic return map at stride starts has converged, i.e. the state
// at the start of every analysed stride repeats (paper, Fig. 7: "if two circles are visible [min and
// max speed differ], it is an indication of non-period-1 running"; Fig. 8e counts "period-1 running").
// State vector x at each strobe sample (x, y and yaw are neutral and excluded):
//   z [m]; roll, pitch [rad]; body COM velocity in the heading frame (yaw removed: forward, lateral,
//   vertical) [m/s]; angular velocity in the body frame [rad/s]; hip_q[6] [rad]; hip_qd[6] [rad/s];
//   piston_x[6] [m]; piston_xd[6] [m/s]; pressure[6] [Pa].
// Scale of component j: s_j = max(floor_j, mean over analysed strides of (max - min of x_j over the
// stride's samples)). Floors keep a quantity that does not move from dividing by ~0:
//   1e-4 m (z), 1e-3 rad (roll, pitch, hip_q), 1e-3 m/s (body velocity, piston_xd),
//   1e-2 rad/s (angular velocity, hip_qd), 1e-5 m (piston_x), 1 Pa (pressure).
// period1_residual = max over j and over the analysed strides k of |x_j(end of k) - x_j(start of k)| / s_j
// (end of k = start of k+1, so every consecutive pair of strobe samples in the window is compared);
// period1 = period1_residual <= period1_tol. The tolerance is relative to each state's own range over
// a stride, not absolute (docs/bullet_notes.md, section 3: an absolute test fails
// steady gaits on large rates). A period-2 gait fails it. period1 says nothing about `status`: read both.
//
// ---- Status ---------------------------------------------------------------------------------------
// "ok", or the first failure mode in this order:
//   tr.status if it is not "ok" ("flip", "nonfinite": the run ended early), copied;
//   "too_short": fewer than 2 analysable strides (also: no samples or no strobe);
//   "nonfinite": speed or period1_residual is not finite (non-finite recorded state);
//   "nose_dive": front body-corner normal impulse over the window > nose_impulse_frac * body_weight *
//                window duration (paper, Figs. 7 and 8: the "nose dived" configurations);
//   "backward": speed <= -stall_speed (the body runs tail first: a hexapod's legs can drive it
//               backward, and a gait's speed without its sign counted such runs as fast and stable);
//   "stall": |speed| < stall_speed.
// failure_reason says why, with the numbers; it is empty when status is "ok".
// Every metric is computed whatever the status; one that cannot be computed is NaN (JSON null).
#pragma once

#include <array>
#include <limits>
#include <utility>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/trajectory.h"

namespace sprawl {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct MetricsOptions {
  double transient = 1.0;           // strides starting before this time are not analysed [s]
  int analysis_strides = 10;        // analyse at most the last N complete strides
  double period1_tol = 0.05;        // max stride-to-stride change of the strobe state / its range [-]
  double stall_speed = 0.05;        // [m/s]
  double nose_impulse_frac = 0.01;  // nose dive if front-corner impulse > frac * weight * window time [-]
  int phase_bins = 0;               // phase-averaged traces: bins per stride, 0 = none ("Traces" below)
};

// ---- Phase-averaged traces (opt-in: simulation.phase_bins = N > 0) -------------------------------
// Bin k (k = 0..N-1) of an analysed stride [t0, t0 + T] is [t0 + k T / N, t0 + (k + 1) T / N), T the
// stride's duration (strobe to strobe, so phase 0 is tripod A's valve opening). A bin's value is the
// time mean over the bin of the quantity, linearly interpolated between the recorded samples (so a
// bin need not hold a sample), and trace_<name>_<k> is its mean over the analysed strides:
//   pitch      body pitch [deg]
//   com_z      body COM height [m]
//   hip_<pair> hip_q of the pair's two legs [deg], each at its own tripod's phase: the tripod-A leg
//              (L1, R2, L3) in bin k, the tripod-B leg in the bin half a stride later (its valve
//              opens T/2 after tripod A's), averaged. The two legs of a pair swing half a stride
//              apart, so averaging them at the same time would cancel the stride-rate swing.
//   fz_<pair>  vertical ground force F_z of the pair's two feet, summed at the same time [N].
// All are from the recorded samples (the GRF accumulators of core/trajectory.h hold no F_z
// impulse), so fz_* depends on simulation.record_rate: a touchdown spike shorter than a sample
// interval is missed or caught depending on where the samples fall (tests/core/traces_test.cpp
// pins the size of it).
// range_floor: the smallest max - min over the bins `sprawl synth` scales its noise by (its
// sigma = noise x max(range, range_floor), docs/explain.md "Phase-averaged traces"); estimated as
// a lab's resolution of the quantity (0.1 deg of a video angle, 0.1 mm of height, 0.01 N of a
// force plate), not from the paper.
struct TraceInfo {
  const char* name;
  const char* unit;
  double range_floor;
};
inline constexpr TraceInfo kTraces[] = {{"pitch", "deg", 0.1},      {"com_z", "m", 1e-4},     {"hip_front", "deg", 0.1},
                                        {"hip_middle", "deg", 0.1}, {"hip_rear", "deg", 0.1}, {"fz_front", "N", 0.01},
                                        {"fz_middle", "N", 0.01},   {"fz_rear", "N", 0.01}};
inline constexpr int kMinPhaseBins = 4;   // fewer bins do not resolve a stride's shape
inline constexpr int kMaxPhaseBins = 50;  // bound on the summary's size (8 x 50 keys)

// "trace_<name>_<k>" with <name> in kTraces and 0 <= k < kMaxPhaseBins: true, and the trace's
// index in kTraces and k. Without "_<k>" ("trace_pitch", the form `sprawl synth` expands):
// true with *bin = -1. Anything else: false.
bool parse_trace_metric(const std::string& name, int* trace, int* bin);

// Ground reaction force of one leg pair, per leg: averaged over the pair's two legs and the analysed
// strides (paper, Fig. 5 and "Ground Reaction Forces": rear legs propel, front legs brake, middle
// legs do both, and the hind legs drag). Fore-aft = contact force projected on that sample's heading
// (cos yaw, sin yaw, 0), positive forward; vertical = world z. A simulated trajectory
// (Trajectory::grf_per_step) integrates every integration step, sum F_n * dt over the stride's
// steps, and takes the peak over every step, so neither depends on simulation.record_rate (at
// 1 kHz the samples miss the touchdown spikes of a few steps). Other trajectories (measured data):
// trapezoid rule and maximum over the samples.
struct GrfPair {
  double impulse_x = kNaN;           // integral of fore-aft force over a stride [N*s]
  double propulsive_impulse = kNaN;  // integral of its positive part [N*s], >= 0
  double braking_impulse = kNaN;     // integral of its negative part [N*s], <= 0
  double peak_z = kNaN;              // max vertical force within a stride [N]
  double swing_impulse_x = kNaN;     // fore-aft integral while the leg's valve is 0 (swing drag) [N*s]
};

struct Metrics {
  std::string status = "too_short";  // see "Status" above
  std::string failure_reason;        // human readable, with numbers; empty when status is "ok"
  int strides = 0;                   // analysed strides
  double analysis_start = kNaN;      // [s]
  double analysis_end = kNaN;        // [s]

  // Per-stride speed = heading_speed (below): the horizontal displacement of the body COM between
  // the stride's two strobe samples along the stride's mean heading / stride time, signed, > 0 nose first
  // (paper, Fig. 7: min and max speed at steady state, equal for period-1; the paper's speeds are
  // forward speeds). A backward runner has speed < 0 and status "backward".
  double speed = kNaN;          // mean per-stride speed [m/s]
  double speed_min = kNaN;      // [m/s]
  double speed_max = kNaN;      // [m/s]
  double speed_cv = kNaN;       // population std / |mean| of the per-stride speed [-]
  double speed_forward = kNaN;  // net world-x displacement over the window / window time [m/s]
  double yaw_rate = kNaN;       // mean heading rate [deg/s]

  bool period1 = false;            // see "Period-1" above
  double period1_residual = kNaN;  // [-]
  std::string period1_worst;       // the return-map component that sets the residual

  // Paper, Table 2 ("Value per Stride"), means over analysed strides of max - min within a stride.
  double delta_com_z = kNaN;         // body COM height [m]
  double delta_theta_front = kNaN;   // hip_q, mean of the pair's left and right leg [deg]
  double delta_theta_middle = kNaN;  // [deg]
  double delta_theta_rear = kNaN;    // [deg]
  double delta_pitch = kNaN;         // body pitch [deg]
  double mean_pitch = kNaN;          // time mean of pitch over the window [deg], > 0 nose up

  std::array<GrfPair, 3> grf;  // indexed by leg_pair(): 0 front, 1 middle, 2 rear

  double rear_body_contact_fraction = kNaN;  // window samples where sphere 8 or 9 penetrates [-]
  double front_body_contact_impulse = kNaN;  // |normal (z) force| of spheres 6, 7 over the window [N*s]
  double mean_feet_in_contact = kNaN;        // mean number of feet (spheres 0..5) penetrating [-]

  // Phase-averaged traces ("Traces" above), in kTraces order, each of MetricsOptions::phase_bins
  // bins; empty when phase_bins is 0 (the summary then holds no trace_* key).
  std::vector<std::vector<double>> traces;
};

// Speed along a heading [m/s]: the horizontal displacement from `from` to `to` (world, [m])
// projected on (cos heading, sin heading), over `duration` [s]; > 0 nose first; NaN when
// duration <= 0. The one definition of a stride's speed: compute_metrics passes the stride's mean
// heading, the direction of the time integral of (cos yaw, sin yaw) over the stride (for a steady
// turn that is the chord's direction, so a circle's stride speed is its chord over the stride
// time). A simulated trajectory (Trajectory::grf_per_step) integrates every integration step, the
// step's yaw held over [t_n, t_n + dt), as the GRF accumulators do (accumulated_heading of the two
// strobe samples), so the speed does not depend on simulation.record_rate; the disturbance trials
// (physics_bullet/disturbance.h) use the same accumulators. Other trajectories (measured data):
// trapezoid rule over the recorded samples.
double heading_speed(const Vec3& from, const Vec3& to, double duration, double heading);

// The speed criteria of "Status" above, the one place they are written: "backward" when
// speed <= -stall_speed, "stall" when |speed| < stall_speed, else "" (a NaN speed gives "").
// classify (compute_metrics) and the disturbance trials (physics_bullet/disturbance.cpp) use it.
std::string speed_failure(double speed, const MetricsOptions& opt);

// The mean heading [rad] over [from.t, to.t) from the samples' per-step accumulators
// (Sample::heading_cum_cos, heading_cum_sin): atan2 of their differences.
double accumulated_heading(const Sample& from, const Sample& to);

Metrics compute_metrics(const Trajectory& tr, const MetricsOptions& opt);

// Keys as the Metrics fields (GRF: grf_<front|middle|rear>_<field>), NaN and inf as null, plus
// "units": {key: unit} for every numeric key.
nlohmann::ordered_json metrics_to_json(const Metrics& m);

// The keys a run adds to the metrics in its summary (physics_bullet/run.cpp run_summary), with units.
inline constexpr std::pair<const char*, const char*> kRunSummaryUnits[] = {
    {"steps", "-"}, {"dt", "s"}, {"duration", "s"}, {"wall_time_s", "s"}};

// The unit of a run-summary key: of every metrics_to_json key ("-" for the booleans and for
// counts) and of kRunSummaryUnits; "" for any other name (a response of another evaluator).
// The one list of metric units: results tables label their response columns with it.
std::string metric_unit(const std::string& name);

// Every key a run summary of `sprawl simulate` can hold (metrics_to_json, the run's steps, dt,
// duration, wall_time_s, and the stability keys of --stability): the names a study response,
// a measured observation or an optimizer objective may use. Checked before the first run.
const std::vector<std::string>& summary_metric_names();

// Throws InputError(file, key, ...) if `name` is not in summary_metric_names() nor a trace bin
// trace_<name>_<k> (parse_trace_metric; the bins a summary holds depend on phase_bins); the message
// lists the nearest names.
void check_metric_name(const std::string& name, const std::string& file, const std::string& key);

// ---- Leg step response (paper, "Leg stiffness": "the maximum overshoot occurs at 55 ms, which is
// the nominal duration of swing phase") ----------------------------------------------------------
// q(t) released at t[0] from q[0] != 0 at rest, settling to 0. Half-period peaks are the extrema of
// |q| between successive zero crossings, after the release; the count stops at the first one below
// kStepPeakFloor * |q0|, where sampling and noise dominate.
inline constexpr double kStepPeakFloor = 0.01;  // [-]

struct StepResponse {
  double t_max_overshoot = kNaN;  // time from t[0] of the first peak (opposite sign to q0) [s],
                                  // refined by a parabola through the 3 samples around it
  double overshoot_ratio = kNaN;  // |q at that peak| / |q0| [-]
  double log_decrement = kNaN;    // per full period: 2 * mean ln(|peak_i| / |peak_i+1|) [-]; needs 2 peaks
  double settling_time = kNaN;    // last time (from t[0]) with |q| > 0.05 |q0| [s]; NaN if not settled
  double initial = kNaN;          // q0 [unit of q]
  int peaks = 0;                  // half-period peaks found
};

// t increasing, same size as q; throws std::invalid_argument otherwise.
StepResponse analyze_step_response(const std::vector<double>& t, const std::vector<double>& q);
nlohmann::ordered_json step_response_to_json(const StepResponse& r);

}  // namespace sprawl
