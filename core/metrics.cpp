#include "core/metrics.h"

#include "core/scenario_io.h"  // edit_distance

#include "core/error.h"
#include "core/json_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iterator>
#include <map>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

namespace sprawl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;
constexpr double kTimeEps = 1e-9;  // a sample within this of a window end belongs to the window [s]

// Floors of the period-1 scales (metrics.h, "Period-1").
constexpr double kFloorZ = 1e-4;        // [m]
constexpr double kFloorAngle = 1e-3;    // [rad]
constexpr double kFloorVel = 1e-3;      // [m/s]
constexpr double kFloorRate = 1e-2;     // [rad/s]
constexpr double kFloorPiston = 1e-5;   // [m]
constexpr double kFloorPressure = 1.0;  // [Pa]

constexpr double kSettlingBand = 0.05;  // step response: settled within 5 % of |q0|
const char* const kPairNames[3] = {"front", "middle", "rear"};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// Index range [first, last) of the samples with t in [t0, t1].
struct Span {
  size_t first = 0, last = 0;
  size_t size() const { return last - first; }
};

Span sample_span(const std::vector<Sample>& s, double t0, double t1) {
  auto lo = std::lower_bound(s.begin(), s.end(), t0 - kTimeEps, [](const Sample& a, double t) { return a.t < t; });
  auto hi = std::upper_bound(lo, s.end(), t1 + kTimeEps, [](double t, const Sample& a) { return t < a.t; });
  return {static_cast<size_t>(lo - s.begin()), static_cast<size_t>(hi - s.begin())};
}

struct Stride {
  const Sample* start;  // strobe sample at the stride start
  const Sample* end;    // strobe sample at the stride end (= next stride's start)
  Span span;            // its tr.samples
  double duration() const { return end->t - start->t; }
};

std::vector<Stride> analysed_strides(const Trajectory& tr, const MetricsOptions& opt) {
  std::vector<Stride> out;
  for (size_t k = 0; k + 1 < tr.strobe.size(); ++k) {
    const Sample& a = tr.strobe[k];
    const Sample& b = tr.strobe[k + 1];
    if (a.t >= opt.transient - kTimeEps) out.push_back({&a, &b, sample_span(tr.samples, a.t, b.t)});
  }
  const size_t keep = std::min(out.size(), static_cast<size_t>(std::max(0, opt.analysis_strides)));
  out.erase(out.begin(), out.end() - static_cast<std::ptrdiff_t>(keep));
  return out;
}

// ---- NaN-propagating reductions ---------------------------------------------------------------

double mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double sum = 0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

