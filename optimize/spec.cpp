#include "optimize/spec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <sstream>
#include <utility>

#include "core/error.h"
#include "core/json_io.h"
#include "core/scenario_io.h"
#include "optimize/surrogate.h"

namespace sprawl::opt {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;

using doe::spec::check_path;
using doe::spec::child;
using doe::spec::item;
using doe::spec::number_text;
using doe::spec::PathOwners;
using doe::spec::Reader;

// Largest |bound| of a variable: NLopt's derivative-free algorithms scale their steps by the box
// and overflow on spans near the double range (docs/input_limits.md).
constexpr double kMaxBound = 1e12;

Variable read_variable(const Reader& in, const json& v, const std::string& key, const doe::PathValidator& validate) {
  in.object(v, key);
  in.only_keys(v, key, {"path", "bounds", "integer", "unit", "start", "couple"});
  in.require(v, key, "path");
  in.require(v, key, "bounds");
  Variable var;
  var.path = in.string(v["path"], child(key, "path"));
  check_path(in, child(key, "path"), var.path, validate);
  const std::string bkey = child(key, "bounds");
  const json& b = in.array(v["bounds"], bkey);
  if (b.size() != 2) in.expected(bkey, b, "[lo, hi]");
  var.lo = in.number(b[0], item(bkey, 0));
  var.hi = in.number(b[1], item(bkey, 1));
  if (!(var.lo < var.hi)) in.expected(bkey, b, "[lo, hi] with lo < hi");
  // Bounds inside the parameter's documented range (core/scenario.h): NLopt's COBYLA never
  // returns on bounds like [-1e308, 1e308] (its steps overflow), and a point outside the range
  // could only fail.
  if (const ParamInfo* p = find_parameter(var.path); p && (p->kind == "number" || p->kind == "integer")) {
    const Range& r = p->range;
    const auto inside = [&](double x) {
      return std::isfinite(x) && (r.lo_open ? x > r.lo : x >= r.lo) && (r.hi_open ? x < r.hi : x <= r.hi);
    };
    if (!inside(var.lo) || !inside(var.hi))
      in.expected(bkey, b,
                  "bounds inside the range of " + var.path + ": " + (r.lo_open ? "(" : "[") + number_text(r.lo) + ", " +
                      number_text(r.hi) + (r.hi_open ? ")" : "]") +
                      (p->unit.empty() || p->unit == "-" ? "" : " " + p->unit));
  }
  if (!std::isfinite(var.hi - var.lo) || std::max(std::fabs(var.lo), std::fabs(var.hi)) > kMaxBound)
    in.expected(bkey, b, "bounds within +-" + number_text(kMaxBound) + " (docs/input_limits.md)");
  if (v.contains("integer")) var.integer = in.boolean(v["integer"], child(key, "integer"));
  if (var.integer) {
    if (std::ceil(var.lo) > std::floor(var.hi))
      in.expected(bkey, b, "bounds that hold at least one integer (integer: true)");
    if (std::max(std::fabs(var.lo), std::fabs(var.hi)) > 0x1p52) in.expected(bkey, b, "integer bounds within +-2^52");
  }
  if (v.contains("unit")) var.unit = in.string(v["unit"], child(key, "unit"));
  if (v.contains("start")) {
    var.has_start = true;
    var.start = in.number(v["start"], child(key, "start"));
    if (!(var.start >= var.lo && var.start <= var.hi))
      in.expected(child(key, "start"), v["start"],
                  "a value inside bounds [" + number_text(var.lo) + ", " + number_text(var.hi) + "]");
  } else {
    var.start = 0.5 * (var.lo + var.hi);
  }
  if (v.contains("couple")) var.couple = doe::spec::read_couple(in, v["couple"], child(key, "couple"), validate);
  return var;
}

void read_variables(const Reader& in, const json& spec, const doe::PathValidator& validate, Spec& s, PathOwners& owners,
                    ordered_json& canonical) {
  const json& list = in.array(spec["variables"], "variables");
  if (list.empty()) in.expected("variables", list, "at least one variable");
  canonical = ordered_json::array();
  for (std::size_t j = 0; j < list.size(); ++j) {
    const std::string key = item("variables", j);
    Variable v = read_variable(in, list[j], key, validate);
    owners.claim(v.path, child(key, "path"));
    for (const auto& c : v.couple) {
      owners.claim(c.path, child(child(key, "couple"), c.path));
      Coupling cp;
      cp.path = c.path;
      cp.scale = c.scale;
      cp.of = v.path;
      cp.variable = static_cast<int>(j);
      s.couple.push_back(std::move(cp));
    }
    ordered_json c = {{"path", v.path}, {"bounds", {v.lo, v.hi}}, {"integer", v.integer}, {"unit", v.unit}};
    if (v.has_start) c["start"] = v.start;
    canonical.push_back(c);
    s.variables.push_back(std::move(v));
  }
}

void read_objective(const Reader& in, const json& spec, Spec& s, ordered_json& canonical) {
  if (spec.contains("objective")) {
    const json& o = in.object(spec["objective"], "objective");
    in.only_keys(o, "objective", {"maximize", "minimize", "statistic", "q"});
    if (static_cast<int>(o.contains("maximize")) + static_cast<int>(o.contains("minimize")) != 1)
      in.expected("objective", o, "{\"maximize\": RESPONSE} or {\"minimize\": RESPONSE}");
    s.maximize = o.contains("maximize");
    const char* k = s.maximize ? "maximize" : "minimize";
    s.objective = in.string(o[k], child("objective", k));
    if (s.objective.empty()) in.expected(child("objective", k), o[k], "a response name");
    if (s.objective == "status_ok") in.fail(child("objective", k), "status_ok is not a number to optimize");
    if (s.objective == kStableFraction || s.objective == "samples")
      in.fail(child("objective", k), s.objective + " is a constraint of robust design, not an objective");
    s.response = s.objective;
    if (o.contains("statistic")) {
      if (!spec.contains("uncertainty"))
        in.fail("objective.statistic", "a statistic over samples needs an \"uncertainty\" section");
      if (!s.maximize)
        in.fail("objective.statistic",
                "robust statistics are defined for \"maximize\" (a sample that did not run ok counts 0)");
      s.statistic = in.string(o["statistic"], "objective.statistic");
      if (s.statistic != "mean" && s.statistic != "quantile")
        in.expected("objective.statistic", o["statistic"], "\"mean\" or \"quantile\"");
      if (s.statistic == "quantile") {
        in.require(o, "objective", "q");
        s.q = in.number(o["q"], "objective.q");
        if (!(s.q > 0 && s.q < 1)) in.expected("objective.q", o["q"], "a number in (0, 1)");
      }
    }
    if (o.contains("q") && s.statistic != "quantile")
      in.fail("objective.q", "applies only to \"statistic\": \"quantile\"");
  }
  canonical = {{s.maximize ? "maximize" : "minimize", s.objective}};
  if (!s.statistic.empty()) {
    canonical["statistic"] = s.statistic;
    if (s.statistic == "quantile") canonical["q"] = s.q;
    s.objective = s.statistic == "mean" ? mean_name(s.response) : quantile_name(s.response, s.q);
  }
}

// A normal loses at most this much of its mass to the truncation: beyond, its mean and spread are no
// longer those written (10 % outside on one side moves the mean by 0.2 sd).
constexpr double kMaxTruncated = 0.1;

// The "uncertainty" section (optimize/uncertainty.h); after the variables and base, whose paths
// it may not set again.
UncertainParameter read_uncertain(const Reader& in, const json& p, const std::string& key,
                                  const doe::PathValidator& validate) {
  in.object(p, key);
  in.only_keys(p, key, {"path", "distribution", "mean", "sd", "bounds", "unit"});
  in.require(p, key, "path");
  in.require(p, key, "distribution");
  UncertainParameter u;
  u.path = in.string(p["path"], child(key, "path"));
  check_path(in, child(key, "path"), u.path, validate);
  u.distribution = in.string(p["distribution"], child(key, "distribution"));
  if (p.contains("unit")) u.unit = in.string(p["unit"], child(key, "unit"));
  const ParamInfo* info = find_parameter(u.path);
  if (info && info->kind != "number")
    in.fail(child(key, "path"), u.path + " is a" + (info->kind == "integer" ? "n " : " ") + info->kind +
                                    " parameter: a continuous distribution would give it invalid values");
  Range r = info ? info->range : Range::any();
  const std::string range_text = std::string(r.lo_open ? "(" : "[") + number_text(r.lo) + ", " + number_text(r.hi) +
                                 (r.hi_open ? ")" : "]") + (info && info->unit != "-" ? " " + info->unit : "");
  const auto in_range = [&](double x) {
    return (r.lo_open ? x > r.lo : x >= r.lo) && (r.hi_open ? x < r.hi : x <= r.hi);
  };
  if (u.distribution == "uniform") {
    if (p.contains("mean") || p.contains("sd")) in.fail(key, "a uniform takes \"bounds\", not \"mean\"/\"sd\"");
    in.require(p, key, "bounds");
    const std::string bkey = child(key, "bounds");
    const json& b = in.array(p["bounds"], bkey);
    if (b.size() != 2) in.expected(bkey, b, "[lo, hi]");
    u.lo = in.number(b[0], item(bkey, 0));
    u.hi = in.number(b[1], item(bkey, 1));
    if (!(u.lo < u.hi)) in.expected(bkey, b, "[lo, hi] with lo < hi");
    if (!in_range(u.lo) || !in_range(u.hi))
      in.expected(bkey, b, "bounds inside the range of " + u.path + ": " + range_text);
  } else if (u.distribution == "normal") {
    if (p.contains("bounds")) in.fail(key, "a normal takes \"mean\" and \"sd\" (it is truncated to the valid range)");
    in.require(p, key, "mean");
    in.require(p, key, "sd");
    u.mean = in.number(p["mean"], child(key, "mean"));
    u.sd = in.number(p["sd"], child(key, "sd"));
    if (!(u.sd > 0)) in.expected(child(key, "sd"), p["sd"], "a number > 0");
    if (!in_range(u.mean))
      in.expected(child(key, "mean"), p["mean"], "a mean inside the range of " + u.path + ": " + range_text);
    u.lo = r.lo;
    u.hi = r.hi;
    u.lo_open = r.lo_open;
    u.hi_open = r.hi_open;
    // The mass outside the range, Phi((lo - m) / sd) + 1 - Phi((hi - m) / sd).
    const auto phi = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
    const double outside = phi((u.lo - u.mean) / u.sd) + (1 - phi((u.hi - u.mean) / u.sd));
    if (outside > kMaxTruncated)
      in.fail(key, "a normal of mean " + number_text(u.mean) + " and sd " + number_text(u.sd) + " puts " +
                       number_text(std::round(outside * 1000) / 10) + " % of its values outside the range of " +
                       u.path + ", " + range_text +
                       " (invalid values); truncating more than 10 % would change the distribution: give a smaller "
                       "sd or a uniform");
    u.truncated = outside > 1e-9;
  } else {
    in.expected(child(key, "distribution"), p["distribution"], "\"normal\" or \"uniform\"");
  }
  return u;
}

// `design`: the base design, whose values are the uncertain parameters' nominal ones.
void read_uncertainty(const Reader& in, const json& spec, const doe::PathValidator& validate, Spec& s,
                      PathOwners& owners, const Scenario& design, ordered_json& canonical) {
  Uncertainty& u = s.uncertainty;
  const json& sec = in.object(spec["uncertainty"], "uncertainty");
  in.only_keys(sec, "uncertainty", {"parameters", "samples", "seed", "fresh_samples", "validation_samples"});
  in.require(sec, "uncertainty", "samples");
  u.enabled = true;
  u.samples = static_cast<int>(in.integer(sec["samples"], "uncertainty.samples", 1, 100000));
  u.seed = sec.contains("seed") ? in.unsigned_integer(sec["seed"], "uncertainty.seed") : s.seed;
  if (sec.contains("fresh_samples"))
    u.fresh_samples = static_cast<int>(in.integer(sec["fresh_samples"], "uncertainty.fresh_samples", 1, 100000));
  if (sec.contains("validation_samples"))
    u.validation_samples =
        static_cast<int>(in.integer(sec["validation_samples"], "uncertainty.validation_samples", 1, 100000));
  if (sec.contains("parameters")) {
    const json& list = in.array(sec["parameters"], "uncertainty.parameters");
    if (list.empty())
      in.expected("uncertainty.parameters", list, "at least one parameter (leave it out for the default list)");
    for (std::size_t k = 0; k < list.size(); ++k) {
      u.parameters.push_back(read_uncertain(in, list[k], item("uncertainty.parameters", k), validate));
      const std::string w = nominal_warning(u.parameters.back(), scenario_number(design, u.parameters.back().path));
      if (!w.empty()) u.warnings.push_back(s.file + ": " + item("uncertainty.parameters", k) + ": " + w);
    }
  } else {
    u.defaulted = true;
    for (const auto& d : default_uncertainty_offsets()) check_path(in, "uncertainty.parameters", d.path, validate);
    try {
      u.parameters = default_uncertainty(design);
    } catch (const std::invalid_argument& e) {
      in.fail("uncertainty.parameters", std::string("the default list: ") + e.what() + "; name the parameters");
    }
  }
  ordered_json params = ordered_json::array();
  for (std::size_t k = 0; k < u.parameters.size(); ++k) {
    const UncertainParameter& p = u.parameters[k];
    owners.claim(p.path, u.defaulted ? "uncertainty.parameters (default: " + p.path + ")"
                                     : child(item("uncertainty.parameters", k), "path"));
    ordered_json c = {{"path", p.path}, {"distribution", p.distribution}};
    if (p.distribution == "normal") {
      c["mean"] = p.mean;
      c["sd"] = p.sd;
      c["truncated_to"] = {p.lo, p.hi};
    } else {
      c["bounds"] = {p.lo, p.hi};
    }
    c["unit"] = p.unit;
    params.push_back(c);
  }
  canonical = {{"parameters", params},
               {"default", u.defaulted},
               {"samples", u.samples},
               {"seed", u.seed},
               {"fresh_samples", u.fresh_samples}};
  if (u.validation_samples > 0) canonical["validation_samples"] = u.validation_samples;  // older hashes unchanged
}

// The stable_fraction constraint's confidence level, after the samples are known: at most one
// level, and one that N of N stable can meet.
void read_confidence(const Reader& in, Spec& s) {
  const int validation = s.uncertainty.validation_samples;
  if (validation > 0 && std::none_of(s.constraints.begin(), s.constraints.end(), [](const Constraint& c) {
        return c.response == kStableFraction && c.kind == Constraint::Kind::min;
      }))
    in.fail("uncertainty.validation_samples",
            "validates the chosen point's stable_fraction: give a stable_fraction constraint with a \"min\"");
  for (std::size_t i = 0; i < s.constraints.size(); ++i) {
    const Constraint& c = s.constraints[i];
    if (c.confidence <= 0) continue;
    const std::string key = child(item("constraints", i), "confidence");
    if (s.uncertainty.confidence > 0)
      in.fail(key, "a second stable_fraction constraint with a confidence level (one level per search)");
    s.uncertainty.confidence = c.confidence;
    // The search's samples and the validation's must each be able to hold the bound.
    // Each count's message names the key to change: the search's samples are the level's own
    // concern, the validation's count its key.
    struct Count {
      int n;
      const char* what;
      std::string key;
    };
    const Count counts[] = {{s.uncertainty.samples, " samples", key},
                            {validation, " validation samples", "uncertainty.validation_samples"}};
    for (const auto& [n, what, short_key] : counts) {
      if (n <= 0) continue;
      const double best = clopper_pearson_lower(n, n, c.confidence);  // (1 - c)^(1/N): all N stable
      if (best < c.bound - c.tolerance) {
        // The least N with (1 - c)^(1/N) >= min - tolerance.
        const double target = c.bound - c.tolerance;
        const std::string remedy =
            target < 1 ? "give at least " + number_text(std::ceil(std::log(1 - c.confidence) / std::log(target))) +
                             what + " or a lower confidence"
                       : "a lower bound is below 1 for any number of samples: give a min below 1";
        in.fail(short_key, "with " + std::to_string(n) + what + " the lower bound at confidence " +
                               number_text(c.confidence) + " is at most " + number_text(std::round(best * 1e4) / 1e4) +
                               " (all stable), below the min " + number_text(c.bound) + ": no candidate can hold it; " +
                               remedy);
      }
    }
  }
}

void read_compare(const Reader& in, const json& spec, Spec& s, ordered_json& canonical) {
  const json& c = in.object(spec["compare"], "compare");
  if (!s.uncertainty.enabled) in.fail("compare", "applies only with an \"uncertainty\" section");
  for (const auto& entry : c.items()) {
    const std::string& path = entry.key();
    const auto named = [&](const Variable& v) { return v.path == path; };
    if (std::none_of(s.variables.begin(), s.variables.end(), named))
      in.fail(child("compare", path), "not a variable of this spec");
  }
  canonical = ordered_json::object();
  for (const auto& v : s.variables) {
    const std::string key = child("compare", v.path);
    if (!c.contains(v.path)) in.fail(key, "missing (compare gives every variable)");
    const double x = in.number(c[v.path], key);
    if (!(x >= v.lo && x <= v.hi))
      in.expected(key, c[v.path], "a value inside bounds [" + number_text(v.lo) + ", " + number_text(v.hi) + "]");
    s.compare.push_back(x);
    canonical[v.path] = x;
  }
}

Constraint read_constraint(const Reader& in, const json& c, const std::string& key, bool& implied) {
  in.object(c, key);
  in.only_keys(c, key, {"response", "equals", "min", "max", "tolerance", "confidence"});
  in.require(c, key, "response");
  Constraint r;
  r.response = in.string(c["response"], child(key, "response"));
  if (r.response.empty()) in.expected(child(key, "response"), c["response"], "a response name");
  const int kinds = static_cast<int>(c.contains("equals")) + static_cast<int>(c.contains("min")) +
                    static_cast<int>(c.contains("max"));
  if (kinds != 1) in.fail(key, "give exactly one of \"equals\", \"min\", \"max\"");
  if (c.contains("equals")) {
    const json& e = c["equals"];
    if (e.is_boolean()) {
      r.kind = Constraint::Kind::equals_bool;
      r.target_bool = e.get<bool>();
      r.label = r.response + "==" + (r.target_bool ? "true" : "false");
    } else if (e.is_number() && std::isfinite(e.get<double>())) {
      r.kind = Constraint::Kind::equals_number;
      r.bound = e.get<double>();
      r.label = r.response + "==" + number_text(r.bound);
    } else {
      in.expected(child(key, "equals"), e, "true, false or a number");
    }
  } else if (c.contains("min")) {
    r.kind = Constraint::Kind::min;
    r.bound = in.number(c["min"], child(key, "min"));
    r.label = r.response + ">=" + number_text(r.bound);
  } else {
    r.kind = Constraint::Kind::max;
    r.bound = in.number(c["max"], child(key, "max"));
    r.label = r.response + "<=" + number_text(r.bound);
  }
  if (c.contains("tolerance")) {
    r.tolerance = in.number(c["tolerance"], child(key, "tolerance"));
    if (r.tolerance < 0) in.expected(child(key, "tolerance"), c["tolerance"], "a number >= 0");
  }
  if (c.contains("confidence")) {
    const std::string ckey = child(key, "confidence");
    if (r.response != kStableFraction || r.kind != Constraint::Kind::min)
      in.fail(ckey, "applies only to {\"response\": \"stable_fraction\", \"min\": ...} (a lower confidence bound)");
    r.confidence = in.number(c["confidence"], ckey);
    if (!(r.confidence > 0 && r.confidence < 1)) in.expected(ckey, c["confidence"], "a confidence level in (0, 1)");
    r.label += " at confidence " + number_text(r.confidence);
  }
  implied = false;
  if (r.response == "status_ok") {
    if (r.kind != Constraint::Kind::equals_bool || !r.target_bool || r.tolerance != 0)
      in.fail(key,
              "status_ok can only be required true (and that is implied: a run whose status is not ok is "
              "infeasible)");
    implied = true;
  }
  return r;
}

void read_constraints(const Reader& in, const json& spec, Spec& s, ordered_json& canonical) {
  canonical = ordered_json::array();
  if (!spec.contains("constraints")) return;
  const json& list = in.array(spec["constraints"], "constraints");
  std::map<std::string, std::size_t> seen;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string key = item("constraints", i);
    bool implied = false;
    Constraint c = read_constraint(in, list[i], key, implied);
    if (implied) continue;
    if ((c.response == kStableFraction || c.response == "samples") && !spec.contains("uncertainty"))
      in.fail(child(key, "response"), c.response + " is a robust-design response: it needs an \"uncertainty\" section");
    const auto [it, fresh] = seen.emplace(c.label, i);
    if (!fresh) in.fail(key, "repeats constraints[" + std::to_string(it->second) + "] (" + c.label + ")");
    ordered_json cj = {{"response", c.response}};
    switch (c.kind) {
      case Constraint::Kind::equals_bool:
        cj["equals"] = c.target_bool;
        break;
      case Constraint::Kind::equals_number:
        cj["equals"] = c.bound;
        break;
      case Constraint::Kind::min:
        cj["min"] = c.bound;
        break;
      case Constraint::Kind::max:
        cj["max"] = c.bound;
        break;
    }
    cj["tolerance"] = c.tolerance;
    if (c.confidence > 0) cj["confidence"] = c.confidence;  // absent without it: older hashes hold
    canonical.push_back(cj);
    s.constraints.push_back(std::move(c));
  }
}

