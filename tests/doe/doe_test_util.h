// Helpers shared by the doe tests: scratch directories, files, and an analytic evaluator.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "doe/runner.h"
#include "doe/seed.h"

namespace sprawl::doe::testing {

// A fresh directory under the system temp dir, removed with everything in it at scope exit.
class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "sprawl_doe_XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }
  std::string str() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// speed = 1 - (x - 0.3)^2 - (y + 0.1)^2 + noise, noise uniform in [-0.005, 0.005) from the run's
// seed; period1 = speed > 0.5. Factors "x" and "y" are the paths "legs.intersection.x" and
// "legs.intersection.z"; any other factor is ignored (an inert factor).
constexpr const char* kPathX = "legs.intersection.x";
constexpr const char* kPathY = "legs.intersection.z";

inline double seed_noise(std::uint64_t seed) { return 0.01 * (SplitMix64(seed).uniform() - 0.5); }

inline RunRecord analytic(const RunRequest& r) {
  const double x = r.factors[kPathX].get<double>(), y = r.factors[kPathY].get<double>();
  const double speed = 1 - (x - 0.3) * (x - 0.3) - (y + 0.1) * (y + 0.1) + seed_noise(r.seed);
  RunRecord rec;
  rec.responses = {{"speed", speed}, {"period1", speed > 0.5}};
  return rec;
}

// A study on the analytic evaluator: x in 5 levels on [-1, 1], y in 4 levels on [-0.6, 0.6].
inline nlohmann::json analytic_study(int replicates = 2) {
  return {{"name", "analytic"},
          {"factors",
           {{{"path", kPathX}, {"unit", "m"}, {"range", {-1.0, 1.0}}, {"count", 5}},
            {{"path", kPathY}, {"unit", "m"}, {"range", {-0.6, 0.6}}, {"count", 4}}}},
          {"design", {{"type", "full_factorial"}}},
          {"replicates", replicates},
          {"seed", 7},
          {"responses", {"speed", "period1"}},
          {"simulation", {{"duration", 3.0}}}};
}

}  // namespace sprawl::doe::testing