// (min, max) of f over the span; NaN if it holds fewer than 2 samples or f is not finite on one.
template <class F>
std::pair<double, double> extrema(const std::vector<Sample>& s, Span span, F&& f) {
  if (span.size() < 2) return {kNaN, kNaN};
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (size_t i = span.first; i < span.last; ++i) {
    const double v = f(s[i]);
    if (!std::isfinite(v)) return {kNaN, kNaN};
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  return {lo, hi};
}

template <class F>
double range_of(const std::vector<Sample>& s, Span span, F&& f) {
  const auto [lo, hi] = extrema(s, span, f);
  return hi - lo;
}

// Trapezoid-rule integral of f(sample) dt over the span.
template <class F>
double trapezoid(const std::vector<Sample>& s, Span span, F&& f) {
  if (span.size() < 2) return kNaN;
  double sum = 0, prev = f(s[span.first]);
  for (size_t i = span.first + 1; i < span.last; ++i) {
    const double v = f(s[i]);
    sum += 0.5 * (prev + v) * (s[i].t - s[i - 1].t);
    prev = v;
  }
  return sum;
}

template <class F>
double mean_over_strides(const std::vector<Stride>& strides, F&& per_stride) {
  std::vector<double> v;
  for (const Stride& s : strides) v.push_back(per_stride(s));
  return mean(v);
}

// ---- Speed and heading ------------------------------------------------------------------------

// The stride's mean heading (core/metrics.h heading_speed): a simulated trajectory's from the
// per-step accumulators of its two strobe samples; measured ones' the time mean (trapezoid rule)
// of the unit vector (cos yaw, sin yaw) over its samples, or of its two strobe samples when the
// stride holds fewer than two samples.
double stride_heading(const Trajectory& tr, const Stride& s) {
  if (tr.grf_per_step) return accumulated_heading(*s.start, *s.end);
  if (s.span.size() >= 2) {
    const double cx = trapezoid(tr.samples, s.span, [](const Sample& x) { return std::cos(x.yaw); });
    const double cy = trapezoid(tr.samples, s.span, [](const Sample& x) { return std::sin(x.yaw); });
    return std::atan2(cy, cx);
  }
  return std::atan2(std::sin(s.start->yaw) + std::sin(s.end->yaw), std::cos(s.start->yaw) + std::cos(s.end->yaw));
}

double stride_speed(const Trajectory& tr, const Stride& s) {
  return heading_speed(s.start->pos, s.end->pos, s.duration(), stride_heading(tr, s));
}

void fill_speed(const Trajectory& tr, const std::vector<Stride>& strides, Metrics& m) {
  std::vector<double> v;
  for (const Stride& s : strides) v.push_back(stride_speed(tr, s));
  m.speed = mean(v);
  bool finite = true;
  double var = 0;
  for (double x : v) {
    finite = finite && std::isfinite(x);
    var += (x - m.speed) * (x - m.speed) / static_cast<double>(v.size());
  }
  if (finite) {
    m.speed_min = *std::min_element(v.begin(), v.end());
    m.speed_max = *std::max_element(v.begin(), v.end());
  }
  m.speed_cv = std::sqrt(var) / std::abs(m.speed);

  const Sample& a = *strides.front().start;
  const Sample& b = *strides.back().end;
  m.speed_forward = (b.pos[0] - a.pos[0]) / (b.t - a.t);
  m.yaw_rate = kDeg * mean_over_strides(strides, [](const Stride& s) {
                 return std::remainder(s.end->yaw - s.start->yaw, 2 * kPi) / s.duration();
               });
}

// ---- Period-1 ---------------------------------------------------------------------------------

struct Component {
  double value, floor;
};

// The return-map state of one sample, in the order of metrics.h ("Period-1").
std::vector<Component> return_map_state(const Sample& s) {
  std::vector<Component> x;
  x.reserve(9 + 5 * kLegs);
  x.push_back({s.pos[2], kFloorZ});
  x.push_back({s.roll, kFloorAngle});
  x.push_back({s.pitch, kFloorAngle});
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  x.push_back({c * s.vel[0] + sn * s.vel[1], kFloorVel});
  x.push_back({-sn * s.vel[0] + c * s.vel[1], kFloorVel});
  x.push_back({s.vel[2], kFloorVel});
  const Eigen::Quaterniond q = Eigen::Quaterniond(s.quat[0], s.quat[1], s.quat[2], s.quat[3]).normalized();
  const Eigen::Vector3d w_body = q.conjugate() * Eigen::Vector3d(s.omega[0], s.omega[1], s.omega[2]);
  for (int i = 0; i < 3; ++i) x.push_back({w_body[i], kFloorRate});
  for (int i = 0; i < kLegs; ++i) x.push_back({s.hip_q[i], kFloorAngle});
  for (int i = 0; i < kLegs; ++i) x.push_back({s.hip_qd[i], kFloorRate});
  for (int i = 0; i < kLegs; ++i) x.push_back({s.piston_x[i], kFloorPiston});
  for (int i = 0; i < kLegs; ++i) x.push_back({s.piston_xd[i], kFloorVel});
  for (int i = 0; i < kLegs; ++i) x.push_back({s.pressure[i], kFloorPressure});
  return x;
}

// max - min of every state component over the stride; empty if not computable.
std::vector<double> state_ranges(const Trajectory& tr, const Stride& s) {
  if (s.span.size() < 2) return {};
  const size_t n = return_map_state(*s.start).size();
  std::vector<double> lo(n, HUGE_VAL), hi(n, -HUGE_VAL);
  for (size_t i = s.span.first; i < s.span.last; ++i) {
    const auto x = return_map_state(tr.samples[i]);
    for (size_t j = 0; j < n; ++j) {
      if (!std::isfinite(x[j].value)) return {};
      lo[j] = std::min(lo[j], x[j].value);
      hi[j] = std::max(hi[j], x[j].value);
    }
  }
  for (size_t j = 0; j < n; ++j) hi[j] -= lo[j];
  return hi;
}

// Names of the return-map components, in the order of return_map_state.
std::string return_map_name(std::size_t j) {
  static const char* body[9] = {"z",          "roll",         "pitch",        "v_forward",   "v_lateral",
                                "v_vertical", "omega_x_body", "omega_y_body", "omega_z_body"};
  static const char* legs[5] = {"hip_q", "hip_qd", "piston_x", "piston_xd", "pressure"};
  static const char* leg_names[kLegs] = {"L1", "R1", "L2", "R2", "L3", "R3"};
  if (j < 9) return body[j];
  j -= 9;
  return std::string(legs[j / kLegs]) + "_" + leg_names[j % kLegs];
}

double period1_residual(const Trajectory& tr, const std::vector<Stride>& strides, std::string* worst) {
  const auto floors = return_map_state(*strides.front().start);
  std::vector<double> scale(floors.size(), 0.0);
  for (const Stride& s : strides) {
    const auto r = state_ranges(tr, s);
    if (r.empty()) return kNaN;
    for (size_t j = 0; j < r.size(); ++j) scale[j] += r[j] / static_cast<double>(strides.size());
  }
  for (size_t j = 0; j < scale.size(); ++j) scale[j] = std::max(scale[j], floors[j].floor);

  double residual = 0;
  for (const Stride& s : strides) {
    const auto a = return_map_state(*s.start);
    const auto b = return_map_state(*s.end);
    for (size_t j = 0; j < a.size(); ++j) {
      const double d = std::abs(b[j].value - a[j].value) / scale[j];
      if (!std::isfinite(d)) return kNaN;
      if (d > residual) {
        residual = d;
        *worst = return_map_name(j);
      }
    }
  }
  return residual;
}

// ---- Table 2 kinematics -----------------------------------------------------------------------

void fill_kinematics(const Trajectory& tr, const std::vector<Stride>& strides, Span window, Metrics& m) {
  const auto& S = tr.samples;
  m.delta_com_z = mean_over_strides(
      strides, [&](const Stride& s) { return range_of(S, s.span, [](const Sample& x) { return x.pos[2]; }); });
  const auto delta_theta = [&](int pair) {
    return kDeg * mean_over_strides(strides, [&](const Stride& s) {
             const auto hip = [&](int leg) {
               return range_of(S, s.span, [leg](const Sample& x) { return x.hip_q[leg]; });
             };
             return 0.5 * (hip(2 * pair) + hip(2 * pair + 1));
           });
  };
  m.delta_theta_front = delta_theta(0);
  m.delta_theta_middle = delta_theta(1);
  m.delta_theta_rear = delta_theta(2);
  m.delta_pitch = kDeg * mean_over_strides(strides, [&](const Stride& s) {
                    return range_of(S, s.span, [](const Sample& x) { return x.pitch; });
                  });
  if (window.size() >= 2) {
    const double duration = S[window.last - 1].t - S[window.first].t;
    m.mean_pitch = kDeg * trapezoid(S, window, [](const Sample& x) { return x.pitch; }) / duration;
  }
}

// ---- Ground reaction forces -------------------------------------------------------------------

double fore_aft(const Sample& s, int sphere) {
  return s.contact_force[sphere][0] * std::cos(s.yaw) + s.contact_force[sphere][1] * std::sin(s.yaw);
}

// Per stride and leg, from the simulator's every-step accumulators (core/trajectory.h): the
// impulse over [t_start, t_end) is the difference of the cumulative sums at the two strobes [N*s],
// the peak the largest F_z of the steps in it, carried by the end strobe [N].
GrfPair grf_pair_per_step(const std::vector<Stride>& strides, int pair) {
  std::vector<double> ix, prop, brake, peak, swing;
  for (const Stride& s : strides) {
    const Sample& a = *s.start;
    const Sample& b = *s.end;
    for (int leg = 2 * pair; leg < 2 * pair + 2; ++leg) {
      ix.push_back(b.grf_cum_x[leg] - a.grf_cum_x[leg]);
      prop.push_back(b.grf_cum_prop[leg] - a.grf_cum_prop[leg]);
      brake.push_back(b.grf_cum_brake[leg] - a.grf_cum_brake[leg]);
      peak.push_back(std::isfinite(b.grf_peak_z[leg]) ? b.grf_peak_z[leg] : kNaN);
      swing.push_back(b.grf_cum_swing[leg] - a.grf_cum_swing[leg]);
    }
  }
  return {mean(ix), mean(prop), mean(brake), mean(peak), mean(swing)};
}

GrfPair grf_pair(const Trajectory& tr, const std::vector<Stride>& strides, int pair) {
  if (tr.grf_per_step) return grf_pair_per_step(strides, pair);
  // Measured or synthetic data: the trapezoid rule over the recorded samples.
  std::vector<double> ix, prop, brake, peak, swing;
  for (const Stride& s : strides) {
    for (int leg = 2 * pair; leg < 2 * pair + 2; ++leg) {
      const auto fx = [leg](const Sample& x) { return fore_aft(x, leg); };
      ix.push_back(trapezoid(tr.samples, s.span, fx));
      prop.push_back(trapezoid(tr.samples, s.span, [&](const Sample& x) { return std::max(fx(x), 0.0); }));
      brake.push_back(trapezoid(tr.samples, s.span, [&](const Sample& x) { return std::min(fx(x), 0.0); }));
      peak.push_back(extrema(tr.samples, s.span, [leg](const Sample& x) { return x.contact_force[leg][2]; }).second);
      swing.push_back(trapezoid(tr.samples, s.span, [&](const Sample& x) { return x.valve[leg] == 0 ? fx(x) : 0.0; }));
    }
  }
  return {mean(ix), mean(prop), mean(brake), mean(peak), mean(swing)};
}

// ---- Phase-averaged traces --------------------------------------------------------------------

// Time mean over [a, b] of f linearly interpolated between the samples; NaN if [a, b] is not
// covered by the samples or f is not finite on one of those it uses.
template <class F>
double interval_mean(const std::vector<Sample>& s, double a, double b, F&& f) {
  if (s.size() < 2 || !(b > a) || a < s.front().t - kTimeEps || b > s.back().t + kTimeEps) return kNaN;
  // The segment [s[i], s[i+1]] holding a, up to the one holding b.
  auto it = std::upper_bound(s.begin(), s.end(), a, [](double t, const Sample& x) { return t < x.t; });
  size_t i = it == s.begin() ? 0 : static_cast<size_t>(it - s.begin()) - 1;
  double sum = 0;
  for (; i + 1 < s.size() && s[i].t < b; ++i) {
    const double t0 = s[i].t, t1 = s[i + 1].t;
    const double c0 = std::max(a, t0), c1 = std::min(b, t1);
    if (!(c1 > c0)) continue;
    const double v0 = f(s[i]), v1 = f(s[i + 1]);
    const auto at = [&](double t) { return v0 + (v1 - v0) * (t - t0) / (t1 - t0); };
    sum += 0.5 * (at(c0) + at(c1)) * (c1 - c0);
  }
  return sum / (b - a);
}

// Mean of f over the stride's phase interval [p0, p1) (in strides, 0 <= p0 < 1, p1 - p0 <= 1),
// wrapped into the same stride past its end (a period-1 gait repeats there).
template <class F>
double phase_mean(const std::vector<Sample>& s, const Stride& st, double p0, double p1, F&& f) {
  const double t0 = st.start->t, T = st.duration();
  if (p1 <= 1.0 + kTimeEps) return interval_mean(s, t0 + p0 * T, t0 + std::min(p1, 1.0) * T, f);
  const double w0 = 1.0 - p0, w1 = p1 - 1.0;
  return (w0 * interval_mean(s, t0 + p0 * T, t0 + T, f) + w1 * interval_mean(s, t0, t0 + w1 * T, f)) / (w0 + w1);
}

std::vector<std::vector<double>> compute_traces(const Trajectory& tr, const std::vector<Stride>& strides, int n) {
  const auto& S = tr.samples;
  std::vector<std::vector<double>> out;
  const auto bins = [&](auto&& per_bin) {
    std::vector<double> v(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) {
      v[static_cast<size_t>(k)] = mean_over_strides(strides, [&](const Stride& st) { return per_bin(st, k); });
    }
    out.push_back(std::move(v));
  };
  const double w = 1.0 / n;
  const auto simple = [&](auto&& f) {
    bins([&](const Stride& st, int k) { return phase_mean(S, st, k * w, (k + 1) * w, f); });
  };
  simple([](const Sample& x) { return kDeg * x.pitch; });
  simple([](const Sample& x) { return x.pos[2]; });
  for (int pair = 0; pair < 3; ++pair) {
    bins([&](const Stride& st, int k) {
      double sum = 0;
      for (int leg = 2 * pair; leg < 2 * pair + 2; ++leg) {
        const double shift = leg_tripod(leg) == 0 ? 0.0 : 0.5;  // tripod B opens T/2 later
        const double p0 = std::fmod(k * w + shift, 1.0);
        sum += phase_mean(S, st, p0, p0 + w, [leg](const Sample& x) { return kDeg * x.hip_q[leg]; });
      }
      return 0.5 * sum;
    });
  }
  for (int pair = 0; pair < 3; ++pair) {
    simple([pair](const Sample& x) { return x.contact_force[2 * pair][2] + x.contact_force[2 * pair + 1][2]; });
  }
  return out;
}

// ---- Body and foot contact --------------------------------------------------------------------

void fill_contacts(const Trajectory& tr, const std::vector<Stride>& strides, Span window, Metrics& m) {
  if (window.size() == 0) return;
  double rear = 0, feet = 0;
  for (size_t i = window.first; i < window.last; ++i) {
    const Sample& s = tr.samples[i];
    rear += (s.penetration[kRearCorners[0]] > 0 || s.penetration[kRearCorners[1]] > 0) ? 1 : 0;
    for (int leg = 0; leg < kLegs; ++leg) feet += s.penetration[leg] > 0 ? 1 : 0;
  }
  const double n = static_cast<double>(window.size());
  m.rear_body_contact_fraction = rear / n;
  m.mean_feet_in_contact = feet / n;
  // The nose-dive impulse over the analysis window [first stride start, last stride end): from the
  // simulator's every-step sum at the two strobes, so the verdict does not depend on record_rate;
  // measured or synthetic data integrate their samples.
  if (tr.grf_per_step && !strides.empty()) {
    m.front_body_contact_impulse = strides.back().end->front_corner_cum_z - strides.front().start->front_corner_cum_z;
  } else {
    m.front_body_contact_impulse = trapezoid(tr.samples, window, [](const Sample& s) {
      return std::abs(s.contact_force[kFrontCorners[0]][2]) + std::abs(s.contact_force[kFrontCorners[1]][2]);
    });
  }
}

// ---- Status -----------------------------------------------------------------------------------

void classify(const Trajectory& tr, const MetricsOptions& opt, Metrics& m) {
  const auto fail = [&m](const std::string& status, const std::string& why) {
    m.status = status;
    m.failure_reason = why;
  };
  m.status = "ok";
  m.failure_reason.clear();
  const double window = m.analysis_end - m.analysis_start;
  const double nose_limit = opt.nose_impulse_frac * tr.body_weight * window;
  if (tr.status != "ok") {
    fail(tr.status, "the run ended early at t = " + num(tr.end_time) + " s: " + tr.status);
  } else if (m.strides < 2) {
    fail("too_short", std::to_string(m.strides) + " complete stride(s) start after the " + num(opt.transient) +
                          " s transient (" + std::to_string(tr.strobe.size()) + " strobe samples, " +
                          std::to_string(tr.samples.size()) + " samples); at least 2 are needed");
  } else if (!std::isfinite(m.speed) || !std::isfinite(m.period1_residual)) {
    fail("nonfinite", "non-finite recorded state in the analysis window (speed " + num(m.speed) +
                          " m/s, period1_residual " + num(m.period1_residual) + ")");
  } else if (m.front_body_contact_impulse > nose_limit) {
    fail("nose_dive", "front body-corner normal impulse " + num(m.front_body_contact_impulse) + " N*s over " +
                          num(window) + " s exceeds " + num(opt.nose_impulse_frac) + " x weight " +
                          num(tr.body_weight) + " N x window time = " + num(nose_limit) + " N*s");
  } else if (const std::string f = speed_failure(m.speed, opt); f == "backward") {
    fail(f, "speed " + num(m.speed) + " m/s: the body runs backward along its own heading (at or past -" +
                num(opt.stall_speed) + " m/s, the stall speed)");
  } else if (f == "stall") {
    fail(f, "speed " + num(m.speed) + " m/s is below the stall speed " + num(opt.stall_speed) + " m/s");
  }
}

nlohmann::ordered_json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
}