// The couplings of every variable, sorted by path, in the canonical form {PATH: {"scale", "of"}}
// that the resume hash has always covered (a journal written before couplings moved into the
// variables still resumes).
void canonical_couple(Spec& s, ordered_json& canonical) {
  std::sort(s.couple.begin(), s.couple.end(), [](const Coupling& a, const Coupling& b) { return a.path < b.path; });
  canonical = ordered_json::object();
  for (const auto& c : s.couple) canonical[c.path] = {{"scale", c.scale}, {"of", c.of}};
}

void read_algorithm(const Reader& in, const json& spec, Spec& s) {
  const auto listed = [](const std::vector<std::string>& list, const std::string& a) {
    return std::find(list.begin(), list.end(), a) != list.end();
  };
  std::string all;
  for (const auto& a : kAlgorithms) all += (all.empty() ? "" : ", ") + a;
  if (spec.contains("algorithm")) s.algorithm = in.string(spec["algorithm"], "algorithm");
  const std::string prefix = "MULTISTART:", screen_prefix = "SCREEN+";
  if (s.algorithm.compare(0, screen_prefix.size(), screen_prefix) == 0) {
    s.screened = true;
    s.nlopt_algorithm = s.algorithm.substr(screen_prefix.size());
    if (s.nlopt_algorithm.compare(0, 3, "LN_") != 0 || !listed(kAlgorithms, s.nlopt_algorithm))
      in.expected("algorithm", spec["algorithm"],
                  "SCREEN+<local algorithm>, one of LN_BOBYQA, LN_COBYLA, LN_NELDERMEAD, LN_SBPLX");
    if (spec.contains("starts")) in.fail("starts", "applies only to a \"MULTISTART:<local algorithm>\" algorithm");
    if (spec.contains("screen")) s.screen = static_cast<int>(in.integer(spec["screen"], "screen", 1, 100'000'000));
    if (spec.contains("refine")) s.refine = static_cast<int>(in.integer(spec["refine"], "refine", 1, 10000));
    if (spec.contains("surrogate"))
      s.surrogate = static_cast<int>(in.integer(spec["surrogate"], "surrogate", 0, 100'000'000));
    if (spec.contains("surrogate_clusters")) {
      s.surrogate_clusters =
          static_cast<int>(in.integer(spec["surrogate_clusters"], "surrogate_clusters", 0, kLocalCentres));
      if (s.surrogate == 0 && s.surrogate_clusters > 0)
        in.fail("surrogate_clusters", "applies only with \"surrogate\" > 0 (it splits the surrogate's local points)");
    }
    if (spec.contains("surrogate_stall")) {
      s.surrogate_stall = static_cast<int>(in.integer(spec["surrogate_stall"], "surrogate_stall", 0, kMaxStall));
      if (s.surrogate == 0 && s.surrogate_stall > 0)
        in.fail("surrogate_stall", "applies only with \"surrogate\" > 0 (it hands the surrogate's local points back)");
      // The rule can act only after the local third's first W points, so W must be shorter than
      // that third; a longer wait would never fire yet would change the spec's hash.
      const int local = s.surrogate - local_third_start(s.surrogate);
      if (s.surrogate_stall >= local && s.surrogate_stall > 0)
        in.fail("surrogate_stall", std::to_string(s.surrogate_stall) + " must be less than the " +
                                       std::to_string(local) +
                                       " points of the surrogate's local third (\"surrogate\" " +
                                       std::to_string(s.surrogate) + "): a longer wait never hands a point back");
    }
    if (spec.contains("edge")) s.edge = static_cast<int>(in.integer(spec["edge"], "edge", 0, 100'000'000));
    if (spec.contains("refine_from")) {
      s.refine_from = in.string(spec["refine_from"], "refine_from");
      if (s.refine_from != "feasible" && s.refine_from != "objective" && s.refine_from != "mixed")
        in.expected("refine_from", spec["refine_from"], "\"feasible\", \"objective\" or \"mixed\"");
    }
    if (spec.contains("refine_step")) {
      s.refine_step = in.number(spec["refine_step"], "refine_step");
      if (!(s.refine_step >= 0 && s.refine_step <= 1))
        in.expected("refine_step", spec["refine_step"],
                    "a fraction of each variable's range in [0, 1] (0 = NLopt's own)");
    }
  } else if (s.algorithm.compare(0, prefix.size(), prefix) == 0) {
    s.multistart = true;
    s.nlopt_algorithm = s.algorithm.substr(prefix.size());
    if (s.nlopt_algorithm.compare(0, 3, "LN_") != 0 || !listed(kAlgorithms, s.nlopt_algorithm))
      in.expected("algorithm", spec["algorithm"],
                  "MULTISTART:<local algorithm>, one of LN_BOBYQA, LN_COBYLA, LN_NELDERMEAD, LN_SBPLX");
    in.require(spec, "", "starts");
    s.starts = static_cast<int>(in.integer(spec["starts"], "starts", 1, 10000));
  } else {
    if (!listed(kAlgorithms, s.algorithm))
      in.expected("algorithm", spec.contains("algorithm") ? spec["algorithm"] : json(s.algorithm),
                  "one of " + all + ", or MULTISTART:<one of the LN_ ones>");
    s.nlopt_algorithm = s.algorithm;
    if (spec.contains("starts")) in.fail("starts", "applies only to a \"MULTISTART:<local algorithm>\" algorithm");
  }
  if (!s.screened)
    for (const char* k : {"screen", "refine", "refine_step", "refine_from", "surrogate", "surrogate_clusters",
                          "surrogate_stall", "edge"})
      if (spec.contains(k)) in.fail(k, "applies only to a \"SCREEN+<local algorithm>\" algorithm");
  if (s.nlopt_algorithm == "LN_BOBYQA" && s.variables.size() < 2)
    in.fail("algorithm", "LN_BOBYQA needs at least 2 variables (NLopt refuses 1); use LN_SBPLX or LN_COBYLA");
  if (s.multistart || s.screened)
    for (std::size_t j = 0; j < s.variables.size(); ++j)
      if (s.variables[j].has_start)
        in.fail(child(item("variables", j), "start"),
                std::string(s.multistart ? "MULTISTART" : "SCREEN") + " draws its own start points (Latin hypercube)");
}

