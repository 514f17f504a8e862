#include "optimize/uncertainty.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>

#include "core/scenario_io.h"
#include "doe/executor.h"
#include "doe/seed.h"

namespace sprawl::opt {

namespace {

using nlohmann::ordered_json;

UncertainParameter uniform(const char* path, double lo, double hi, const char* unit) {
  UncertainParameter p;
  p.path = path;
  p.distribution = "uniform";
  p.lo = lo;
  p.hi = hi;
  p.unit = unit;
  return p;
}

// A standard normal by Box-Muller (cosine branch only), from two uniforms of g.
double standard_normal(doe::SplitMix64& g) {
  const double u1 = 1.0 - g.uniform();  // (0, 1]: log is finite
  const double u2 = g.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

bool inside(const UncertainParameter& p, double x) {
  return (p.lo_open ? x > p.lo : x >= p.lo) && (p.hi_open ? x < p.hi : x <= p.hi);
}

// A parse-time check keeps the rejection rate below 10 %; this bound only stops a loop that
// cannot end (it is never reached for an accepted spec: the chance is below 2^-1000).
constexpr int kMaxRejections = 1000;

}  // namespace

const std::vector<DefaultUncertain>& default_uncertainty_offsets() {
  // The joint calibration's parameters the targets do not pin down (docs/calibration.md, stage 4
  // table; data/calibration/joint_sensitivity.json: calibrated value and step, the cost at
  // value -/+ step). Each is uniform over the interval the targets cannot tell apart, as offsets
  // from the design's own value: the widths are the calibration's, the centre is the design's.
  static const std::vector<DefaultUncertain> list = {
      // "not determined": cost 6.28 / 6.25 at 1.0526 -/+ 0.1 m/s (best 6.25)
      {"contact.friction.v_t", 0.1, 0.1, "m/s"},
      // weak: 8.7 / 6.3 at 74.7 -/+ 2 mm
      {"legs.length", 0.002, 0.002, "m"},
      // one-sided: 7.4 at 29.4 - 2 ms; above, a run fails: the robot's valve may be a little faster
      {"pneumatics.tau", 0.002, 0.0, "s"},
  };
  return list;
}

std::vector<UncertainParameter> default_uncertainty(const Scenario& design) {
  std::vector<UncertainParameter> out;
  for (const DefaultUncertain& d : default_uncertainty_offsets()) {
    const double x = scenario_number(design, d.path);
    if (!std::isfinite(x)) throw std::invalid_argument(std::string(d.path) + " is not a number of the design");
    UncertainParameter p = uniform(d.path, x - d.below, x + d.above, d.unit);
    // A one-sided interval has the design's value at one end; a bounds pair needs lo < hi.
    if (const ParamInfo* info = find_parameter(d.path)) {
      const Range& r = info->range;
      const bool inside = (r.lo_open ? p.lo > r.lo : p.lo >= r.lo) && (r.hi_open ? p.hi < r.hi : p.hi <= r.hi);
      if (!inside)
        throw std::invalid_argument(std::string(d.path) + ": the default interval [" + std::to_string(p.lo) + ", " +
                                    std::to_string(p.hi) + "] " + d.unit + " around the design's " + std::to_string(x) +
                                    " leaves the parameter's valid range");
    }
    out.push_back(p);
  }
  return out;
}

std::string nominal_warning(const UncertainParameter& p, double nominal) {
  if (!std::isfinite(nominal)) return "";
  const bool normal = p.distribution == "normal";
  const double lo = normal ? p.mean - 3 * p.sd : p.lo, hi = normal ? p.mean + 3 * p.sd : p.hi;
  if (nominal >= lo && nominal <= hi) return "";
  char text[400];
  std::snprintf(text, sizeof text,
                "%s: the design's nominal value %.6g%s%s lies outside the %s [%.6g, %.6g]: the samples "
                "are models of another design than the one optimized",
                p.path.c_str(), nominal, p.unit.empty() ? "" : " ", p.unit.c_str(),
                normal ? "normal's mean +- 3 sd" : "uniform's bounds", lo, hi);
  return text;
}

double clopper_pearson_lower(int k, int n, double c) {
  if (n < 1 || k < 0 || k > n || !(c > 0 && c < 1))
    throw std::invalid_argument("clopper_pearson_lower: needs 0 <= k <= n, n >= 1 and 0 < c < 1");
  if (k == 0) return 0.0;
  if (k == n) return std::pow(1 - c, 1.0 / n);  // p^n = 1 - c, exactly (the spec's reachability test uses it)
  // P(X >= k | n, p), summed in log space (n up to the spec's 100000 samples); increasing in p.
  const auto tail = [&](double p) {
    const double lp = std::log(p), lq = std::log1p(-p);
    const double lgn = std::lgamma(n + 1.0);
    double sum = 0;
    for (int j = k; j <= n; ++j)
      sum += std::exp(lgn - std::lgamma(j + 1.0) - std::lgamma(n - j + 1.0) + j * lp + (n - j) * lq);
    return sum;
  };
  double lo = 0, hi = 1;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double mid = 0.5 * (lo + hi);
    (tail(mid) < 1 - c ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::uint64_t fresh_stream(std::uint64_t seed) { return doe::splitmix64_mix(seed ^ 0x66726573682D6E65ULL); }

std::uint64_t validation_stream(std::uint64_t seed) { return doe::splitmix64_mix(seed ^ 0x76616C69642D7365ULL); }

std::vector<std::vector<double>> draw_samples(const Uncertainty& u, int n, std::uint64_t stream) {
  std::vector<std::vector<double>> out(static_cast<std::size_t>(std::max(0, n)));
  for (int i = 0; i < n; ++i) {
    doe::SplitMix64 g(doe::run_seed(stream, static_cast<std::uint64_t>(i)));
    auto& row = out[static_cast<std::size_t>(i)];
    for (const auto& p : u.parameters) {
      double x = 0;
      if (p.distribution == "uniform") {
        x = p.lo + g.uniform() * (p.hi - p.lo);
      } else {
        int tries = 0;
        do {
          if (++tries > kMaxRejections)
            throw std::runtime_error("uncertainty: cannot draw " + p.path + " inside its valid range");
          x = p.mean + p.sd * standard_normal(g);
        } while (!inside(p, x));
      }
      row.push_back(x == 0 ? 0.0 : x);
    }
  }
  return out;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double h = (static_cast<double>(values.size()) - 1) * std::min(1.0, std::max(0.0, q));
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

std::string mean_name(const std::string& response) { return response + "_mean"; }

std::string quantile_name(const std::string& response, double q) {
  char text[40];
  std::snprintf(text, sizeof text, "%.6g", q);
  return response + "_q" + text;
}

doe::RunRecord robust_record(const Uncertainty& u, const std::vector<std::vector<double>>& samples,
                             const std::string& response, const std::string& statistic, double q,
                             const doe::Evaluator& evaluate, const doe::RunRequest& nominal, int jobs) {
  const std::size_t n = samples.size();
  std::vector<doe::RunRecord> records(n + 1);
  doe::parallel_for(n + 1, jobs, [&](std::size_t i) {
    doe::RunRequest r = nominal;
    if (i > 0) {
      r.seed = doe::run_seed(nominal.seed, i);
      for (std::size_t k = 0; k < u.parameters.size(); ++k) r.set[u.parameters[k].path] = samples[i - 1][k];
    }
    try {
      records[i] = evaluate(r);
    } catch (const std::exception& e) {
      records[i] = doe::RunRecord{"failed", std::string("evaluator threw: ") + e.what(), ordered_json::object()};
    } catch (...) {
      records[i] = doe::RunRecord{"failed", "evaluator threw a non-standard exception", ordered_json::object()};
    }
  });
  doe::RunRecord out = records[0];
  if (!out.responses.is_object()) out.responses = ordered_json::object();
  std::vector<double> values;
  int stable = 0;
  ordered_json list = ordered_json::array();
  for (std::size_t i = 1; i <= n; ++i) {
    const doe::RunRecord& r = records[i];
    const bool has = r.responses.is_object();
    const bool ok = r.status == "ok";
    double v = 0;
    ordered_json shown;  // null unless the run gave a finite number
    if (has && r.responses.contains(response) && r.responses[response].is_number() &&
        std::isfinite(r.responses[response].get<double>())) {
      shown = r.responses[response];
      if (ok) v = r.responses[response].get<double>();
    }
    const bool is_stable = ok && has && r.responses.contains("period1") && r.responses["period1"].is_boolean() &&
                           r.responses["period1"].get<bool>();
    stable += is_stable ? 1 : 0;
    values.push_back(v);
    ordered_json at = ordered_json::object();
    for (std::size_t k = 0; k < u.parameters.size(); ++k) at[u.parameters[k].path] = samples[i - 1][k];
    ordered_json residual;
    if (has && r.responses.contains("period1_residual")) residual = r.responses["period1_residual"];
    list.push_back(
        {{"at", at}, {"status", r.status}, {response, shown}, {"period1_residual", residual}, {"stable", is_stable}});
  }
  double mean = 0;
  for (double v : values) mean += v;
  mean = n ? mean / static_cast<double>(n) : std::nan("");
  out.responses[kStableFraction] = n ? static_cast<double>(stable) / static_cast<double>(n) : 0.0;
  if (u.confidence > 0 && n > 0)
    out.responses[kStableFractionLower] = clopper_pearson_lower(stable, static_cast<int>(n), u.confidence);
  out.responses[mean_name(response)] = mean;
  if (statistic == "quantile") out.responses[quantile_name(response, q)] = quantile(values, q);
  out.responses["samples"] = list;
  return out;
}

int stable_count(const ordered_json& samples) {
  int stable = 0;
  for (const auto& s : samples) stable += s.at("stable").get<bool>() ? 1 : 0;
  return stable;
}

ordered_json draws_json(const Uncertainty& u, const std::vector<std::vector<double>>& samples) {
  ordered_json draws = ordered_json::array();
  for (const auto& row : samples) {
    ordered_json at = ordered_json::object();
    for (std::size_t k = 0; k < u.parameters.size(); ++k) at[u.parameters[k].path] = row[k];
    draws.push_back(at);
  }
  return draws;
}

ordered_json sample_summary(const ordered_json& responses, const std::string& response) {
  std::vector<double> values;
  const ordered_json& list = responses.at("samples");
  for (const auto& s : list) {
    const bool ok = s.at("status") == "ok" && s.at(response).is_number();
    values.push_back(ok ? s.at(response).get<double>() : 0.0);
  }
  const int stable = stable_count(list);
  const double n = static_cast<double>(values.size());
  return {{"samples", values.size()},
          {"stable", stable},
          {kStableFraction, values.empty() ? 0.0 : stable / n},
          {response + "_q10", quantile(values, 0.1)},
          {response + "_q50", quantile(values, 0.5)},
          {response + "_q90", quantile(values, 0.9)},
          {mean_name(response), responses.at(mean_name(response))}};
}

}  // namespace sprawl::opt
