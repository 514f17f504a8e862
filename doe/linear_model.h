// Sequential (Type I) sums of squares of a linear model with an intercept.
//
// Each term is a group of columns (a categorical factor's indicator columns, a numeric
// factor's values, the products that make an interaction). Terms enter in the given order;
// modified Gram-Schmidt with one re-orthogonalization pass ("twice is enough") projects each
// new column off the intercept and every column accepted before it. A column that leaves less
// than kCollinear of its length is a combination of earlier ones: it adds no degree of freedom
// (e.g. an interaction aliased with a main effect in a fraction). A term's SS is the squared
// length of the response's projection on its accepted columns, so the SS of all terms and the
// residual add up to the total exactly as in the textbook decomposition.
#pragma once

#include <vector>

namespace sprawl::doe {

constexpr double kCollinear = 1e-9;

using Columns = std::vector<std::vector<double>>;  // each column has one value per observation

struct TermSS {
  double ss = 0;
  int df = 0;
};

struct SequentialFit {
  std::vector<TermSS> terms;  // in the order given
  double residual_ss = 0;
  int residual_df = 0;
  double total_ss = 0;  // about the mean
  int total_df = 0;
};

SequentialFit sequential_fit(const std::vector<double>& y, const std::vector<Columns>& terms);

}  // namespace sprawl::doe
