#include "doe/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <boost/math/distributions/fisher_f.hpp>

#include "core/json_io.h"
#include "doe/linear_model.h"
#include "doe/results.h"
#include "doe/spec_reader.h"

namespace sprawl::doe {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;

// Residual SS below this fraction of the total SS is an exact fit (identical replicates of a
// deterministic model): F would be rounding noise divided by rounding noise.
constexpr double kExactFit = 1e-20;

const char* const kStatuses[] = {"ok", "unstable", "failed", "timeout", "nonfinite"};

struct Column {
  std::string name, unit;
};

struct Table {
  std::string study, hash;
  std::vector<Column> factors, responses;
  std::vector<json> rows;
};

// doe's results-table reader, then the cells the analysis reads: every factor and response.
Table read_table(const spec::Reader& in, const json& results) {
  const ResultTable r = read_result_table(results, in.file());
  Table t;
  t.study = r.study;
  t.hash = r.hash;
  for (const auto& c : r.columns) {
    if (c.role == "factor")
      t.factors.push_back({c.name, c.unit});
    else if (c.role == "response")
      t.responses.push_back({c.name, c.unit});
  }
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const std::string key = spec::item("rows", i);
    for (const auto& c : t.factors) in.require(r.rows[i], key, c.name.c_str());
    for (const auto& c : t.responses) in.require(r.rows[i], key, c.name.c_str());
    t.rows.push_back(r.rows[i]);
  }
  return t;
}

// How one factor enters the model, over the analysed runs.
struct Coding {
  std::string name, unit;
  bool categorical = true;
  std::vector<json> levels;   // distinct values, ascending
  std::vector<int> level_of;  // per run: index into levels
  std::vector<double> x;      // per run: the value (linear coding)
  Columns columns;
};

Coding code_factor(const Column& c, const std::vector<json>& values) {
  Coding f;
  f.name = c.name;
  f.unit = c.unit;
  std::map<json, int> count;
  for (const auto& v : values) ++count[v];
  for (const auto& [level, n] : count) {
    f.levels.push_back(level);
    f.categorical = f.categorical && n >= 2;
  }
  f.categorical = f.categorical || !values.front().is_number();  // only numbers can be linear
  for (const auto& v : values) {
    f.level_of.push_back(static_cast<int>(std::lower_bound(f.levels.begin(), f.levels.end(), v) - f.levels.begin()));
    if (v.is_number()) f.x.push_back(v.get<double>());
  }
  if (f.categorical) {
    for (std::size_t l = 1; l < f.levels.size(); ++l) {  // indicators; level 0 is in the intercept
      std::vector<double> col;
      for (int i : f.level_of) col.push_back(i == static_cast<int>(l) ? 1.0 : 0.0);
      f.columns.push_back(col);
    }
  } else {  // standardized, for conditioning
    double mean = 0, var = 0;
    for (double v : f.x) mean += v / static_cast<double>(f.x.size());
    for (double v : f.x) var += (v - mean) * (v - mean);
    const double sd = std::sqrt(var / static_cast<double>(f.x.size()));
    std::vector<double> col;
    for (double v : f.x) col.push_back((v - mean) / sd);
    f.columns.push_back(col);
  }
  return f;
}

Columns products(const Coding& a, const Coding& b) {
  Columns out;
  for (const auto& ca : a.columns)
    for (const auto& cb : b.columns) {
      std::vector<double> col(ca.size());
      for (std::size_t i = 0; i < ca.size(); ++i) col[i] = ca[i] * cb[i];
      out.push_back(col);
    }
  return out;
}

// Every level of each factor, and every pair of levels of two factors, equally often.
bool balanced(const std::vector<Coding>& f) {
  for (const auto& c : f)
    if (!c.categorical) return false;
  const std::size_t n = f.empty() ? 0 : f[0].level_of.size();
  for (std::size_t a = 0; a < f.size(); ++a)
    for (std::size_t b = a; b < f.size(); ++b) {
      std::map<std::pair<int, int>, std::size_t> cells;
      for (std::size_t i = 0; i < n; ++i) ++cells[{f[a].level_of[i], f[b].level_of[i]}];
      const std::size_t expected = a == b ? f[a].levels.size() : f[a].levels.size() * f[b].levels.size();
      if (cells.size() != expected) return false;
      for (const auto& [cell, count] : cells)
        if (count != cells.begin()->second) return false;
    }
  return true;
}