void read_budget(const Reader& in, const json& spec, Spec& s) {
  if (spec.contains("max_evaluations"))
    s.max_evaluations = static_cast<int>(in.integer(spec["max_evaluations"], "max_evaluations", 1, 100'000'000));
  if (s.multistart && s.max_evaluations < s.starts)
    in.fail("max_evaluations", "got " + std::to_string(s.max_evaluations) + ", expected at least one per start (" +
                                   std::to_string(s.starts) + ")");
  if (s.screened && s.max_evaluations < s.screen)
    in.fail("max_evaluations", "got " + std::to_string(s.max_evaluations) + ", expected at least the screen's " +
                                   std::to_string(s.screen) + " points (the budget includes the screen)");
  if (s.screened && s.surrogate > 0 && s.max_evaluations < s.screen + s.surrogate)
    in.fail("max_evaluations",
            "got " + std::to_string(s.max_evaluations) +
                ", expected at least screen + surrogate = " + std::to_string(s.screen + s.surrogate) +
                " points (the budget includes the screen and the surrogate's points)");
  if (s.screened && s.edge > 0 && s.max_evaluations < s.screen + s.surrogate + s.edge)
    in.fail("max_evaluations",
            "got " + std::to_string(s.max_evaluations) +
                ", expected at least screen + surrogate + edge = " + std::to_string(s.screen + s.surrogate + s.edge) +
                " points (the budget includes the screen's, the surrogate's and the edge's points)");
  const auto non_negative = [&](const char* k, double& out) {
    if (!spec.contains(k)) return;
    out = in.number(spec[k], k);
    if (out < 0) in.expected(k, spec[k], "a number >= 0 (0 = off)");
  };
  non_negative("max_time_s", s.max_time_s);
  non_negative("ftol_rel", s.ftol_rel);
  non_negative("xtol_rel", s.xtol_rel);
  if (spec.contains("seed")) s.seed = in.unsigned_integer(spec["seed"], "seed");
}

}  // namespace

