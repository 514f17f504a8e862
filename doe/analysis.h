// Effects of a study's factors on its responses, from a results table (doe/results.h).
//
// For each numeric response, over the runs that succeeded (status ok and a value; the others
// are excluded and counted by status in "excluded"):
//   - factor coding: a factor is categorical over its distinct levels when every level occurs
//     at least twice among those runs (factorials, fractions, face-centered CCD, Box-Behnken);
//     otherwise (e.g. a Latin hypercube, where every value is new) it enters as a linear
//     regressor with one degree of freedom. A factor with one value there is left out.
//   - model: all main effects, then all two-factor interactions (products of the factors'
//     columns). If that leaves no residual degrees of freedom (an unreplicated factorial), the
//     interactions are pooled into the residual and the model is main effects only.
//   - ANOVA: sequential (Type I) sums of squares, main effects in factor order, then the
//     interactions in pair order (doe/linear_model.h). When the design is balanced (every
//     level of a factor, and every pair of levels of two factors, equally often) this is the
//     same as Type II and Type III, and "balanced" says so; otherwise the order matters and
//     the report says "not balanced". A term with no degrees of freedom left is aliased with
//     earlier terms. F = MS / MS_residual, p from the F distribution (Boost.Math).
//   - main effects: mean response per level (categorical) or the least-squares slope
//     (linear), and "effect" = the change from the lowest to the highest factor value.
//   - interactions: cell means of each pair of categorical factors.
// Bool responses get the fraction of true among the ok runs instead.
//
// Over all runs: the stable fraction (status ok, and period1 true when the table has a
// `period1` response, with the same per factor level for categorical factors), and the fastest
// stable run (largest `speed_response`; a single run, ties to the lowest run_index).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace sprawl::doe {

// Throws InputError if the table lacks columns or rows.
nlohmann::ordered_json analyze(const nlohmann::json& results_json, const std::string& speed_response = "speed");
// Reads and analyzes a results.json file; errors name the file.
nlohmann::ordered_json analyze_file(const std::string& results_file, const std::string& speed_response = "speed");
// The analysis as readable text tables.
std::string analysis_text(const nlohmann::ordered_json& analysis);

}  // namespace sprawl::doe