struct Term {
  std::string source;
  Columns columns;
};

ordered_json nullable(double v, bool defined) { return defined ? ordered_json(v) : ordered_json(); }

ordered_json anova_table(const std::vector<Term>& terms, const SequentialFit& fit, std::vector<std::string>& notes) {
  const bool exact = fit.residual_ss <= kExactFit * fit.total_ss;
  const bool testable = fit.residual_df > 0 && fit.total_ss > 0 && !exact;
  if (fit.total_ss == 0)
    notes.push_back("the response is the same in every analysed run: no F or p");
  else if (fit.residual_df == 0)
    notes.push_back("no residual degrees of freedom: no F or p");
  else if (exact)
    notes.push_back("the model fits exactly (residual ~ 0, e.g. identical replicates): no F or p");
  const double mse = testable ? fit.residual_ss / fit.residual_df : 0;
  ordered_json rows = ordered_json::array();
  for (std::size_t t = 0; t < terms.size(); ++t) {
    const TermSS& s = fit.terms[t];
    const bool estimable = s.df > 0;
    const double ms = estimable ? s.ss / s.df : 0;
    const double f = testable && estimable ? ms / mse : 0;
    double p = 0;
    if (testable && estimable) {
      const boost::math::fisher_f_distribution<double> dist(s.df, fit.residual_df);
      p = boost::math::cdf(boost::math::complement(dist, f));
    }
    ordered_json row = {{"source", terms[t].source},
                        {"ss", estimable ? s.ss : 0.0},
                        {"df", s.df},
                        {"ms", nullable(ms, estimable)},
                        {"f", nullable(f, testable && estimable)},
                        {"p", nullable(p, testable && estimable)}};
    if (!estimable) row["note"] = "aliased with earlier terms: not estimable";
    rows.push_back(row);
  }
  rows.push_back({{"source", "residual"},
                  {"ss", fit.residual_ss},
                  {"df", fit.residual_df},
                  {"ms", nullable(fit.residual_ss / std::max(fit.residual_df, 1), fit.residual_df > 0)}});
  rows.push_back({{"source", "total"}, {"ss", fit.total_ss}, {"df", fit.total_df}});
  return rows;
}

ordered_json main_effect(const Coding& f, const std::vector<double>& y) {
  ordered_json e = {{"factor", f.name}, {"unit", f.unit}, {"coding", f.categorical ? "categorical" : "linear"}};
  if (f.categorical) {
    std::vector<double> sum(f.levels.size(), 0);
    std::vector<int> n(f.levels.size(), 0);
    for (std::size_t i = 0; i < y.size(); ++i) {
      sum[f.level_of[i]] += y[i];
      ++n[f.level_of[i]];
    }
    ordered_json levels = ordered_json::array();
    for (std::size_t l = 0; l < f.levels.size(); ++l)
      levels.push_back({{"value", f.levels[l]}, {"mean", sum[l] / n[l]}, {"n", n[l]}});
    e["levels"] = levels;
    e["effect"] = sum.back() / n.back() - sum.front() / n.front();
    return e;
  }
  double mx = 0, my = 0, sxy = 0, sxx = 0;
  const double count = static_cast<double>(y.size());
  for (std::size_t i = 0; i < y.size(); ++i) mx += f.x[i] / count, my += y[i] / count;
  for (std::size_t i = 0; i < y.size(); ++i) sxy += (f.x[i] - mx) * (y[i] - my), sxx += (f.x[i] - mx) * (f.x[i] - mx);
  const auto [lo, hi] = std::minmax_element(f.x.begin(), f.x.end());
  e["slope"] = sxy / sxx;
  e["effect"] = sxy / sxx * (*hi - *lo);
  return e;
}

ordered_json cell_means(const Coding& a, const Coding& b, const std::vector<double>& y) {
  std::map<std::pair<int, int>, std::pair<double, int>> cells;
  for (std::size_t i = 0; i < y.size(); ++i) {
    auto& c = cells[{a.level_of[i], b.level_of[i]}];
    c.first += y[i];
    ++c.second;
  }
  ordered_json out = ordered_json::array();
  for (const auto& [key, c] : cells)
    out.push_back(
        {{"levels", {a.levels[key.first], b.levels[key.second]}}, {"mean", c.first / c.second}, {"n", c.second}});
  return {{"factors", {a.name, b.name}}, {"cells", out}};
}

