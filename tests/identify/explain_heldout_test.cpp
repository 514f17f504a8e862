// Explain's held-out rule (identify/explain.h, docs/explain.md "The held-out rule") on analytic
// "simulators" with one candidate, `lift` (magnitude L, no effect at 0), and no uncertain parameter
// (the baseline is the design itself, so a model's held-out z-scores differ from the baseline's only
// where its effect acts): the order of holdout_z, and a gain the paired rule passes and the old
// margin holdout_sd sqrt(2n) did not.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "identify/explain.h"

namespace sprawl::identify {
namespace {

// The condition c and the lift's magnitude (0 unless x.lift.enabled) of a run's sets.
void read_sets(const Sets& sets, double* c, double* lift) {
  bool on = false;
  double l = 0;
  *c = 1.0;
  for (const auto& [path, val] : sets) {
    if (path == "c") *c = val.get<double>();
    if (path == "x.lift.enabled") on = val.get<bool>();
    if (path == "x.lift.L") l = val.get<double>();
  }
  *lift = on ? l : 0.0;
}

Candidate lift_candidate() {
  Candidate k;
  k.id = "lift";
  k.description = "lift";
  k.fixed.emplace_back("x.lift.enabled", true);
  k.params.push_back({"x.lift.L", "-", 0, 1, false});
  return k;
}

ExplainSettings fast_settings() {
  ExplainSettings st;
  st.max_evaluations = 40;
  st.fold_max_evaluations = 20;
  return st;
}

// ---- 1. The order of holdout_z ----
// pitch = 1 + 0.1 c, bounce = 2 + 0.3 c + L c, speed = 1 + 0.5 c: the lift moves bounce only.
nlohmann::json order_model(const Sets& sets) {
  double c = 0, l = 0;
  read_sets(sets, &c, &l);
  return {{"pitch", 1 + 0.1 * c}, {"bounce", 2 + 0.3 * c + l * c}, {"speed", 1 + 0.5 * c}};
}

// Four experiments (c = 1..4), observables in a non-alphabetical order, measured from L = 0.3 with
// 1 % sigmas and deviates all distinct (so every z-score is distinct and a shuffle shows).
MeasuredData order_data() {
  MeasuredData m;
  m.name = "order";
  const double dev[] = {0.6, -0.9, 0.3, -0.2, 0.8, -0.5, 0.1, -0.7, 0.4, -0.3, 0.9, -0.6};
  int k = 0;
  for (int c = 1; c <= 4; ++c) {
    Experiment e;
    e.id = "c" + std::to_string(c);
    e.conditions.emplace_back("c", static_cast<double>(c));
    const nlohmann::json out =
        order_model({{"c", static_cast<double>(c)}, {"x.lift.enabled", true}, {"x.lift.L", 0.3}});
    for (const char* name : {"pitch", "bounce", "speed"}) {
      const double v = out[name].get<double>(), sigma = 0.01 * v;
      e.observations.push_back({name, v + dev[k++] * sigma, sigma});
    }
    m.experiments.push_back(e);
  }
  return m;
}

TEST(ExplainHeldOut, EveryHoldoutZBelongsToItsObservation) {
  const MeasuredData data = order_data();
  const auto r = explain(data, {lift_candidate()}, fast_settings(), order_model);
  const auto& obs = r["holdout_observations"];
  ASSERT_EQ(obs.size(), 12u);
  const std::vector<double> zb = r["baseline"]["holdout_z"].get<std::vector<double>>();
  ASSERT_EQ(r["candidates"].size(), 1u);
  const std::vector<double> za = r["candidates"][0]["holdout_z"].get<std::vector<double>>();
  ASSERT_EQ(zb.size(), 12u);
  ASSERT_EQ(za.size(), 12u);
  int touched = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const std::string id = obs[i][0].get<std::string>(), name = obs[i][1].get<std::string>();
    // The baseline has nothing to fit: its held-out z is the design's, by hand from the data.
    const Experiment* e = data.find(id);
    ASSERT_NE(e, nullptr) << id;
    const Observation* o = nullptr;
    for (const auto& x : e->observations)
      if (x.name == name) o = &x;
    ASSERT_NE(o, nullptr) << name;
    const double design = order_model({e->conditions[0]})[name].get<double>();
    EXPECT_NEAR(zb[i], (design - o->value) / o->sigma, 1e-12) << id << " " << name;
    if (name == "bounce") {
      ++touched;  // the fold's lift (near 0.3) moves it by 0.3 c / (0.01 bounce): 11.7 to 27.0 sigma here
      EXPECT_GT(std::abs(za[i] - zb[i]), 1.0) << id << " " << name;
    } else {
      EXPECT_EQ(za[i], zb[i]) << id << " " << name << ": the lift does not act on it";
    }
  }
  EXPECT_EQ(touched, 4);
}

// ---- 2. A gain between the paired rule's margin and the old one ----
// y = 1 + L and 19 flat observables f1..f19 = k + 0.1 c the lift does not move, all with sigma
// 0.1; six experiments (c = 1..6): n = 120 observations. Measured from L = 0.2 (2 sigma on each
// y, 6 x 2^2 = 24) with small deviates on y. Computed in the test from the report (measured
// 2026-12-24): the lift's held-out gain D = 23.90; its paired SE 2 sqrt(sum (za_i - zb_i)^2) = 9.75
// (the flat observables cancel), so the paired margin holdout_sd SE = 19.50 < D, while the old
// margin holdout_sd sqrt(2n) = 2 sqrt(240) = 30.98 > D. BIC: baseline - lift = 19.21 (the fit's
// cost drop 24.0 less one parameter's ln 120 = 4.8), above bic_min 10; the profile's no-effect
// value is 24.0 above its lowest, above bic_min + ln n = 14.8: the lift is named.
nlohmann::json flat_model(const Sets& sets) {
  double c = 0, l = 0;
  read_sets(sets, &c, &l);
  nlohmann::json out{{"y", 1 + l}};
  for (int k = 1; k <= 19; ++k) out["f" + std::to_string(k)] = k + 0.1 * c;
  return out;
}

MeasuredData flat_data() {
  MeasuredData m;
  m.name = "flat";
  const double dev_y[] = {0.3, -0.2, 0.1, -0.3, 0.2, -0.1};
  int k = 0;
  for (int c = 1; c <= 6; ++c) {
    Experiment e;
    e.id = "c" + std::to_string(c);
    e.conditions.emplace_back("c", static_cast<double>(c));
    const nlohmann::json out = flat_model({{"c", static_cast<double>(c)}, {"x.lift.enabled", true}, {"x.lift.L", 0.2}});
    e.observations.push_back({"y", out["y"].get<double>() + dev_y[c - 1] * 0.1, 0.1});
    for (int f = 1; f <= 19; ++f) {
      const std::string name = "f" + std::to_string(f);
      const double dev = 0.9 * std::sin(1.7 * ++k);  // within one sigma, the same for every model
      e.observations.push_back({name, out[name].get<double>() + dev * 0.1, 0.1});
    }
    m.experiments.push_back(e);
  }
  return m;
}

TEST(ExplainHeldOut, AGainWithinTheOldMarginButBeyondThePairedNoiseBeatsTheBaseline) {
  const MeasuredData data = flat_data();
  const ExplainSettings st = fast_settings();
  const auto r = explain(data, {lift_candidate()}, st, flat_model);
  const double n = static_cast<double>(r["holdout_observations"].size());
  ASSERT_EQ(n, 120.0);
  const auto& lift = r["candidates"][0];
  ASSERT_EQ(lift["id"], "lift");
  const auto& pb = lift["holdout_paired_baseline"];
  const double gain = lift["holdout_gain"].get<double>();
  const double paired_margin = st.holdout_sd * pb["se"].get<double>();
  const double old_margin = st.holdout_sd * std::sqrt(2.0 * n);
  EXPECT_DOUBLE_EQ(pb["difference"].get<double>(), gain);
  EXPECT_GT(gain, paired_margin) << "beyond the paired noise";
  EXPECT_LT(gain, old_margin) << "within the old margin: the old rule would not let it beat the baseline";
  EXPECT_GE(r["baseline"]["bic"].get<double>() - lift["bic"].get<double>(), st.bic_min) << "BIC passes too";
  EXPECT_TRUE(lift["beats_baseline"].get<bool>()) << r.dump(1);
  EXPECT_EQ(r["cause"], "lift") << r.dump(1);
}

}  // namespace
}  // namespace sprawl::identify
