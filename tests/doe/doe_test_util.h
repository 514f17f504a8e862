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

#include "common/files.h"

#include "doe/runner.h"
#include "doe/seed.h"

namespace sprawl::doe::testing {

using sprawl::test::read_file;
using sprawl::test::write_file;
// A scratch directory (tests/common/files.h) named after this test folder.
class ScratchDir : public sprawl::test::ScratchDir {
 public:
  ScratchDir() : sprawl::test::ScratchDir("sprawl_doe") {}
};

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