SequentialFit fit_terms(const std::vector<double>& y, const std::vector<Term>& terms) {
  std::vector<Columns> columns;
  for (const auto& t : terms) columns.push_back(t.columns);
  return sequential_fit(y, columns);
}

std::vector<Term> model_terms(const std::vector<Coding>& f, bool interactions) {
  std::vector<Term> terms;
  for (const auto& c : f) terms.push_back({c.name, c.columns});
  if (interactions)
    for (std::size_t a = 0; a < f.size(); ++a)
      for (std::size_t b = a + 1; b < f.size(); ++b)
        terms.push_back({f[a].name + ":" + f[b].name, products(f[a], f[b])});
  return terms;
}

// ANOVA, main effects and interactions of one numeric response over the analysed runs.
void effects(const Table& t, const std::vector<const json*>& used, const std::vector<double>& y, ordered_json& out) {
  std::vector<Coding> coded;
  std::vector<std::string> notes;
  for (const auto& c : t.factors) {
    std::vector<json> values;
    for (const json* r : used) values.push_back((*r)[c.name]);
    Coding f = code_factor(c, values);
    if (f.levels.size() < 2)
      notes.push_back("factor '" + c.name + "' has one value in the analysed runs: left out");
    else
      coded.push_back(std::move(f));
  }
  std::vector<Term> terms = model_terms(coded, true);
  SequentialFit fit = fit_terms(y, terms);
  std::string model = "main effects + two-factor interactions";
  if (fit.residual_df == 0 && terms.size() > coded.size()) {
    terms = model_terms(coded, false);
    fit = fit_terms(y, terms);
    model =
        "main effects only (two-factor interactions pooled into the residual: with them no residual degrees of freedom "
        "remain)";
  }
  const bool is_balanced = balanced(coded);
  out["model"] = model;
  out["sum_of_squares"] = "sequential (Type I): main effects in factor order, then two-factor interactions";
  out["balanced"] = is_balanced;
  if (!is_balanced) notes.push_back("design not balanced: sequential SS depend on the term order (not Type II/III)");
  out["anova"] = anova_table(terms, fit, notes);
  ordered_json mains = ordered_json::array(), pairs = ordered_json::array();
  for (const auto& f : coded) mains.push_back(main_effect(f, y));
  for (std::size_t a = 0; a < coded.size(); ++a)
    for (std::size_t b = a + 1; b < coded.size(); ++b)
      if (coded[a].categorical && coded[b].categorical) pairs.push_back(cell_means(coded[a], coded[b], y));
  out["main_effects"] = mains;
  out["interactions"] = pairs;
  out["notes"] = notes;
}

ordered_json analyze_response(const Table& t, const Column& resp) {
  ordered_json out = {{"name", resp.name}, {"unit", resp.unit}};
  std::vector<const json*> used;
  std::vector<double> y;
  std::map<std::string, int> excluded;
  bool boolean = false;
  int n_true = 0;
  for (const auto& r : t.rows) {
    const json& v = r[resp.name];
    const std::string status = r["status"].is_string() ? r["status"].get<std::string>() : "?";
    if (status != "ok")
      ++excluded[status];
    else if (v.is_null())
      ++excluded["ok without a value"];
    else {
      boolean = boolean || v.is_boolean();
      n_true += v == true;
      used.push_back(&r);
      if (v.is_number()) y.push_back(v.get<double>());
    }
  }
  out["n_used"] = used.size();
  out["excluded"] = excluded;
  out["treatment"] = "runs that are not ok, or have no value, are excluded";
  if (boolean) {
    out["kind"] = "bool";
    out["fraction_true"] = used.empty() ? ordered_json() : ordered_json(static_cast<double>(n_true) / used.size());
    return out;
  }
  out["kind"] = "number";
  if (used.size() < 2) {
    out["notes"] = {"fewer than 2 succeeded runs: no analysis"};
    return out;
  }
  effects(t, used, y, out);
  return out;
}