// ---- Step response ----------------------------------------------------------------------------

struct Peak {
  double t, q;
};

int sign_of(double v) { return (v > 0) - (v < 0); }

// Vertex of the parabola through samples i-1, i, i+1 (nonuniform t); the sample itself if degenerate.
Peak refine_peak(const std::vector<double>& t, const std::vector<double>& q, size_t i) {
  const double h1 = t[i - 1] - t[i], h2 = t[i + 1] - t[i];
  const double d1 = q[i - 1] - q[i], d2 = q[i + 1] - q[i];
  const double det = h1 * h2 * (h1 - h2);
  const double a = (d1 * h2 - d2 * h1) / det;
  const double b = (d2 * h1 * h1 - d1 * h2 * h2) / det;
  const double tau = -b / (2 * a);
  if (!std::isfinite(tau) || tau < h1 || tau > h2) return {t[i], q[i]};
  return {t[i] + tau, q[i] + (a * tau + b) * tau};
}

// Half-period peaks after the release: the largest |q| of each lobe between zero crossings, while it
// is a true interior extremum and at least kStepPeakFloor * |q0|.
std::vector<Peak> half_period_peaks(const std::vector<double>& t, const std::vector<double>& q) {
  const size_t n = q.size();
  const double floor = kStepPeakFloor * std::abs(q[0]);
  std::vector<Peak> peaks;
  int sign = sign_of(q[0]);
  size_t i = 1;
  while (true) {
    while (i < n && sign_of(q[i]) != -sign) ++i;
    if (i >= n) break;
    sign = -sign;
    const size_t lobe_start = i;
    size_t best = i;
    for (; i < n && sign_of(q[i]) == sign; ++i) {
      if (std::abs(q[i]) > std::abs(q[best])) best = i;
    }
    if (best == lobe_start || best + 1 >= i) break;
    const Peak p = refine_peak(t, q, best);
    if (std::abs(p.q) < floor) break;
    peaks.push_back(p);
  }
  return peaks;
}

