#include "doe/study_design.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "doe/csv.h"
#include "doe/designs.h"

namespace sprawl::doe {

namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using spec::child;
using spec::item;

// Decorrelates the Latin hypercube stream from the run seeds, which start at the same seed.
constexpr std::uint64_t kLatinHypercubeStream = 0xD1B54A32D192ED03ULL;

void require_continuous(const spec::Reader& in, const std::vector<Factor>& factors, const std::string& type) {
  for (std::size_t j = 0; j < factors.size(); ++j)
    if (!factors[j].continuous)
      in.fail(child(item("factors", j), "type"),
              "factor '" + factors[j].path + "' is discrete; a " + type +
                  " design needs values between the levels, so every factor must be continuous");
}

// Maps coded points (-1 low, 0 center, +1 high, beyond for axial points) to factor values.
std::vector<std::vector<json>> decode(const CodedMatrix& coded, const std::vector<Factor>& factors) {
  std::vector<std::vector<json>> points;
  for (const auto& row : coded) {
    std::vector<json> point;
    for (std::size_t j = 0; j < factors.size(); ++j) point.push_back(factors[j].value_at((row[j] + 1) / 2));
    points.push_back(point);
  }
  return points;
}

BuiltDesign full(const spec::Reader& in, const json& d, const std::vector<Factor>& factors) {
  in.only_keys(d, "design", {"type"});
  std::vector<int> counts;
  std::size_t n = 1;
  for (const auto& f : factors) {
    counts.push_back(static_cast<int>(f.levels.size()));
    n *= f.levels.size();
    if (n > kMaxRuns)
      in.fail("design.type", "a full factorial of these factors has more than " + std::to_string(kMaxRuns) +
                                 " points; use a fraction, a Latin hypercube or fewer levels");
  }
  BuiltDesign b;
  for (const auto& index : full_factorial(counts)) {
    std::vector<json> point;
    for (std::size_t j = 0; j < factors.size(); ++j) point.push_back(factors[j].levels[index[j]]);
    b.points.push_back(point);
  }
  b.summary = {{"type", "full_factorial"}, {"points", b.points.size()}, {"levels", counts}};
  b.normalized = {{"type", "full_factorial"}};
  return b;
}

// A two-level factor's low and high value: the interval ends, or a discrete factor's two levels.
std::pair<json, json> two_levels(const spec::Reader& in, const std::vector<Factor>& factors, std::size_t j) {
  const Factor& f = factors[j];
  if (f.continuous) return {f.value_at(0), f.value_at(1)};
  if (f.levels.size() != 2)
    in.fail(child(item("factors", j), "levels"),
            "got " + std::to_string(f.levels.size()) + " levels of discrete factor '" + f.path +
                "', expected exactly 2 for a two-level fractional factorial (the first is low)");
  return {f.levels[0], f.levels[1]};
}

ordered_json fraction_summary(const FractionalFactorial& ff, const std::vector<Factor>& factors) {
  ordered_json letters = ordered_json::object();
  for (std::size_t j = 0; j < factors.size(); ++j) letters[factor_letter(static_cast<int>(j))] = factors[j].path;
  std::string relation;
  for (const auto& w : ff.defining_relation) relation += (relation.empty() ? "" : "=") + w;
  ordered_json aliases = ordered_json::object();
  for (const auto& [effect, aliased] : ff.aliases) aliases[effect] = aliased;
  ordered_json s = {{"type", "fractional_factorial"},
                    {"points", ff.matrix.size()},
                    {"letters", letters},
                    {"generators", ff.generators},
                    {"defining_relation", relation}};
  // A resolution-3+ request that only a full factorial satisfies has no defining words.
  s["resolution"] = ff.resolution == 0 ? ordered_json("full") : ordered_json(ff.resolution);
  s["word_length_pattern"] = ff.word_length_pattern;
  if (ff.generators.size() > static_cast<std::size_t>(kListAllWords))
    s["defining_relation_note"] = "only the words of up to 4 letters are listed; word_length_pattern counts all";
  s["aliases"] = aliases;
  s["aliases_note"] = "each main effect and two-factor interaction with its aliases of order <= 3";
  return s;
}

BuiltDesign fractional(const spec::Reader& in, const json& d, const std::vector<Factor>& factors) {
  in.only_keys(d, "design", {"type", "generators", "resolution"});
  if (d.contains("generators") == d.contains("resolution"))
    in.fail("design", "give either \"generators\" (e.g. [\"D=AB\"]) or \"resolution\" (e.g. 4), not both or neither");
  const int k = static_cast<int>(factors.size());
  FractionalFactorial ff;
  BuiltDesign b;
  if (d.contains("generators")) {
    std::vector<std::string> gens;
    const json& list = in.array(d["generators"], "design.generators");
    for (std::size_t i = 0; i < list.size(); ++i) gens.push_back(in.string(list[i], item("design.generators", i)));
    try {
      ff = fractional_factorial(k, gens);
    } catch (const std::invalid_argument& e) {
      in.fail("design.generators", e.what());
    }
    b.normalized = {{"type", "fractional_factorial"}, {"generators", gens}};
  } else {
    const long long r = in.integer(d["resolution"], "design.resolution", 3);
    try {
      ff = fractional_factorial_with_resolution(k, static_cast<int>(r));
    } catch (const std::invalid_argument& e) {
      in.fail("design.resolution", e.what());
    }
    b.normalized = {{"type", "fractional_factorial"}, {"resolution", r}};
  }
  std::vector<std::pair<json, json>> lowhigh;
  for (std::size_t j = 0; j < factors.size(); ++j) lowhigh.push_back(two_levels(in, factors, j));
  for (const auto& row : ff.matrix) {
    std::vector<json> point;
    for (std::size_t j = 0; j < factors.size(); ++j) point.push_back(row[j] < 0 ? lowhigh[j].first : lowhigh[j].second);
    b.points.push_back(point);
  }
  b.summary = fraction_summary(ff, factors);
  return b;
}

BuiltDesign latin(const spec::Reader& in, const json& d, const std::vector<Factor>& factors, std::uint64_t study_seed) {
  in.only_keys(d, "design", {"type", "samples", "seed", "centered"});
  in.require(d, "design", "samples");
  require_continuous(in, factors, "latin_hypercube");
  const long long n = in.integer(d["samples"], "design.samples", 2);
  if (static_cast<std::size_t>(n) > kMaxRuns)
    in.expected("design.samples", d["samples"], "at most " + std::to_string(kMaxRuns));
  const std::uint64_t seed = d.contains("seed") ? in.unsigned_integer(d["seed"], "design.seed") : study_seed;
  const bool centered = d.contains("centered") && in.boolean(d["centered"], "design.centered");
  const CodedMatrix u =
      latin_hypercube(static_cast<int>(n), static_cast<int>(factors.size()), seed ^ kLatinHypercubeStream, centered);
  BuiltDesign b;
  for (const auto& row : u) {
    std::vector<json> point;
    for (std::size_t j = 0; j < factors.size(); ++j) point.push_back(factors[j].value_at(row[j]));
    b.points.push_back(point);
  }
  b.summary = {{"type", "latin_hypercube"}, {"points", b.points.size()}, {"seed", seed}, {"centered", centered}};
  b.normalized = {{"type", "latin_hypercube"}, {"samples", n}, {"seed", seed}, {"centered", centered}};
  return b;
}

int center_points(const spec::Reader& in, const json& d) {
  return d.contains("center_points") ? static_cast<int>(in.integer(d["center_points"], "design.center_points", 0)) : 1;
}

double ccd_alpha(const spec::Reader& in, const json& d, int k) {
  if (!d.contains("alpha")) return 1.0;
  const json& a = d["alpha"];
  if (a == "face") return 1.0;
  if (a == "rotatable") return rotatable_alpha(k);
  if (!a.is_number() || !(a.get<double>() > 0))
    in.expected("design.alpha", a, "\"face\", \"rotatable\" or a number > 0");
  return a.get<double>();
}

BuiltDesign composite(const spec::Reader& in, const json& d, const std::vector<Factor>& factors) {
  in.only_keys(d, "design", {"type", "alpha", "allow_outside", "center_points"});
  require_continuous(in, factors, "central_composite");
  const int k = static_cast<int>(factors.size());
  if (k < 2 || k > 19)
    in.fail("factors",
            "a central composite design takes 2 to 19 factors (2^k factorial core), got " + std::to_string(k));
  const double alpha = ccd_alpha(in, d, k);
  const bool outside = d.contains("allow_outside") && in.boolean(d["allow_outside"], "design.allow_outside");
  if (alpha > 1 && !outside)
    in.fail("design.alpha", "axial points at alpha = " + json(alpha).dump() +
                                " lie outside the factors' ranges; set \"allow_outside\": true or use \"face\"");
  const int centers = center_points(in, d);
  BuiltDesign b;
  b.points = decode(central_composite(k, alpha, centers), factors);
  b.summary = {{"type", "central_composite"}, {"points", b.points.size()}, {"alpha", alpha},
               {"factorial_points", 1 << k},  {"axial_points", 2 * k},     {"center_points", centers}};
  b.normalized = {{"type", "central_composite"},
                  {"alpha", d.value("alpha", json("face"))},
                  {"allow_outside", outside},
                  {"center_points", centers}};
  return b;
}

BuiltDesign behnken(const spec::Reader& in, const json& d, const std::vector<Factor>& factors) {
  in.only_keys(d, "design", {"type", "center_points"});
  require_continuous(in, factors, "box_behnken");
  if (factors.size() < 3)
    in.fail("factors", "a Box-Behnken design needs at least 3 factors, got " + std::to_string(factors.size()));
  const int centers = center_points(in, d);
  BuiltDesign b;
  b.points = decode(box_behnken(static_cast<int>(factors.size()), centers), factors);
  b.summary = {{"type", "box_behnken"}, {"points", b.points.size()}, {"center_points", centers}};
  b.normalized = {{"type", "box_behnken"}, {"center_points", centers}};
  return b;
}

// One CSV field as a value of factor f, checked against its interval or levels.
json matrix_value(const spec::Reader& csv, const std::string& key, const std::string& field, const Factor& f) {
  if (f.numeric()) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(field.c_str(), &end);
    if (field.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) csv.expected(key, field, "a number");
    for (const auto& level : f.levels)
      if (level.get<double>() == v) return level;
    if (!f.continuous) csv.expected(key, field, "one of the levels of discrete factor '" + f.path + "'");
    if (v < f.lo || v > f.hi)
      csv.expected(key, field,
                   "a value in the factor's interval [" + json(f.lo).dump() + ", " + json(f.hi).dump() + "]");
    return v;
  }
  for (const auto& level : f.levels)
    if ((level.is_string() && level.get<std::string>() == field) || (level.is_boolean() && level.dump() == field))
      return level;
  csv.expected(key, field, "one of the levels of factor '" + f.path + "'");
}

