#include "optimize/floquet.h"

#include "doe/executor.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include <Eigen/Eigenvalues>

#include "core/error.h"

namespace sprawl::opt {

namespace {

// Evaluation k: 0 is P(x0); 2i+1 and 2i+2 are P(x0 +- h_j e_j) for the i-th kept component j.
Eigen::VectorXd evaluation_point(const Eigen::VectorXd& x0, const Eigen::VectorXd& h, const std::vector<int>& kept,
                                 std::size_t k) {
  Eigen::VectorXd x = x0;
  if (k == 0) return x;
  const int j = kept[(k - 1) / 2];
  x[j] += (k % 2 == 1 ? 1.0 : -1.0) * h[j];
  return x;
}

std::string describe(const std::vector<int>& kept, std::size_t k) {
  if (k == 0) return "P(x0)";
  return std::string("P(x0 ") + (k % 2 == 1 ? "+" : "-") + " h e_" + std::to_string(kept[(k - 1) / 2]) + ")";
}

}  // namespace

FloquetResult floquet_multipliers(const StroboscopicMap& map, const Eigen::VectorXd& x0, const Eigen::VectorXd& h,
                                  const std::vector<int>& drop, int jobs) {
  const int n = static_cast<int>(x0.size());
  if (n == 0) throw InputError("", "x0", "empty state");
  if (h.size() != n)
    throw InputError(
        "", "h",
        "got " + std::to_string(h.size()) + " steps, expected one per state component (" + std::to_string(n) + ")");
  if (jobs < 0) throw InputError("", "jobs", "got " + std::to_string(jobs) + ", expected >= 0 (0: one per core)");
  if (!map) throw InputError("", "map", "no map given");
  std::vector<bool> dropped(static_cast<std::size_t>(n), false);
  for (std::size_t i = 0; i < drop.size(); ++i) {
    const int d = drop[i];
    const std::string key = "drop[" + std::to_string(i) + "]";
    if (d < 0 || d >= n)
      throw InputError("", key, "got " + std::to_string(d) + ", expected an index in [0, " + std::to_string(n) + ")");
    if (dropped[static_cast<std::size_t>(d)])
      throw InputError("", key, "index " + std::to_string(d) + " is dropped twice");
    dropped[static_cast<std::size_t>(d)] = true;
  }
  FloquetResult result;
  for (int j = 0; j < n; ++j) {
    if (dropped[static_cast<std::size_t>(j)]) continue;
    if (!std::isfinite(x0[j])) throw InputError("", "x0[" + std::to_string(j) + "]", "not finite");
    if (!(std::isfinite(h[j]) && h[j] > 0))
      throw InputError("", "h[" + std::to_string(j) + "]",
                       "got " + std::to_string(h[j]) + ", expected a finite step > 0");
    result.kept.push_back(j);
  }
  if (result.kept.empty()) throw InputError("", "drop", "every component is dropped; nothing is left to analyse");
  const std::vector<int>& kept = result.kept;
  const int m = static_cast<int>(kept.size());

  // The 2m + 1 map evaluations, each independent.
  const std::size_t count = 2 * kept.size() + 1;
  std::vector<Eigen::VectorXd> images(count);
  std::vector<std::exception_ptr> errors(count);
  doe::parallel_for(count, jobs, [&](std::size_t k) {
    try {
      Eigen::VectorXd y = map(evaluation_point(x0, h, kept, k));
      if (y.size() != n)
        throw std::runtime_error("floquet: " + describe(kept, k) + " returned " + std::to_string(y.size()) +
                                 " components, expected " + std::to_string(n));
      if (!y.allFinite()) throw std::runtime_error("floquet: " + describe(kept, k) + " returned a non-finite value");
      images[k] = std::move(y);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  });
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  result.map_evaluations = static_cast<int>(count);
  result.image = images[0];

  result.jacobian.resize(m, m);
  for (int c = 0; c < m; ++c) {
    const int j = kept[static_cast<std::size_t>(c)];
    const Eigen::VectorXd& plus = images[2 * static_cast<std::size_t>(c) + 1];
    const Eigen::VectorXd& minus = images[2 * static_cast<std::size_t>(c) + 2];
    for (int r = 0; r < m; ++r) {
      const int i = kept[static_cast<std::size_t>(r)];
      result.jacobian(r, c) = (plus[i] - minus[i]) / (2 * h[j]);
    }
  }
  double residual2 = 0;
  for (int j : kept) {
    const double d = (images[0][j] - x0[j]) / h[j];
    residual2 += d * d;
  }
  result.fixed_point_residual = std::sqrt(residual2);

  Eigen::EigenSolver<Eigen::MatrixXd> solver(result.jacobian, /*computeEigenvectors=*/false);
  if (solver.info() != Eigen::Success) throw std::runtime_error("floquet: the eigenvalue iteration did not converge");
  const Eigen::VectorXcd& mu = solver.eigenvalues();
  result.multipliers.assign(mu.data(), mu.data() + mu.size());
  std::sort(result.multipliers.begin(), result.multipliers.end(),
            [](const std::complex<double>& a, const std::complex<double>& b) {
              if (std::abs(a) != std::abs(b)) return std::abs(a) > std::abs(b);
              if (a.real() != b.real()) return a.real() > b.real();
              return a.imag() > b.imag();
            });
  result.max_magnitude = std::abs(result.multipliers.front());
  return result;
}

}  // namespace sprawl::opt