// Last time from t[0] with |q| > 5 % |q0|, interpolated to the band; NaN if still outside at the end.
double settling_time(const std::vector<double>& t, const std::vector<double>& q) {
  const double band = kSettlingBand * std::abs(q[0]);
  size_t k = q.size() - 1;
  while (k > 0 && std::abs(q[k]) <= band) --k;
  if (k + 1 >= q.size()) return kNaN;
  const double a = std::abs(q[k]), b = std::abs(q[k + 1]);
  return t[k] + (a - band) / (a - b) * (t[k + 1] - t[k]) - t[0];
}

}  // namespace

std::string speed_failure(double speed, const MetricsOptions& opt) {
  if (speed <= -opt.stall_speed) return "backward";
  if (std::abs(speed) < opt.stall_speed) return "stall";
  return "";
}

double accumulated_heading(const Sample& from, const Sample& to) {
  return std::atan2(to.heading_cum_sin - from.heading_cum_sin, to.heading_cum_cos - from.heading_cum_cos);
}

double heading_speed(const Vec3& from, const Vec3& to, double duration, double heading) {
  if (!(duration > 0)) return kNaN;
  return ((to[0] - from[0]) * std::cos(heading) + (to[1] - from[1]) * std::sin(heading)) / duration;
}

Metrics compute_metrics(const Trajectory& tr, const MetricsOptions& opt) {
  Metrics m;
  const auto strides = analysed_strides(tr, opt);
  m.strides = static_cast<int>(strides.size());
  if (!strides.empty()) {
    m.analysis_start = strides.front().start->t;
    m.analysis_end = strides.back().end->t;
    const Span window = sample_span(tr.samples, m.analysis_start, m.analysis_end);
    fill_speed(tr, strides, m);
    m.period1_residual = period1_residual(tr, strides, &m.period1_worst);
    m.period1 = m.period1_residual <= opt.period1_tol;
    fill_kinematics(tr, strides, window, m);
    for (int p = 0; p < 3; ++p) m.grf[p] = grf_pair(tr, strides, p);
    fill_contacts(tr, strides, window, m);
    if (opt.phase_bins > 0) m.traces = compute_traces(tr, strides, opt.phase_bins);
  }
  classify(tr, opt, m);
  return m;
}

