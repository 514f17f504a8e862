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

Candidate lift_candidate(const std::string& id = "lift") {
  Candidate k;
  k.id = id;
  k.description = id;
  k.fixed.emplace_back("x." + id + ".enabled", true);
  k.params.push_back({"x." + id + ".L", "-", 0, 1, false});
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
// 2026-12-24): the lift's held-out gain D = 23.90; its measurement SE 2 sqrt(sum (za_i - zb_i)^2) = 9.75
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
  // The same held-out terms summed in two orders (per observation, and per model then subtracted):
  // equal to rounding, about 1e-14 relative on sums of 120 terms of at most ~30 here; 1e-9 absolute.
  EXPECT_NEAR(pb["difference"].get<double>(), gain, 1e-9);
  EXPECT_GT(gain, paired_margin) << "beyond the paired noise";
  EXPECT_LT(gain, old_margin) << "within the old margin: the old rule would not let it beat the baseline";
  EXPECT_GE(r["baseline"]["bic"].get<double>() - lift["bic"].get<double>(), st.bic_min) << "BIC passes too";
  EXPECT_TRUE(lift["beats_baseline"].get<bool>()) << r.dump(1);
  EXPECT_EQ(r["cause"], "lift") << r.dump(1);
}

// ---- 3. The floor: a held-out difference beyond 2 SE but within what the fold refits resolve ----
// Two candidates fit y = 1 + L alike (six experiments c = 1..6, sigma 0.1, measured from L = 0.2
// with small deviates: both beat the baseline and are named by BIC and profile alone). The twin
// `lift2` also moves w by 0.025 L (0.05 sigma at L = 0.2) in c1 only, where w is measured 5 sigma
// below the design: its held-out cost there is (5 + 0.05)^2 - 5^2 = 0.50 above lift's, with paired
// SE about 2 x 0.05 = 0.10 (lift2's L, pulled by w, moves y's terms a little too). Measured
// 2026-12-24 from the report: D = 0.506, measurement SE = 0.161, so D / SE = 3.1 > holdout_sd = 2
// but D < the floor 2 x 3 folds x 0.1 = 0.6; BIC lift2 - lift = 0.50 < ambiguity_bic. With the
// measurement SE alone the floor keeps lift2 lift's rival (cause "ambiguous"). Since 2026-12-25 the
// rule's SE also counts the fold picks' noise (pick SE 1.28 here), which keeps lift2 a rival by
// itself: the floor's own decision is pinned by ATinyDifferenceBelowTheFloorIsNotAGainHowEverManySE.
nlohmann::json twin_model(const Sets& sets) {
  double c = 1.0, l1 = 0, l2 = 0;
  bool on1 = false, on2 = false;
  for (const auto& [path, val] : sets) {
    if (path == "c") c = val.get<double>();
    if (path == "x.lift.enabled") on1 = val.get<bool>();
    if (path == "x.lift.L") l1 = val.get<double>();
    if (path == "x.lift2.enabled") on2 = val.get<bool>();
    if (path == "x.lift2.L") l2 = val.get<double>();
  }
  const double l = (on1 ? l1 : 0.0) + (on2 ? l2 : 0.0);
  return {{"y", 1 + l}, {"w", 3 + (on2 && c == 1.0 ? 0.025 * l2 : 0.0)}};
}

MeasuredData twin_data() {
  MeasuredData m;
  m.name = "twin";
  const double dev_y[] = {0.3, -0.2, 0.1, -0.3, 0.2, -0.1};
  for (int c = 1; c <= 6; ++c) {
    Experiment e;
    e.id = "c" + std::to_string(c);
    e.conditions.emplace_back("c", static_cast<double>(c));
    e.observations.push_back({"y", 1.2 + dev_y[c - 1] * 0.1, 0.1});
    e.observations.push_back({"w", c == 1 ? 3.0 - 5 * 0.1 : 3.0, 0.1});
    m.experiments.push_back(e);
  }
  return m;
}

TEST(ExplainHeldOut, ADifferenceBeyondThePairedNoiseButWithinTheFloorLeavesARival) {
  ExplainSettings st = fast_settings();
  st.folds = 3;
  const auto r = explain(twin_data(), {lift_candidate("lift"), lift_candidate("lift2")}, st, twin_model);
  const double floor = holdout_floor(3);
  ASSERT_DOUBLE_EQ(floor, 0.6);
  ASSERT_EQ(r["candidates"].size(), 2u);
  const auto& c1 = r["candidates"][0];
  const auto& c2 = r["candidates"][1];
  ASSERT_EQ(c1["id"], "lift");
  ASSERT_EQ(c2["id"], "lift2");
  const std::vector<double> z2 = c2["holdout_z"].get<std::vector<double>>(),
                            z1 = c1["holdout_z"].get<std::vector<double>>();
  // The measurement part alone: the floor decides.
  const PairedDifference m = paired_difference(z2, z1);
  EXPECT_GT(m.difference, st.holdout_sd * m.se) << "beyond holdout_sd measurement standard errors";
  EXPECT_LT(m.difference, floor) << "within the floor";
  EXPECT_FALSE(holdout_gain(m, st.holdout_sd, floor));
  EXPECT_TRUE(holdout_gain(m, st.holdout_sd, 0.0)) << "without the floor lift would beat lift2";
  // The rule's SE, with the fold picks' noise (measured 2026-12-25: pick SE 1.28): the SE alone
  // keeps lift2 a rival too, so in explain() the floor is no longer what decides this case.
  const PairedDifference p =
      paired_difference(z2, z1, c2["holdout_pick_var"].get<double>(), c1["holdout_pick_var"].get<double>());
  EXPECT_NEAR(c2["holdout_paired_best"]["se"].get<double>(), p.se, 1e-9) << c2.dump();
  EXPECT_GT(p.pick_se, m.se) << "the picks' noise is larger than the measurement's here";
  EXPECT_FALSE(holdout_gain(p, st.holdout_sd, 0.0));
  EXPECT_LT(c2["bic"].get<double>() - c1["bic"].get<double>(), st.ambiguity_bic);
  EXPECT_TRUE(c1["beats_baseline"].get<bool>()) << r.dump(1);
  EXPECT_TRUE(c2["beats_baseline"].get<bool>()) << r.dump(1);
  EXPECT_EQ(r["cause"], "ambiguous") << "the floor keeps lift2 lift's rival: " << r.dump(1);
}

}  // namespace
}  // namespace sprawl::identify
