// Tests of core/metrics.h on synthetic trajectories whose metrics are known in closed form.
#include "core/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <set>

namespace sprawl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;

// A synthetic run: every quantity is a closed-form function of time, periodic in the stride unless
// a field below breaks that. Stride k covers samples [k N, (k+1) N]; tripod A's valve is open in the
// first half, tripod B's in the second. Each leg follows its own valve phase phi in [0, 1).
struct Synth {
  int per_stride = 130;                                 // N, samples per stride
  double dt = 1e-3;                                     // sample interval [s] (1 kHz), so T = 0.13 s
  double duration = 3.0;                                // [s]
  double speed = 0.5;                                   // mean path speed [m/s]
  double speed_wobble = 0.05;                           // in-stride speed oscillation [m/s] (straight runs)
  double odd_speed_factor = 1;                          // odd strides' speed factor (period-2)
  double z0 = 0.03, z_amp = 0.001;                      // [m]
  double odd_z_factor = 1;                              // odd strides' z amplitude factor (period-2)
  double roll_amp = 0.005;                              // [rad]
  double pitch0 = 0.15, pitch_amp = 0.01;               // [rad]
  std::array<double, 3> hip_amp{0.35, 0.27, 0.14};      // half the hip swing of each pair [rad]
  double yaw0 = 0, yaw_rate = 0;                        // [rad], [rad/s]; a yawing run is a circle at `speed`
  double drift_z = 0, drift_roll = 0, drift_pitch = 0;  // added per stride [m, rad, rad]
  // Fore-aft foot force per pair: c2 sin^2(2 pi phi) + c3 sin^3(2 pi phi) [N]; zero at valve switches.
  std::array<double, 3> c2{-0.8, 0.0, 1.2};
  std::array<double, 3> c3{0.4, 0.5, 0.6};
  std::array<double, 3> fz_peak{1.0, 1.5, 2.0};  // vertical foot force fz_peak sin^2(pi phi) [N]
  double lateral_force = 0.3;                    // on every foot, across the heading [N]
  double nose_force = 0;                         // vertical force on each front body corner [N]
  double body_weight = 3.0;                      // [N]
  std::string status = "ok";
  double T() const { return per_stride * dt; }
};

double stride_speed(const Synth& c, int k) { return c.speed * (k % 2 == 1 ? c.odd_speed_factor : 1.0); }

void set_body(const Synth& c, int i, Sample& s) {
  const int N = c.per_stride, k = i / N;
  const double T = c.T(), w = 2 * kPi / T, tau = (i % N) * c.dt, t = i * c.dt;
  double path = 0;
  for (int j = 0; j < k; ++j) path += stride_speed(c, j) * T;
  path += stride_speed(c, k) * tau + c.speed_wobble / w * std::sin(w * tau);
  const double path_rate = stride_speed(c, k) + c.speed_wobble * std::cos(w * tau);
  const double yaw = c.yaw0 + c.yaw_rate * t;
  if (c.yaw_rate == 0) {
    s.pos = {path * std::cos(c.yaw0), path * std::sin(c.yaw0), 0};
  } else {
    const double R = c.speed / c.yaw_rate;
    s.pos = {R * (std::sin(yaw) - std::sin(c.yaw0)), R * (std::cos(c.yaw0) - std::cos(yaw)), 0};
  }
  const double za = c.z_amp * (k % 2 == 1 ? c.odd_z_factor : 1.0);
  s.pos[2] = c.z0 + za * std::sin(w * tau) + c.drift_z * t / T;
  s.vel = {path_rate * std::cos(yaw), path_rate * std::sin(yaw), za * w * std::cos(w * tau) + c.drift_z / T};
  s.roll = c.roll_amp * std::sin(w * tau) + c.drift_roll * t / T;
  s.pitch = c.pitch0 + c.pitch_amp * std::sin(w * tau) + c.drift_pitch * t / T;
  s.yaw = std::remainder(yaw, 2 * kPi);
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-s.pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(s.roll, Eigen::Vector3d::UnitX());
  s.quat = {q.w(), q.x(), q.y(), q.z()};
  const Eigen::Vector3d w_body(c.roll_amp * w * std::cos(w * tau), -c.pitch_amp * w * std::cos(w * tau), c.yaw_rate);
  const Eigen::Vector3d w_world = q * w_body;
  s.omega = {w_world[0], w_world[1], w_world[2]};
}