nlohmann::ordered_json metrics_to_json(const Metrics& m) {
  nlohmann::ordered_json j, units;
  const auto put = [&](const std::string& key, double v, const char* unit) {
    j[key] = number_or_null(v);
    units[key] = unit;
  };
  j["status"] = m.status;
  j["failure_reason"] = m.failure_reason;
  j["strides"] = m.strides;
  units["strides"] = "-";
  put("analysis_start", m.analysis_start, "s");
  put("analysis_end", m.analysis_end, "s");
  put("speed", m.speed, "m/s");
  put("speed_min", m.speed_min, "m/s");
  put("speed_max", m.speed_max, "m/s");
  put("speed_cv", m.speed_cv, "-");
  put("speed_forward", m.speed_forward, "m/s");
  put("yaw_rate", m.yaw_rate, "deg/s");
  j["period1"] = m.period1;
  put("period1_residual", m.period1_residual, "-");
  j["period1_worst"] = m.period1_worst;
  put("delta_com_z", m.delta_com_z, "m");
  put("delta_theta_front", m.delta_theta_front, "deg");
  put("delta_theta_middle", m.delta_theta_middle, "deg");
  put("delta_theta_rear", m.delta_theta_rear, "deg");
  put("delta_pitch", m.delta_pitch, "deg");
  put("mean_pitch", m.mean_pitch, "deg");
  for (int p = 0; p < 3; ++p) {
    const std::string k = std::string("grf_") + kPairNames[p] + "_";
    put(k + "impulse_x", m.grf[p].impulse_x, "N*s");
    put(k + "propulsive_impulse", m.grf[p].propulsive_impulse, "N*s");
    put(k + "braking_impulse", m.grf[p].braking_impulse, "N*s");
    put(k + "peak_z", m.grf[p].peak_z, "N");
    put(k + "swing_impulse_x", m.grf[p].swing_impulse_x, "N*s");
  }
  put("rear_body_contact_fraction", m.rear_body_contact_fraction, "-");
  put("front_body_contact_impulse", m.front_body_contact_impulse, "N*s");
  put("mean_feet_in_contact", m.mean_feet_in_contact, "-");
  for (size_t t = 0; t < m.traces.size() && t < std::size(kTraces); ++t) {
    for (size_t k = 0; k < m.traces[t].size(); ++k)
      put(std::string("trace_") + kTraces[t].name + "_" + std::to_string(k), m.traces[t][k], kTraces[t].unit);
  }
  j["units"] = units;
  return j;
}

