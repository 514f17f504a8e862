// Helpers shared by the optimize tests: scratch directories, files, analytic evaluators.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/files.h"

#include "doe/runner.h"
#include "optimize/optimizer.h"
#include "optimize/spec.h"

namespace sprawl::opt::testing {

using sprawl::test::read_file;
using sprawl::test::write_file;
// A scratch directory (tests/common/files.h) named after this test folder.
class ScratchDir : public sprawl::test::ScratchDir {
 public:
  ScratchDir() : sprawl::test::ScratchDir("sprawl_opt") {}
};

inline int count_lines(const std::string& path) {
  const std::string text = read_file(path);
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

// Variables are the paths "x" and "y" (no validator in these tests unless one is given).
inline double x_of(const doe::RunRequest& r) { return r.factors.at("x").get<double>(); }
inline double y_of(const doe::RunRequest& r) { return r.factors.at("y").get<double>(); }

// f = 1 - (x - 0.3)^2 - (y + 0.2)^2: maximum 1 at (0.3, -0.2).
// g = x^2 + y^2 (for the constraint g <= 0.5); s = x + y; stable = x <= 0.1.
inline doe::RunRecord analytic(const doe::RunRequest& r) {
  const double x = x_of(r), y = y_of(r);
  doe::RunRecord rec;
  rec.responses = {{"f", 1 - (x - 0.3) * (x - 0.3) - (y + 0.2) * (y + 0.2)},
                   {"g", x * x + y * y},
                   {"s", x + y},
                   {"stable", x <= 0.1}};
  return rec;
}

// analytic, but fails in two ways in two regions: throws for x > 0.6, says "unstable" for y > 0.5.
inline doe::RunRecord failing(const doe::RunRequest& r) {
  if (x_of(r) > 0.6) throw std::runtime_error("solver diverged");
  doe::RunRecord rec = analytic(r);
  if (y_of(r) > 0.5) {
    rec.status = "unstable";
    rec.failure_reason = "nose_dive";
    rec.responses = nlohmann::ordered_json::object();
  }
  return rec;
}

// The first history row r in [from, to) at which the surrogate's stall rule (surrogate_stall = w,
// optimize/optimizer.cpp run_surrogate) holds for a maximized objective: the best objective of
// the feasible rows before r is not above that of the feasible rows before r - w. `to` if none.
// (The rule also needs r at least w rows into the local third: the caller's `from`.)
inline std::size_t first_stalled_row(const nlohmann::json& rows, std::size_t from, std::size_t to, std::size_t w) {
  std::vector<double> best{-INFINITY};  // best[i]: over rows [0, i)
  for (std::size_t i = 0; i < to && i < rows.size(); ++i) {
    const auto& r = rows[i];
    const bool counts = r["feasible"].get<bool>() && r["objective"].is_number();
    best.push_back(counts ? std::max(best.back(), r["objective"].get<double>()) : best.back());
  }
  for (std::size_t r = std::max(from, w); r < to && r < best.size(); ++r)
    if (!(best[r] > best[r - w])) return r;
  return to;
}

// A spec on the two variables x, y in [-1, 1]^2 maximizing f.
inline nlohmann::json quadratic_spec(const std::string& algorithm, int max_evaluations = 300) {
  return {{"name", "quadratic"},
          {"variables",
           {{{"path", "x"}, {"bounds", {-1.0, 1.0}}, {"unit", "m"}},
            {{"path", "y"}, {"bounds", {-1.0, 1.0}}, {"unit", "m"}}}},
          {"objective", {{"maximize", "f"}}},
          {"algorithm", algorithm},
          {"max_evaluations", max_evaluations},
          {"xtol_rel", 1e-10},
          {"seed", 3}};
}

// Counts evaluator calls per point; thread-safe.
class CountingEvaluator {
 public:
  explicit CountingEvaluator(doe::Evaluator inner = analytic) : inner_(std::move(inner)) {}
  doe::RunRecord operator()(const doe::RunRequest& r) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++calls_[r.factors.dump()];
      ++total_;
    }
    return inner_(r);
  }
  int total() const { return total_; }
  int max_per_point() const {
    std::lock_guard<std::mutex> lock(mutex_);
    int m = 0;
    for (const auto& [k, n] : calls_) m = std::max(m, n);
    return m;
  }
  doe::Evaluator as_evaluator() {
    return [this](const doe::RunRequest& r) { return (*this)(r); };
  }

 private:
  doe::Evaluator inner_;
  mutable std::mutex mutex_;
  std::map<std::string, int> calls_;
  std::atomic<int> total_{0};
};

inline Options quiet_in(const std::string& dir, int jobs = 1) {
  Options o;
  o.jobs = jobs;
  o.quiet = true;
  o.out_dir = dir;
  return o;
}

}  // namespace sprawl::opt::testing
