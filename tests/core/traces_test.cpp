// Phase-averaged traces of core/metrics.h ("Phase-averaged traces") on a synthetic periodic run
// whose bin means are known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "core/error.h"
#include "core/metrics.h"

namespace sprawl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;
constexpr double kT = 0.12;  // stride period [s]

struct Signal {
  double pitch0 = 0.1, pitch_amp = 0.02;  // [rad]
  double z0 = 0.03, z_amp = 0.002;        // [m]
  double hip_amp = 0.3;                   // [rad], each leg sin(2 pi phi) at its own tripod's phase
  double fz_a = 2.0, fz_b = 1.0;          // [N]: tripod-A foot fz_a sin^2(pi phi), tripod-B fz_b cos^2(pi phi)
};

// Samples every 1/rate s over 1.2 s (10 strides), a strobe sample at every k T.
Trajectory synth(const Signal& c, double rate) {
  Trajectory tr;
  tr.stride_period = kT;
  tr.body_weight = 3.0;
  const auto at = [&](double t) {
    Sample s;
    s.t = t;
    const double phi = t / kT, w = 2 * kPi * phi;
    s.pos = {0.5 * t, 0, c.z0 + c.z_amp * std::cos(w)};
    s.pitch = c.pitch0 + c.pitch_amp * std::sin(w);
    for (int leg = 0; leg < kLegs; ++leg) {
      const double own = phi - (leg_tripod(leg) == 0 ? 0.0 : 0.5);
      s.hip_q[leg] = c.hip_amp * std::sin(2 * kPi * own);
      s.contact_force[leg][2] =
          leg_tripod(leg) == 0 ? c.fz_a * std::pow(std::sin(kPi * phi), 2) : c.fz_b * std::pow(std::cos(kPi * phi), 2);
    }
    return s;
  };
  const int n = static_cast<int>(std::lround(1.2 * rate));
  for (int i = 0; i <= n; ++i) tr.samples.push_back(at(i / rate));
  for (int k = 0; k <= 10; ++k) tr.strobe.push_back(at(k * kT));
  tr.end_time = 1.2;
  return tr;
}

// Mean over the phase interval [a, b] (in strides) of sin(2 pi phi) and of sin^2(pi phi).
double mean_sin(double a, double b) { return -(std::cos(2 * kPi * b) - std::cos(2 * kPi * a)) / (2 * kPi * (b - a)); }
double mean_cos(double a, double b) { return (std::sin(2 * kPi * b) - std::sin(2 * kPi * a)) / (2 * kPi * (b - a)); }
double mean_sin2(double a, double b) { return 0.5 - 0.5 * mean_cos(a, b); }

MetricsOptions options(int bins) {
  MetricsOptions o;
  o.transient = 0.3;
  o.analysis_strides = 5;
  o.phase_bins = bins;
  return o;
}

TEST(Traces, BinsOfAPeriodicSignalAreItsClosedFormBinMeans) {
  const Signal c;
  const int n = 8;
  const Metrics m = compute_metrics(synth(c, 1000.0), options(n));
  ASSERT_EQ(m.traces.size(), std::size(kTraces));
  for (int k = 0; k < n; ++k) {
    const double a = static_cast<double>(k) / n, b = static_cast<double>(k + 1) / n;
    const auto bin = [&](int t) { return m.traces[static_cast<size_t>(t)][static_cast<size_t>(k)]; };
    // Linear interpolation of 1 kHz samples: error ~ (2 pi / 120)^2 / 12 of the amplitude.
    EXPECT_NEAR(bin(0), kDeg * (c.pitch0 + c.pitch_amp * mean_sin(a, b)), 1e-3 * kDeg * c.pitch_amp) << k;
    EXPECT_NEAR(bin(1), c.z0 + c.z_amp * mean_cos(a, b), 1e-3 * c.z_amp) << k;
    // Each leg at its own tripod's phase: the pair's trace is the leg's swing, not its cancellation.
    for (int pair = 0; pair < 3; ++pair)
      EXPECT_NEAR(bin(2 + pair), kDeg * c.hip_amp * mean_sin(a, b), 1e-3 * kDeg * c.hip_amp) << k;
    for (int pair = 0; pair < 3; ++pair)
      EXPECT_NEAR(bin(5 + pair), c.fz_a * mean_sin2(a, b) + c.fz_b * (1 - mean_sin2(a, b)), 1e-3 * c.fz_a) << k;
  }
  // Bins need not hold a sample: 50 bins of 2.4 ms at a 250 Hz record rate still match.
  const Metrics coarse = compute_metrics(synth(c, 250.0), options(50));
  EXPECT_NEAR(coarse.traces[0][10], kDeg * (c.pitch0 + c.pitch_amp * mean_sin(0.2, 0.22)), 0.01 * kDeg * c.pitch_amp);
}