std::string metric_unit(const std::string& name) {
  static const std::map<std::string, std::string> units = [] {
    std::map<std::string, std::string> u;
    const nlohmann::ordered_json j = metrics_to_json(Metrics{});
    for (const auto& [key, value] : j.items())
      if (value.is_boolean()) u[key] = "-";
    for (const auto& [key, unit] : j["units"].items()) u[key] = unit.get<std::string>();
    for (const auto& [key, unit] : kRunSummaryUnits) u[key] = unit;
    return u;
  }();
  const auto it = units.find(name);
  if (it != units.end()) return it->second;
  int trace = 0, bin = 0;
  if (parse_trace_metric(name, &trace, &bin) && bin >= 0) return kTraces[trace].unit;
  return "";
}

bool parse_trace_metric(const std::string& name, int* trace, int* bin) {
  const std::string prefix = "trace_";
  if (name.compare(0, prefix.size(), prefix) != 0) return false;
  for (size_t t = 0; t < std::size(kTraces); ++t) {
    const std::string base = prefix + kTraces[t].name;
    if (name.compare(0, base.size(), base) != 0) continue;
    const std::string rest = name.substr(base.size());
    *trace = static_cast<int>(t);
    if (rest.empty()) {
      *bin = -1;
      return true;
    }
    // "_<k>": decimal digits, no leading zero, k < kMaxPhaseBins
    if (rest.size() < 2 || rest.size() > 3 || rest[0] != '_' || (rest.size() == 3 && rest[1] == '0')) continue;
    int k = 0;
    bool digits = true;
    for (size_t i = 1; i < rest.size(); ++i) {
      digits = digits && rest[i] >= '0' && rest[i] <= '9';
      k = 10 * k + (rest[i] - '0');
    }
    if (!digits || k >= kMaxPhaseBins) continue;
    *bin = k;
    return true;
  }
  return false;
}

