// Internal to doe/: the "design" object of a study turned into design points (factor values).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "doe/spec_reader.h"
#include "doe/study.h"

namespace sprawl::doe {

struct BuiltDesign {
  std::vector<std::vector<nlohmann::json>> points;  // one value per factor
  nlohmann::ordered_json summary;                   // type, points, and per type what a user must know
  nlohmann::json normalized;                        // the design object with defaults filled in
  std::string matrix_bytes;                         // a matrix design's CSV, for the study hash
};

// Throws InputError naming "design.<key>" (or the factor) when the design cannot be built.
BuiltDesign build_design(const spec::Reader& in, const nlohmann::json& design, const std::vector<Factor>& factors,
                         std::uint64_t study_seed);

}  // namespace sprawl::doe