void set_legs(const Synth& c, int i, Sample& s) {
  const int N = c.per_stride;
  const double w = 2 * kPi / c.T();
  for (int leg = 0; leg < kLegs; ++leg) {
    const int step = (i % N + (leg_tripod(leg) == 1 ? N / 2 : 0)) % N;
    const double phi = static_cast<double>(step) / N, sn = std::sin(2 * kPi * phi), cs = std::cos(2 * kPi * phi);
    const int p = leg_pair(leg);
    s.valve[leg] = step < N / 2 ? 1 : 0;
    s.hip_q[leg] = 0.1 + c.hip_amp[p] * sn;
    s.hip_qd[leg] = c.hip_amp[p] * w * cs;
    s.piston_x[leg] = 0.01 * (1 - cs);
    s.piston_xd[leg] = 0.01 * w * sn;
    s.pressure[leg] = 1.5e5 * (1 + std::tanh(6 * sn));
    s.penetration[leg] = s.valve[leg] ? 1e-3 : 0;
    const double fx = c.c2[p] * sn * sn + c.c3[p] * sn * sn * sn;
    const double fz = c.fz_peak[p] * std::pow(std::sin(kPi * phi), 2);
    s.contact_force[leg] = {fx * std::cos(s.yaw) - c.lateral_force * std::sin(s.yaw),
                            fx * std::sin(s.yaw) + c.lateral_force * std::cos(s.yaw), fz};
  }
}

void set_body_contacts(const Synth& c, int i, Sample& s) {
  for (int corner : {6, 7}) {
    s.contact_force[corner] = {0, 0, c.nose_force};
    s.penetration[corner] = c.nose_force > 0 ? 1e-4 : 0;
  }
  s.penetration[8] = (i % c.per_stride) < 13 ? 1e-4 : 0;  // rear-left corner touches 13 of 130 samples
}

Trajectory make_trajectory(const Synth& c) {
  Trajectory tr;
  tr.dt = 1e-4;
  tr.stride_period = c.T();
  tr.body_weight = c.body_weight;
  tr.status = c.status;
  const int n = static_cast<int>(std::lround(c.duration / c.dt));
  for (int i = 0; i <= n; ++i) {
    Sample s;
    s.t = i * c.dt;
    set_body(c, i, s);
    set_legs(c, i, s);
    set_body_contacts(c, i, s);
    tr.samples.push_back(s);
    if (i % c.per_stride == 0) tr.strobe.push_back(s);
  }
  tr.end_time = tr.samples.back().t;
  tr.steps = 10L * n;
  return tr;
}

// Largest shortfall of the sampled range of a sinusoid of amplitude a whose peaks fall half a sample
// off the grid (N samples per period).
double sampled_range_tol(double a, int N) { return 2 * a * (1 - std::cos(kPi / N)) + 1e-12; }

Metrics run(const Synth& c, const MetricsOptions& opt = {}) { return compute_metrics(make_trajectory(c), opt); }

// ---- Analysis window --------------------------------------------------------------------------

TEST(Metrics, WindowIsTheLastCompleteStridesAfterTheTransient) {
  const Synth c;
  const Metrics m = run(c);
  EXPECT_EQ(m.status, "ok") << m.failure_reason;
  EXPECT_TRUE(m.failure_reason.empty());
  EXPECT_EQ(m.strides, 10);  // strobe k = 0..23; strides 8..22 start after 1 s; the last 10 are 13..22
  EXPECT_NEAR(m.analysis_start, 13 * c.T(), 1e-12);
  EXPECT_NEAR(m.analysis_end, 23 * c.T(), 1e-12);

  MetricsOptions opt;
  opt.analysis_strides = 4;
  const Metrics m4 = run(c, opt);
  EXPECT_EQ(m4.strides, 4);
  EXPECT_NEAR(m4.analysis_start, 19 * c.T(), 1e-12);
}

