#include "doe/linear_model.h"

#include <cmath>

namespace sprawl::doe {

namespace {

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

void subtract(std::vector<double>& v, double c, const std::vector<double>& q) {
  for (std::size_t i = 0; i < v.size(); ++i) v[i] -= c * q[i];
}

// Makes v a unit vector orthogonal to the basis; false if it lies (numerically) in its span.
bool orthonormalize(std::vector<double>& v, const Columns& basis) {
  const double length = std::sqrt(dot(v, v));
  if (length == 0) return false;
  for (int pass = 0; pass < 2; ++pass)
    for (const auto& q : basis) subtract(v, dot(q, v), q);
  const double rest = std::sqrt(dot(v, v));
  if (rest <= kCollinear * length) return false;
  for (double& x : v) x /= rest;
  return true;
}

}  // namespace

SequentialFit sequential_fit(const std::vector<double>& y, const std::vector<Columns>& terms) {
  const std::size_t n = y.size();
  Columns basis{std::vector<double>(n, 1.0 / std::sqrt(static_cast<double>(n)))};
  std::vector<double> r = y;  // what the terms so far leave unexplained
  subtract(r, dot(basis[0], r), basis[0]);
  SequentialFit fit;
  fit.total_ss = dot(r, r);
  fit.total_df = static_cast<int>(n) - 1;
  for (const auto& columns : terms) {
    TermSS t;
    for (std::vector<double> v : columns) {
      if (!orthonormalize(v, basis)) continue;
      const double c = dot(v, r);
      subtract(r, c, v);
      t.ss += c * c;
      ++t.df;
      basis.push_back(std::move(v));
    }
    fit.terms.push_back(t);
  }
  fit.residual_ss = dot(r, r);
  fit.residual_df = static_cast<int>(n) - static_cast<int>(basis.size());
  return fit;
}

}  // namespace sprawl::doe