bool is_stable(const json& row, bool has_period1) {
  return row["status"] == "ok" && (!has_period1 || row["period1"] == true);
}

ordered_json stable_fraction(const Table& t) {
  const bool has_period1 =
      std::any_of(t.responses.begin(), t.responses.end(), [](const Column& c) { return c.name == "period1"; });
  std::size_t stable = 0;
  for (const auto& r : t.rows) stable += is_stable(r, has_period1);
  ordered_json by_factor = ordered_json::array();
  for (const auto& c : t.factors) {
    std::map<json, std::pair<int, int>> levels;  // value -> (stable, runs)
    for (const auto& r : t.rows) {
      auto& l = levels[r[c.name]];
      l.first += is_stable(r, has_period1);
      ++l.second;
    }
    // Per-level fractions mean something only where levels repeat (not for a Latin hypercube).
    if (std::any_of(levels.begin(), levels.end(), [](const auto& l) { return l.second.second < 2; })) continue;
    ordered_json rows = ordered_json::array();
    for (const auto& [value, l] : levels)
      rows.push_back({{"value", value},
                      {"stable", l.first},
                      {"runs", l.second},
                      {"fraction", static_cast<double>(l.first) / l.second}});
    by_factor.push_back({{"factor", c.name}, {"levels", rows}});
  }
  return {{"definition", has_period1 ? "status ok and period1 true" : "status ok"},
          {"stable", stable},
          {"runs", t.rows.size()},
          {"fraction", t.rows.empty() ? ordered_json() : ordered_json(static_cast<double>(stable) / t.rows.size())},
          {"by_factor", by_factor}};
}

ordered_json fastest_stable(const Table& t, const std::string& speed) {
  ordered_json out = {{"response", speed}, {"run_index", nullptr}};
  if (std::none_of(t.responses.begin(), t.responses.end(), [&](const Column& c) { return c.name == speed; })) {
    out["note"] = "the table has no response named '" + speed + "'";
    return out;
  }
  const bool has_period1 =
      std::any_of(t.responses.begin(), t.responses.end(), [](const Column& c) { return c.name == "period1"; });
  const json* best = nullptr;
  bool any_stable = false;
  for (const auto& r : t.rows) {
    if (!is_stable(r, has_period1)) continue;
    any_stable = true;
    if (r[speed].is_number() && (!best || r[speed].get<double>() > (*best)[speed].get<double>())) best = &r;
  }
  if (!best) {
    out["note"] = any_stable ? "no stable run has a value of '" + speed + "'" : "no run is stable";
    return out;
  }
  ordered_json factors = ordered_json::object(), responses = ordered_json::object();
  for (const auto& c : t.factors) factors[c.name] = (*best)[c.name];
  for (const auto& c : t.responses) responses[c.name] = (*best)[c.name];
  out["run_index"] = best->value("run_index", json());
  out["replicate"] = best->value("replicate", json());
  out["value"] = (*best)[speed];
  out["factors"] = factors;
  out["responses"] = responses;
  return out;
}

ordered_json analyze_table(const spec::Reader& in, const json& results, const std::string& speed) {
  const Table t = read_table(in, results);
  ordered_json counts = ordered_json::object();
  for (const char* s : kStatuses) counts[s] = 0;
  for (const auto& r : t.rows) {
    const std::string s = r["status"].is_string() ? r["status"].get<std::string>() : "?";
    counts[s] = counts.value(s, 0) + 1;
  }
  ordered_json responses = ordered_json::array();
  for (const auto& c : t.responses) responses.push_back(analyze_response(t, c));
  return {{"study", t.study},
          {"hash", t.hash},
          {"runs", t.rows.size()},
          {"status_counts", counts},
          {"responses", responses},
          {"stable_fraction", stable_fraction(t)},
          {"fastest_stable", fastest_stable(t, speed)}};
}

// ---- text ---------------------------------------------------------------------------------

std::string num(const ordered_json& v, const char* format = "%.4g") {
  if (!v.is_number()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v.get<double>());
  return buf;
}