TEST(Metrics, StrideWithoutClosingStrobeIsNotAnalysed) {
  Synth c;
  c.duration = 2.95;  // last strobe at 22 T = 2.86 s; the stride starting there never closes
  MetricsOptions opt;
  opt.analysis_strides = 100;
  const Metrics m = run(c, opt);
  EXPECT_EQ(m.strides, 14);  // strides 8..21
  EXPECT_NEAR(m.analysis_start, 8 * c.T(), 1e-12);
  EXPECT_NEAR(m.analysis_end, 22 * c.T(), 1e-12);
}

// ---- Period-1 and speed -----------------------------------------------------------------------

TEST(Metrics, ExactPeriodOneSynthetic) {
  const Synth c;
  const Metrics m = run(c);
  EXPECT_TRUE(m.period1);
  EXPECT_LT(m.period1_residual, 1e-9);
  EXPECT_NEAR(m.speed, 0.5, 0.5e-9);
  EXPECT_NEAR(m.speed_min, m.speed_max, 1e-12);
  EXPECT_NEAR(m.speed_cv, 0.0, 1e-9);
  EXPECT_NEAR(m.speed_forward, 0.5, 0.5e-9);
  EXPECT_NEAR(m.yaw_rate, 0.0, 1e-12);
}

TEST(Metrics, Table2KinematicsAsConstructed) {
  const Synth c;
  const Metrics m = run(c);
  const int N = c.per_stride;
  EXPECT_NEAR(m.delta_com_z, 2 * c.z_amp, sampled_range_tol(c.z_amp, N));
  EXPECT_NEAR(m.delta_theta_front, 2 * c.hip_amp[0] * kDeg, sampled_range_tol(c.hip_amp[0] * kDeg, N));
  EXPECT_NEAR(m.delta_theta_middle, 2 * c.hip_amp[1] * kDeg, sampled_range_tol(c.hip_amp[1] * kDeg, N));
  EXPECT_NEAR(m.delta_theta_rear, 2 * c.hip_amp[2] * kDeg, sampled_range_tol(c.hip_amp[2] * kDeg, N));
  EXPECT_NEAR(m.delta_pitch, 2 * c.pitch_amp * kDeg, sampled_range_tol(c.pitch_amp * kDeg, N));
  EXPECT_NEAR(m.mean_pitch, c.pitch0 * kDeg, 1e-9);
}

TEST(Metrics, PeriodTwoFailsAndShowsTwoSpeeds) {
  Synth c;
  c.odd_speed_factor = 1.1;
  c.odd_z_factor = 1.5;
  const Metrics m = run(c);
  EXPECT_FALSE(m.period1);
  // forward velocity at stride starts differs by 0.05 m/s; its mean range over a stride is 0.125 m/s
  // (0.1 of wobble, plus the 0.05 jump at the end of the slow strides)
  EXPECT_NEAR(m.period1_residual, 0.4, 1e-6);
  EXPECT_NEAR(m.speed_min, 0.50, 1e-9);
  EXPECT_NEAR(m.speed_max, 0.55, 1e-9);
  EXPECT_NEAR(m.speed, 0.525, 1e-9);  // 5 strides of each kind
  EXPECT_NEAR(m.speed_cv, 0.025 / 0.525, 1e-9);
  EXPECT_NEAR(m.delta_com_z, 2.5 * c.z_amp, sampled_range_tol(1.25 * c.z_amp, c.per_stride));
}