StepResponse analyze_step_response(const std::vector<double>& t, const std::vector<double>& q) {
  if (t.size() != q.size()) {
    throw std::invalid_argument("analyze_step_response: t has " + std::to_string(t.size()) + " samples, q has " +
                                std::to_string(q.size()));
  }
  if (std::adjacent_find(t.begin(), t.end(), std::greater_equal<double>()) != t.end()) {
    throw std::invalid_argument("analyze_step_response: t must be strictly increasing");
  }
  StepResponse r;
  if (q.empty()) return r;
  r.initial = q[0];
  if (q.size() < 3 || !std::isfinite(q[0]) || q[0] == 0) return r;
  const auto peaks = half_period_peaks(t, q);
  r.peaks = static_cast<int>(peaks.size());
  if (!peaks.empty()) {
    r.t_max_overshoot = peaks.front().t - t[0];
    r.overshoot_ratio = std::abs(peaks.front().q / q[0]);
  }
  if (peaks.size() >= 2) {
    // mean of ln|p_i / p_i+1| over successive half periods (it telescopes), times 2 per full period
    const double half = std::log(std::abs(peaks.front().q / peaks.back().q)) / static_cast<double>(peaks.size() - 1);
    r.log_decrement = 2 * half;
  }
  r.settling_time = settling_time(t, q);
  return r;
}