std::string value_text(const ordered_json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

std::string padded(const std::string& s, std::size_t width) {
  return s.size() >= width ? s + " " : s + std::string(width - s.size(), ' ');
}

void anova_text(const ordered_json& anova, std::ostringstream& o) {
  std::size_t width = 10;
  for (const auto& row : anova) width = std::max(width, row["source"].get<std::string>().size() + 2);
  o << "  " << padded("source", width) << padded("SS", 12) << padded("df", 6) << padded("MS", 12) << padded("F", 12)
    << "p\n";
  for (const auto& row : anova)
    o << "  " << padded(row["source"].get<std::string>(), width) << padded(num(row["ss"]), 12)
      << padded(row["df"].dump(), 6) << padded(num(row.value("ms", ordered_json())), 12)
      << padded(num(row.value("f", ordered_json())), 12) << num(row.value("p", ordered_json()), "%.3g")
      << (row.contains("note") ? "   (" + row["note"].get<std::string>() + ")" : "") << "\n";
}

void main_effects_text(const ordered_json& mains, std::ostringstream& o) {
  o << "  main effects (change from lowest to highest factor value):\n";
  for (const auto& e : mains) {
    o << "    " << e["factor"].get<std::string>() << " [" << e["unit"].get<std::string>() << "]: effect "
      << num(e["effect"]);
    if (e.contains("levels")) {
      o << "; mean per level:";
      for (const auto& l : e["levels"]) o << "  " << value_text(l["value"]) << " -> " << num(l["mean"]);
    } else {
      o << "; linear, slope " << num(e["slope"]);
    }
    o << "\n";
  }
}

void response_text(const ordered_json& r, std::ostringstream& o) {
  o << "\nResponse " << r["name"].get<std::string>() << " [" << r["unit"].get<std::string>()
    << "]: " << r["n_used"].dump() << " runs analysed";
  std::string excluded;
  for (const auto& [status, n] : r["excluded"].items())
    excluded += (excluded.empty() ? "" : ", ") + n.dump() + " " + status;
  o << "; excluded: " << (excluded.empty() ? "none" : excluded) << "\n";
  if (r["kind"] == "bool") {
    o << "  fraction true: " << num(r["fraction_true"]) << "\n";
    return;
  }
  if (r.contains("model")) {
    o << "  model: " << r["model"].get<std::string>() << "\n  " << r["sum_of_squares"].get<std::string>() << "; design "
      << (r["balanced"] == true ? "balanced" : "not balanced") << "\n";
    anova_text(r["anova"], o);
    main_effects_text(r["main_effects"], o);
  }
  for (const auto& n : r.value("notes", ordered_json::array())) o << "  note: " << n.get<std::string>() << "\n";
}

}  // namespace

ordered_json analyze(const json& results_json, const std::string& speed_response) {
  return analyze_table(spec::Reader(""), results_json, speed_response);
}

ordered_json analyze_file(const std::string& results_file, const std::string& speed_response) {
  const spec::Reader in(results_file);
  const json results = parse_json_text(in.read_file(results_file, ""), results_file);  // core/json_io.h
  return analyze_table(in, results, speed_response);
}

std::string analysis_text(const ordered_json& a) {
  std::ostringstream o;
  o << "Study '" << a["study"].get<std::string>() << "' (hash " << a["hash"].get<std::string>()
    << "): " << a["runs"].dump() << " runs:";
  std::string counts;
  for (const auto& [status, n] : a["status_counts"].items())
    counts += (counts.empty() ? " " : ", ") + n.dump() + " " + status;
  o << counts;
  o << "\n";
  for (const auto& r : a["responses"]) response_text(r, o);
  const auto& s = a["stable_fraction"];
  o << "\nStable runs (" << s["definition"].get<std::string>() << "): " << s["stable"].dump() << " of "
    << s["runs"].dump() << " (" << num(s["fraction"]) << ")\n";
  const auto& f = a["fastest_stable"];
  if (f["run_index"].is_null()) {
    o << "Fastest stable run: none (" << f["note"].get<std::string>() << ")\n";
  } else {
    o << "Fastest stable run (" << f["response"].get<std::string>() << "): run " << f["run_index"].dump() << ", "
      << f["response"].get<std::string>() << " = " << num(f["value"]) << " at";
    for (const auto& [path, v] : f["factors"].items()) o << " " << path << " = " << value_text(v);
    o << "\n";
  }
  return o.str();
}

}  // namespace sprawl::doe