TEST(Metrics, PeriodOneToleranceIsRelativeToTheStrideRange) {
  Synth small_drift;
  small_drift.drift_z = 0.01 * 2 * small_drift.z_amp;  // stride-to-stride change 1 % of the z range
  const Metrics a = run(small_drift);
  EXPECT_TRUE(a.period1);
  EXPECT_NEAR(a.period1_residual, 0.01, 1e-3);

  Synth large_drift;
  large_drift.drift_z = 0.20 * 2 * large_drift.z_amp;  // 20 %
  EXPECT_FALSE(run(large_drift).period1);

  // The same absolute change, 0.002 rad per stride: 1 % of a 0.2 rad pitch range passes, 20 % of a
  // 0.01 rad roll range fails.
  Synth pitch_drift;
  pitch_drift.pitch_amp = 0.1;
  pitch_drift.drift_pitch = 0.002;
  const Metrics p = run(pitch_drift);
  EXPECT_TRUE(p.period1);
  EXPECT_NEAR(p.period1_residual, 0.01, 1e-3);

  Synth roll_drift = pitch_drift;
  roll_drift.drift_pitch = 0;
  roll_drift.drift_roll = 0.002;
  const Metrics r = run(roll_drift);
  EXPECT_FALSE(r.period1);
  EXPECT_NEAR(r.period1_residual, 0.2, 0.03);  // the drift itself skews the roll range to 0.009 rad
}

TEST(Metrics, ConstantlyYawingRobotIsPeriodOne) {
  Synth c;
  c.speed_wobble = 0;
  c.yaw0 = 2.0;      // the heading wraps through +-pi inside the window
  c.yaw_rate = 0.5;  // [rad/s]
  const Metrics m = run(c);
  EXPECT_EQ(m.status, "ok") << m.failure_reason;
  EXPECT_TRUE(m.period1) << "residual " << m.period1_residual;
  EXPECT_LT(m.period1_residual, 1e-6);
  // per-stride chord of the circle: 2 R sin(w T / 2) / T, 1.8e-4 short of the path speed
  const double chord_speed = 2 * c.speed / c.yaw_rate * std::sin(c.yaw_rate * c.T() / 2) / c.T();
  EXPECT_NEAR(m.speed, chord_speed, 1e-9);
  EXPECT_NEAR(m.speed, c.speed, 2e-4 * c.speed);
  EXPECT_NEAR(m.speed_min, m.speed_max, 1e-9);
  EXPECT_NEAR(m.yaw_rate, c.yaw_rate * kDeg, 1e-9);

  const Metrics straight = run(Synth{});  // forces are heading-relative: same impulses as straight
  for (int p = 0; p < 3; ++p) {
    EXPECT_NEAR(m.grf[p].impulse_x, straight.grf[p].impulse_x, 1e-9) << "pair " << p;
    EXPECT_NEAR(m.grf[p].swing_impulse_x, straight.grf[p].swing_impulse_x, 1e-9) << "pair " << p;
  }
}

// ---- Ground reaction forces and contacts ------------------------------------------------------

TEST(Metrics, GroundReactionImpulsesMatchClosedForm) {
  const Synth c;
  const Metrics m = run(c);
  const double T = c.T(), half3 = 2 * T / (3 * kPi);  // integral of sin^3 over a positive half period
  for (int p = 0; p < 3; ++p) {
    const double stance = c.c2[p] * T / 4 + c.c3[p] * half3, swing = c.c2[p] * T / 4 - c.c3[p] * half3;
    const double tol = 1e-6 * T;
    SCOPED_TRACE(p);
    EXPECT_NEAR(m.grf[p].impulse_x, stance + swing, tol);
    EXPECT_NEAR(m.grf[p].swing_impulse_x, swing, tol);
    EXPECT_NEAR(m.grf[p].peak_z, c.fz_peak[p], 1e-12);
  }
  EXPECT_NEAR(m.grf[0].impulse_x, -0.4 * T, 1e-6 * T);  // front brakes only
  EXPECT_NEAR(m.grf[0].braking_impulse, -0.4 * T, 1e-6 * T);
  EXPECT_NEAR(m.grf[0].propulsive_impulse, 0.0, 1e-12);
  EXPECT_NEAR(m.grf[1].propulsive_impulse, 0.5 * half3, 1e-6 * T);  // middle does both
  EXPECT_NEAR(m.grf[1].braking_impulse, -0.5 * half3, 1e-6 * T);
  EXPECT_NEAR(m.grf[2].propulsive_impulse, 0.6 * T, 1e-6 * T);  // rear propels only
  EXPECT_NEAR(m.grf[2].braking_impulse, 0.0, 1e-12);
}