nlohmann::ordered_json step_response_to_json(const StepResponse& r) {
  nlohmann::ordered_json j;
  j["t_max_overshoot"] = number_or_null(r.t_max_overshoot);
  j["overshoot_ratio"] = number_or_null(r.overshoot_ratio);
  j["log_decrement"] = number_or_null(r.log_decrement);
  j["settling_time"] = number_or_null(r.settling_time);
  j["initial"] = number_or_null(r.initial);
  j["peaks"] = r.peaks;
  j["units"] = {{"t_max_overshoot", "s"}, {"overshoot_ratio", "-"}, {"log_decrement", "-"},
                {"settling_time", "s"},   {"initial", "unit of q"}, {"peaks", "-"}};
  return j;
}

const std::vector<std::string>& summary_metric_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    const nlohmann::ordered_json j = metrics_to_json(Metrics{});
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key() != "units") out.push_back(it.key());
    for (const auto& [k, unit] : kRunSummaryUnits) out.push_back(k);
    for (const char* k : {"floquet_max", "floquet_multipliers", "floquet_fixed_point_residual", "disturbance_trials",
                          "disturbance_survived", "disturbance_recovery_strides"})
      if (std::find(out.begin(), out.end(), k) == out.end()) out.push_back(k);
    return out;
  }();
  return names;
}

void check_metric_name(const std::string& name, const std::string& file, const std::string& key) {
  const auto& names = summary_metric_names();
  if (std::find(names.begin(), names.end(), name) != names.end()) return;
  int trace = 0, bin = 0;
  if (parse_trace_metric(name, &trace, &bin) && bin >= 0) return;
  // The three nearest by the bounded edit distance of core/scenario_io.h.
  std::vector<std::pair<std::size_t, std::string>> scored;
  for (const std::string& b : names) scored.emplace_back(edit_distance(name, b), b);
  std::stable_sort(scored.begin(), scored.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::string near;
  for (std::size_t i = 0; i < std::min<std::size_t>(3, scored.size()); ++i) near += " " + scored[i].second;
  throw InputError(file, key,
                   "got \"" + excerpt_text(name) + "\", expected the name of a run-summary metric; nearest:" + near);
}

}  // namespace sprawl