TEST(Traces, OffByDefaultAndTheSummaryKeysAreUnchanged) {
  const Trajectory tr = synth(Signal{}, 1000.0);
  const nlohmann::ordered_json off = metrics_to_json(compute_metrics(tr, options(0)));
  std::set<std::string> keys_off, keys_default;
  for (const auto& [k, v] : off.items()) keys_off.insert(k);
  const nlohmann::ordered_json defaults = metrics_to_json(Metrics{});
  for (const auto& [k, v] : defaults.items()) keys_default.insert(k);
  EXPECT_EQ(keys_off, keys_default);
  EXPECT_EQ(off["units"].size(), defaults["units"].size());

  const nlohmann::ordered_json on = metrics_to_json(compute_metrics(tr, options(6)));
  EXPECT_EQ(on.size(), off.size() + 6 * std::size(kTraces));
  EXPECT_TRUE(on["trace_fz_rear_5"].is_number());
  EXPECT_FALSE(on.contains("trace_fz_rear_6"));
  EXPECT_EQ(on["units"]["trace_com_z_0"], "m");
  EXPECT_EQ(metric_unit("trace_hip_middle_49"), "deg");
  EXPECT_EQ(metric_unit("trace_hip_middle_50"), "");
}

TEST(Traces, TraceNamesAreCheckedLikeMetricNames) {
  int t = -2, b = -2;
  EXPECT_TRUE(parse_trace_metric("trace_pitch", &t, &b));
  EXPECT_EQ(b, -1);
  EXPECT_TRUE(parse_trace_metric("trace_fz_front_12", &t, &b));
  EXPECT_EQ(std::string(kTraces[t].name), "fz_front");
  EXPECT_EQ(b, 12);
  for (const char* bad : {"trace_pitch_", "trace_pitch_03", "trace_pitch_50", "trace_pitchx", "trace_yaw_1", "pitch_1"})
    EXPECT_FALSE(parse_trace_metric(bad, &t, &b)) << bad;
  EXPECT_NO_THROW(check_metric_name("trace_com_z_3", "f.json", "observables"));
  EXPECT_THROW(check_metric_name("trace_com_z_x", "f.json", "observables"), InputError);
  EXPECT_THROW(check_metric_name("trace_com_z", "f.json", "observables"), InputError);  // a bin is needed
}

// fz is from the recorded samples: a 2 ms touchdown spike is resolved at 1 kHz and blurred at
// 400 Hz (its samples straddle the peak). The pinned record-rate dependence.
TEST(Traces, GroundForceBinsDependOnTheRecordRate) {
  const auto with_spike = [](double rate) {
    Trajectory tr = synth(Signal{}, rate);
    for (Sample& s : tr.samples) {
      const double tau = std::fmod(s.t + 1e-12, kT) - 0.030;  // spike centred 30 ms into each stride
      s.contact_force[0][2] += std::max(0.0, 10.0 * (1 - std::abs(tau) / 0.002));  // 10 N, 4 ms base
    }
    return compute_metrics(tr, options(4)).traces[5][0];  // fz_front, bin 0 = [0, T / 4 = 30 ms)
  };
  const Signal c;
  const double base = c.fz_a * mean_sin2(0, 0.25) + c.fz_b * (1 - mean_sin2(0, 0.25));
  const double spike_half = 0.5 * 10.0 * 0.002 / 0.03;  // half the 20 mN*s spike falls in bin 0 [N]
  EXPECT_NEAR(with_spike(1000.0) - base, spike_half, 0.02 * spike_half);
  EXPECT_GT(std::abs(with_spike(400.0) - base - spike_half), 0.1 * spike_half);
}

}  // namespace
}  // namespace sprawl