TEST(Metrics, ContactFractions) {
  const Metrics m = run(Synth{});
  EXPECT_NEAR(m.mean_feet_in_contact, 3.0, 1e-12);  // one tripod at a time
  // 1301 window samples; the rear corner touches 13 per stride plus the window's last sample
  EXPECT_NEAR(m.rear_body_contact_fraction, 131.0 / 1301.0, 1e-12);
  EXPECT_NEAR(m.front_body_contact_impulse, 0.0, 1e-12);
}

// ---- Failure modes ----------------------------------------------------------------------------

TEST(Metrics, NoseDive) {
  Synth c;
  c.nose_force = 0.02 * c.body_weight;  // each corner: 4x the limit in total
  const Metrics m = run(c);
  EXPECT_EQ(m.status, "nose_dive");
  EXPECT_NE(m.failure_reason.find("N*s"), std::string::npos) << m.failure_reason;
  EXPECT_NEAR(m.front_body_contact_impulse, 2 * c.nose_force * 10 * c.T(), 1e-9);

  c.nose_force = 0.004 * c.body_weight;  // 0.8 % of the weight in total: below the 1 % limit
  EXPECT_EQ(run(c).status, "ok");
}

TEST(Metrics, Stall) {
  Synth c;
  c.speed = 0.02;
  c.speed_wobble = 0.005;
  const Metrics m = run(c);
  EXPECT_EQ(m.status, "stall");
  EXPECT_NE(m.failure_reason.find("0.02 m/s"), std::string::npos) << m.failure_reason;
  c.speed = 0.06;
  EXPECT_EQ(run(c).status, "ok");
}

TEST(Metrics, BackwardRunIsItsOwnFailure) {
  Synth c;
  c.speed = -0.3;  // tail first along the heading (yaw 0: world -x)
  const Metrics m = run(c);
  EXPECT_EQ(m.status, "backward");
  EXPECT_NEAR(m.speed, -0.3, 1e-9);
  EXPECT_NEAR(m.speed_min, m.speed_max, 1e-12);
  EXPECT_NEAR(m.speed_cv, 0.0, 1e-9);  // relative to |mean|, not negative
  EXPECT_NEAR(m.speed_forward, -0.3, 1e-9);
  EXPECT_TRUE(m.period1);  // a backward gait can be period-1: the status, not period1, fails it
  EXPECT_NE(m.failure_reason.find("backward"), std::string::npos) << m.failure_reason;
  c.speed = -0.03;  // slower than the stall speed either way: a stall, not a backward run
  EXPECT_EQ(run(c).status, "stall");
}

TEST(Metrics, SpeedIsAlongTheHeadingNotWorldX) {
  Synth c;
  c.yaw0 = kPi;  // nose along world -x, running nose first
  const Metrics m = run(c);
  EXPECT_EQ(m.status, "ok");
  EXPECT_NEAR(m.speed, 0.5, 1e-9);
  EXPECT_NEAR(m.speed_forward, -0.5, 1e-9);  // world x rate keeps its own meaning
}