// Column of each factor in the CSV header; every factor exactly once, nothing else.
std::vector<std::size_t> matrix_columns(const spec::Reader& csv, const CsvTable& t,
                                        const std::vector<Factor>& factors) {
  std::vector<std::size_t> column(factors.size(), t.header.size());
  for (std::size_t c = 0; c < t.header.size(); ++c) {
    std::size_t j = 0;
    while (j < factors.size() && factors[j].path != t.header[c]) ++j;
    if (j == factors.size()) csv.fail("header", "column '" + t.header[c] + "' is not a factor path of the study");
    if (column[j] != t.header.size()) csv.fail("header", "column '" + t.header[c] + "' appears twice");
    column[j] = c;
  }
  for (std::size_t j = 0; j < factors.size(); ++j)
    if (column[j] == t.header.size()) csv.fail("header", "no column for factor '" + factors[j].path + "'");
  return column;
}

BuiltDesign matrix(const spec::Reader& in, const json& d, const std::vector<Factor>& factors) {
  in.only_keys(d, "design", {"type", "csv"});
  in.require(d, "design", "csv");
  const std::string written = in.string(d["csv"], "design.csv");
  const std::string path = in.resolve(written);
  BuiltDesign b;
  b.matrix_bytes = in.read_file(path, "design.csv");
  const spec::Reader csv(path);
  const CsvTable t = parse_csv(b.matrix_bytes, path);
  if (t.header.empty() || t.rows.empty()) in.fail("design.csv", "'" + path + "' has no header and data rows");
  if (t.rows.size() > kMaxRuns) in.fail("design.csv", "more than " + std::to_string(kMaxRuns) + " rows");
  const std::vector<std::size_t> column = matrix_columns(csv, t, factors);
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    std::vector<json> point;
    for (std::size_t j = 0; j < factors.size(); ++j) {
      const std::string key = "line " + std::to_string(t.row_lines[r]) + ", column " + factors[j].path;
      point.push_back(matrix_value(csv, key, t.rows[r][column[j]], factors[j]));
    }
    b.points.push_back(point);
  }
  b.summary = {{"type", "matrix"}, {"points", b.points.size()}, {"csv", written}};
  b.normalized = {{"type", "matrix"}, {"csv", written}};
  return b;
}

}  // namespace

BuiltDesign build_design(const spec::Reader& in, const json& design, const std::vector<Factor>& factors,
                         std::uint64_t study_seed) {
  in.object(design, "design");
  in.require(design, "design", "type");
  const std::string type = in.string(design["type"], "design.type");
  if (type == "full_factorial") return full(in, design, factors);
  if (type == "fractional_factorial") return fractional(in, design, factors);
  if (type == "latin_hypercube") return latin(in, design, factors, study_seed);
  if (type == "central_composite") return composite(in, design, factors);
  if (type == "box_behnken") return behnken(in, design, factors);
  if (type == "matrix") return matrix(in, design, factors);
  in.expected("design.type", design["type"],
              "one of full_factorial, fractional_factorial, latin_hypercube, central_composite, box_behnken, matrix");
}

}  // namespace sprawl::doe