bool Spec::native_constraints() const {
  return std::find(kConstrainedAlgorithms.begin(), kConstrainedAlgorithms.end(), nlopt_algorithm) !=
         kConstrainedAlgorithms.end();
}

Spec parse_spec(const json& spec, const std::string& file, const doe::PathValidator& validate,
                const DesignResolver& design) {
  const Reader in(file);
  in.object(spec, "");
  if (spec.is_object() && spec.contains("couple"))
    in.fail("couple",
            "a coupled path is now written in its variable, as in a study's factors: "
            "\"variables\": [{\"path\": OF, ..., \"couple\": {PATH: {\"scale\": S}}}] "
            "(the top-level \"couple\" with \"of\" was removed; journals of such specs still resume)");
  // clang-format off
  in.only_keys(spec, "",
               {"name",     "description", "base",   "variables",   "objective",   "constraints",     "algorithm",
                "starts",   "screen",      "refine", "refine_step", "refine_from", "max_evaluations", "max_time_s",
                "ftol_rel", "xtol_rel",    "seed",   "simulation",  "uncertainty", "compare",         "surrogate",
                "surrogate_clusters", "surrogate_stall", "edge"});
  // clang-format on
  in.require(spec, "", "variables");
  Spec s;
  s.file = file;
  s.name = spec.contains("name") ? in.string(spec["name"], "name") : std::filesystem::path(file).stem().string();
  ordered_json canonical = {{"name", s.name}};
  if (spec.contains("description")) canonical["description"] = in.string(spec["description"], "description");

  PathOwners owners(in);
  doe::spec::Base base = doe::spec::read_base(in, spec, validate, owners);
  s.base_design = base.design;
  s.base_set = std::move(base.set);
  s.simulation = std::move(base.simulation);
  canonical["base"] = base.canonical;
  read_variables(in, spec, validate, s, owners, canonical["variables"]);
  read_objective(in, spec, s, canonical["objective"]);
  read_constraints(in, spec, s, canonical["constraints"]);
  canonical_couple(s, canonical["couple"]);
  read_algorithm(in, spec, s);
  read_budget(in, spec, s);
  canonical["algorithm"] = s.algorithm;
  if (s.multistart) canonical["starts"] = s.starts;
  if (s.screened) {
    canonical["screen"] = s.screen;
    canonical["refine"] = s.refine;
    canonical["refine_step"] = s.refine_step;
    canonical["refine_from"] = s.refine_from;
    if (s.surrogate > 0) canonical["surrogate"] = s.surrogate;  // absent when 0: older hashes hold
    if (s.surrogate_clusters > 0) canonical["surrogate_clusters"] = s.surrogate_clusters;  // likewise
    if (s.surrogate_stall > 0) canonical["surrogate_stall"] = s.surrogate_stall;           // likewise
    if (s.edge > 0) canonical["edge"] = s.edge;                                            // likewise
  }
  canonical["max_evaluations"] = s.max_evaluations;
  canonical["max_time_s"] = s.max_time_s;
  canonical["ftol_rel"] = s.ftol_rel;
  canonical["xtol_rel"] = s.xtol_rel;
  canonical["seed"] = s.seed;
  canonical["simulation"] = s.simulation;
  // Only a robust spec has these keys: every other spec's canonical form and hash are unchanged.
  if (spec.contains("uncertainty")) {
    const Scenario nominal = design                  ? design(s.base_design)
                             : s.base_design.empty() ? Scenario{}
                                                     : load_scenario(s.base_design);
    read_uncertainty(in, spec, validate, s, owners, nominal, canonical["uncertainty"]);
    read_confidence(in, s);
    // The edge phase's best point and targets come from the search's verdict, which in a robust
    // spec includes the stable_fraction constraint on the search's samples: it would bisect onto
    // that constraint's boundary, the very candidates validation refuses, and each one it adds
    // raises the feasible count F of the family-wise bound.
    if (s.edge > 0 && s.uncertainty.validation_samples > 0)
      in.fail("edge",
              "does not combine with \"uncertainty.validation_samples\": the edge phase bisects onto the "
              "search's stable_fraction boundary, the candidates validation refuses, and its feasible points "
              "weaken the family-wise bound; leave one out");
  }
  if (spec.contains("compare")) read_compare(in, spec, s, canonical["compare"]);
  s.canonical = canonical;
  s.hash = spec_hash(canonical, base.design_bytes);
  return s;
}

Spec load_spec(const std::string& file, const doe::PathValidator& validate, const DesignResolver& design) {
  return parse_spec(Reader(file).parse_file(), file, validate, design);
}

std::string spec_hash(const ordered_json& canonical, const std::string& base_design_bytes) {
  json hashed = canonical;  // doe::study_hash drops "name" and "description"
  hashed.erase("max_evaluations");
  hashed.erase("max_time_s");
  // The re-evaluation after the search changes no candidate's value.
  hashed.erase("compare");
  if (hashed.contains("uncertainty")) hashed["uncertainty"].erase("fresh_samples");
  return doe::study_hash(hashed, base_design_bytes, "");
}

}  // namespace sprawl::opt