TEST(Metrics, HeadingSpeedClosedForms) {
  const Vec3 o{0.0, 0.0, 0.0};
  EXPECT_NEAR(heading_speed(o, {0.0, 0.4, 0.0}, 2.0, 0.0), 0.0, 1e-15);  // sideways: no forward speed
  EXPECT_NEAR(heading_speed(o, {-0.6, 0.0, 0.0}, 2.0, 0.0), -0.3, 1e-15);
  EXPECT_NEAR(heading_speed(o, {-0.6, 0.0, 0.0}, 2.0, kPi), 0.3, 1e-15);
  EXPECT_NEAR(heading_speed(o, {0.3, 0.3, 0.0}, 1.0, kPi / 4), 0.3 * std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(heading_speed(o, {0.3, 0.3, 0.5}, 1.0, kPi / 4), 0.3 * std::sqrt(2.0), 1e-15);  // z ignored
  EXPECT_TRUE(std::isnan(heading_speed(o, {1.0, 0.0, 0.0}, 0.0, 0.0)));                       // no time elapsed
}

// A body that yaws back and forth within each stride while running straight along x: its heading
// at the stride starts is off the travel direction, its mean over the stride is not, so the stride
// speed is the travel speed, not the travel speed x cos(yaw at the strobe).
TEST(Metrics, SpeedUsesTheStridesMeanHeading) {
  Synth c;
  const Trajectory straight = make_trajectory(c);
  Trajectory wobble = straight;
  const double amp = 0.5;  // [rad] yaw amplitude; sin phase: the strobe samples are at yaw = amp
  const auto yaw_at = [&](double t) { return amp * std::cos(2 * kPi * t / c.T()); };
  for (Sample& s : wobble.samples) s.yaw = yaw_at(s.t);
  for (Sample& s : wobble.strobe) s.yaw = yaw_at(s.t);
  const Metrics m0 = compute_metrics(straight, MetricsOptions{});
  const Metrics m = compute_metrics(wobble, MetricsOptions{});
  EXPECT_NEAR(m.speed, m0.speed, 1e-4 * m0.speed);
  EXPECT_GT(std::abs(m0.speed * std::cos(amp) - m.speed), 0.1 * m0.speed);  // what the strobe heading gives
}

TEST(Metrics, FlipIsCopiedAndOutranksTooShort) {
  Synth c;
  c.status = "flip";
  c.duration = 1.6;
  const Metrics m = run(c);
  EXPECT_EQ(m.status, "flip");
  EXPECT_NE(m.failure_reason.find("flip"), std::string::npos);
  EXPECT_EQ(m.strides, 4);  // strides 8..11 still analysed
  c.duration = 0.5;
  EXPECT_EQ(run(c).status, "flip");
}

TEST(Metrics, NonfiniteIsCopiedAndDetected) {
  Synth c;
  c.status = "nonfinite";
  Trajectory tr = make_trajectory(c);
  tr.samples.back().pos[0] = tr.strobe.back().pos[0] = kNaN;
  const Metrics m = compute_metrics(tr, {});
  EXPECT_EQ(m.status, "nonfinite");
  EXPECT_TRUE(std::isnan(m.speed));
  EXPECT_TRUE(metrics_to_json(m)["speed"].is_null());

  Trajectory bad = make_trajectory(Synth{});  // the recorder said "ok", the data say otherwise
  bad.samples[2500].pressure[3] = kNaN;
  const Metrics b = compute_metrics(bad, {});
  EXPECT_EQ(b.status, "nonfinite");
  EXPECT_FALSE(b.period1);
}

TEST(Metrics, TooShort) {
  Synth c;
  c.duration = 1.2;  // one stride (8: 1.04-1.17 s) after the transient
  const Metrics m = run(c);
  EXPECT_EQ(m.status, "too_short");
  EXPECT_EQ(m.strides, 1);
  EXPECT_FALSE(m.failure_reason.empty());

  const Metrics empty = compute_metrics(Trajectory{}, {});
  EXPECT_EQ(empty.status, "too_short");
  EXPECT_EQ(empty.strides, 0);
  EXPECT_TRUE(std::isnan(empty.speed));
  EXPECT_FALSE(empty.period1);

  Trajectory no_strobe = make_trajectory(Synth{});
  no_strobe.strobe.clear();
  EXPECT_EQ(compute_metrics(no_strobe, {}).status, "too_short");
}

// ---- JSON -------------------------------------------------------------------------------------

TEST(MetricsJson, KeysUnitsAndNulls) {
  const std::vector<std::string> expected = {"status",
                                             "failure_reason",
                                             "strides",
                                             "analysis_start",
                                             "analysis_end",
                                             "speed",
                                             "speed_min",
                                             "speed_max",
                                             "speed_cv",
                                             "speed_forward",
                                             "yaw_rate",
                                             "period1",
                                             "period1_residual",
                                             "period1_worst",
                                             "delta_com_z",
                                             "delta_theta_front",
                                             "delta_theta_middle",
                                             "delta_theta_rear",
                                             "delta_pitch",
                                             "mean_pitch",
                                             "grf_front_impulse_x",
                                             "grf_front_propulsive_impulse",
                                             "grf_front_braking_impulse",
                                             "grf_front_peak_z",
                                             "grf_front_swing_impulse_x",
                                             "grf_middle_impulse_x",
                                             "grf_middle_propulsive_impulse",
                                             "grf_middle_braking_impulse",
                                             "grf_middle_peak_z",
                                             "grf_middle_swing_impulse_x",
                                             "grf_rear_impulse_x",
                                             "grf_rear_propulsive_impulse",
                                             "grf_rear_braking_impulse",
                                             "grf_rear_peak_z",
                                             "grf_rear_swing_impulse_x",
                                             "rear_body_contact_fraction",
                                             "front_body_contact_impulse",
                                             "mean_feet_in_contact",
                                             "units"};
  const auto j = metrics_to_json(run(Synth{}));
  std::vector<std::string> keys;
  for (const auto& item : j.items()) keys.push_back(item.key());
  EXPECT_EQ(keys, expected);

  const std::set<std::string> non_numeric = {"status", "failure_reason", "period1", "period1_worst", "units"};
  std::set<std::string> numeric;
  for (const auto& k : expected) {
    if (non_numeric.count(k) == 0) numeric.insert(k);
  }
  std::set<std::string> with_unit;
  for (const auto& item : j["units"].items()) with_unit.insert(item.key());
  EXPECT_EQ(with_unit, numeric);
  for (const auto& k : numeric) EXPECT_TRUE(j[k].is_number()) << k;
  EXPECT_EQ(j["units"]["speed"], "m/s");
  EXPECT_EQ(j["units"]["delta_pitch"], "deg");
  EXPECT_EQ(j["units"]["grf_rear_impulse_x"], "N*s");
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["period1"], true);

  const auto e = metrics_to_json(compute_metrics(Trajectory{}, {}));
  EXPECT_TRUE(e["speed"].is_null());
  EXPECT_TRUE(e["grf_front_peak_z"].is_null());
  EXPECT_EQ(e["strides"], 0);
  EXPECT_EQ(e["status"], "too_short");
  EXPECT_EQ(e.dump().find("NaN"), std::string::npos);
}

// ---- Step response ----------------------------------------------------------------------------

struct Oscillator {
  double zeta, wn = 2 * kPi * 7, q0 = 0.3, dt = 1e-4, duration = 1.5;
  // Exact response of q'' + 2 zeta wn q' + wn^2 q = 0 from q0 at rest.
  double q(double t) const {
    if (zeta < 1) {
      const double wd = wn * std::sqrt(1 - zeta * zeta);
      return q0 * std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
    }
    const double r1 = -wn * (zeta - std::sqrt(zeta * zeta - 1)), r2 = -wn * (zeta + std::sqrt(zeta * zeta - 1));
    return q0 * (r2 * std::exp(r1 * t) - r1 * std::exp(r2 * t)) / (r2 - r1);
  }
  StepResponse analyze() const {
    std::vector<double> t, q;
    for (int i = 0; i * dt <= duration; ++i) {
      t.push_back(0.25 + i * dt);  // the release need not be at t = 0
      q.push_back(this->q(i * dt));
    }
    return analyze_step_response(t, q);
  }
};

TEST(StepResponse, UnderdampedOscillator) {
  const Oscillator o{0.1};
  const StepResponse r = o.analyze();
  const double root = std::sqrt(1 - o.zeta * o.zeta), wd = o.wn * root;
  const double t_peak = kPi / wd;
  EXPECT_NEAR(r.t_max_overshoot, t_peak, 0.005 * t_peak);
  EXPECT_NEAR(r.overshoot_ratio, std::exp(-o.zeta * kPi / root), 0.01 * std::exp(-o.zeta * kPi / root));
  EXPECT_NEAR(r.log_decrement, 2 * kPi * o.zeta / root, 0.01 * 2 * kPi * o.zeta / root);
  EXPECT_DOUBLE_EQ(r.initial, o.q0);
  int expected_peaks = 0;  // peaks n at n pi / wd, |q| = q0 exp(-n zeta pi / root), above the floor
  while (std::exp(-(expected_peaks + 1) * o.zeta * kPi / root) >= kStepPeakFloor) ++expected_peaks;
  EXPECT_EQ(r.peaks, expected_peaks);
  // |q| last touches the 5 % band within half a period before the envelope crosses it
  const double t_envelope = std::log(1 / (0.05 * root)) / (o.zeta * o.wn);
  EXPECT_LE(r.settling_time, t_envelope);
  EXPECT_GE(r.settling_time, t_envelope - kPi / wd);
}

TEST(StepResponse, CoarseSamplingIsRefinedByTheParabola) {
  Oscillator o{0.1};
  o.dt = 3e-3;  // the sample nearest the peak can be 1.5 ms (2 %) off; the parabola vertex is not
  const StepResponse r = o.analyze();
  const double root = std::sqrt(1 - o.zeta * o.zeta), t_peak = kPi / (o.wn * root);
  EXPECT_NEAR(r.t_max_overshoot, t_peak, 0.002 * t_peak);
  EXPECT_NEAR(r.overshoot_ratio, std::exp(-o.zeta * kPi / root), 0.002 * std::exp(-o.zeta * kPi / root));
}

TEST(StepResponse, SignOfReleaseDoesNotMatter) {
  Oscillator o{0.1};
  const StepResponse up = o.analyze();
  o.q0 = -o.q0;
  const StepResponse down = o.analyze();
  EXPECT_NEAR(down.t_max_overshoot, up.t_max_overshoot, 1e-12);
  EXPECT_NEAR(down.overshoot_ratio, up.overshoot_ratio, 1e-12);
  EXPECT_NEAR(down.log_decrement, up.log_decrement, 1e-12);
  EXPECT_EQ(down.peaks, up.peaks);
}

TEST(StepResponse, OverdampedHasNoOvershoot) {
  const StepResponse r = Oscillator{2.0}.analyze();
  EXPECT_TRUE(std::isnan(r.t_max_overshoot));
  EXPECT_TRUE(std::isnan(r.overshoot_ratio));
  EXPECT_TRUE(std::isnan(r.log_decrement));
  EXPECT_EQ(r.peaks, 0);
  EXPECT_GT(r.settling_time, 0.0);
  const auto j = step_response_to_json(r);
  EXPECT_TRUE(j["t_max_overshoot"].is_null());
  EXPECT_TRUE(j["settling_time"].is_number());
  EXPECT_EQ(j["peaks"], 0);
  EXPECT_EQ(j["units"]["t_max_overshoot"], "s");
}

TEST(StepResponse, RejectsMismatchedInput) {
  EXPECT_THROW(analyze_step_response({0, 1, 2}, {1, 0}), std::invalid_argument);
  EXPECT_THROW(analyze_step_response({0, 2, 1}, {1, 0, 0}), std::invalid_argument);
  const StepResponse r = analyze_step_response({}, {});
  EXPECT_TRUE(std::isnan(r.initial));
  EXPECT_EQ(r.peaks, 0);
}

}  // namespace
}  // namespace sprawl
