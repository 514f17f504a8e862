// Floquet multipliers of a stroboscopic map (optimize/floquet.h), on the forced damped linear
// oscillator x'' + 2 zeta w x' + w^2 x = F cos(2 pi t / T), whose period-T map is affine with
// multipliers exp(lambda T), lambda = -zeta w +- i w sqrt(1 - zeta^2).
#include <cmath>
#include <complex>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/errors.h"
#include "core/error.h"
#include "optimize/floquet.h"

namespace sprawl::opt {
namespace {

using Eigen::Vector2d;
using Eigen::VectorXd;
using ::testing::StartsWith;

struct Oscillator {
  double zeta, w, force, period;

  Vector2d rate(double t, const Vector2d& z) const {
    return {z[1], force * std::cos(2 * M_PI * t / period) - 2 * zeta * w * z[1] - w * w * z[0]};
  }
  // One period by classical RK4 with 2000 steps (w dt ~ 4e-3: global error ~ 1e-11).
  Vector2d period_map(const Vector2d& z0) const {
    const int steps = 2000;
    const double dt = period / steps;
    Vector2d z = z0;
    for (int k = 0; k < steps; ++k) {
      const double t = k * dt;
      const Vector2d k1 = rate(t, z), k2 = rate(t + dt / 2, z + dt / 2 * k1), k3 = rate(t + dt / 2, z + dt / 2 * k2),
                     k4 = rate(t + dt, z + dt * k3);
      z += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return z;
  }
  // The periodic orbit's point at t = 0: z* = (I - Phi)^-1 b for the affine map z -> Phi z + b.
  Vector2d fixed_point() const {
    const Vector2d b = period_map(Vector2d::Zero());
    Eigen::Matrix2d phi;
    phi.col(0) = period_map(Vector2d(1, 0)) - b;
    phi.col(1) = period_map(Vector2d(0, 1)) - b;
    return (Eigen::Matrix2d::Identity() - phi).lu().solve(b);
  }
  // exp(lambda T) and its conjugate, positive imaginary part first (the sort order of ties).
  std::vector<std::complex<double>> expected() const {
    const std::complex<double> lambda(-zeta * w, w * std::sqrt(1 - zeta * zeta));
    std::complex<double> mu = std::exp(lambda * period);
    if (mu.imag() < 0) mu = std::conj(mu);
    return {mu, std::conj(mu)};
  }
  StroboscopicMap map() const {
    return [this](const VectorXd& x) -> VectorXd { return period_map(Vector2d(x[0], x[1])); };
  }
};

void expect_multipliers(const FloquetResult& r, const std::vector<std::complex<double>>& expected, double tol) {
  ASSERT_EQ(r.multipliers.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(r.multipliers[i].real(), expected[i].real(), tol) << i;
    EXPECT_NEAR(r.multipliers[i].imag(), expected[i].imag(), tol) << i;
  }
}

TEST(Floquet, DampedOscillatorMultipliersAreExpLambdaT) {
  const Oscillator osc{0.1, 2 * M_PI * 1.3, 0.5, 1.0};
  const Vector2d x0 = osc.fixed_point();
  const FloquetResult r = floquet_multipliers(osc.map(), x0, Vector2d(1e-3, 1e-3));
  expect_multipliers(r, osc.expected(), 1e-6);
  EXPECT_NEAR(r.max_magnitude, std::exp(-osc.zeta * osc.w * osc.period), 1e-6);
  EXPECT_LT(r.max_magnitude, 1.0);  // stable
  EXPECT_LT(r.fixed_point_residual, 1e-6);
  EXPECT_EQ(r.map_evaluations, 5);
  EXPECT_EQ(r.kept, (std::vector<int>{0, 1}));
  EXPECT_EQ(r.jacobian.rows(), 2);
  EXPECT_NEAR((r.image - x0).norm(), 0, 1e-9);
}

TEST(Floquet, NegativeDampingIsUnstable) {
  const Oscillator osc{-0.05, 2 * M_PI * 0.8, 0.3, 1.0};
  const FloquetResult r = floquet_multipliers(osc.map(), osc.fixed_point(), Vector2d(1e-3, 1e-3));
  expect_multipliers(r, osc.expected(), 1e-6);
  EXPECT_NEAR(r.max_magnitude, std::exp(0.05 * osc.w * osc.period), 1e-6);
  EXPECT_GT(r.max_magnitude, 1.0);
}

TEST(Floquet, OverdampedMultipliersAreRealAndSortedByMagnitude) {
  const double zeta = 1.5, w = 3.0, period = 0.5;
  const Oscillator osc{zeta, w, 0.0, period};
  const FloquetResult r = floquet_multipliers(osc.map(), Vector2d::Zero(), Vector2d(1e-3, 1e-3));
  const double root = std::sqrt(zeta * zeta - 1);
  const std::vector<std::complex<double>> expected = {std::exp((-zeta + root) * w * period),
                                                      std::exp((-zeta - root) * w * period)};
  expect_multipliers(r, expected, 1e-8);
  EXPECT_GT(std::abs(r.multipliers[0]), std::abs(r.multipliers[1]));
}

// A third component c that the dynamics of (x, v) ignore, like the forward position of a runner:
// c -> c + 0.3 + 0.1 x. It adds a multiplier of exactly 1, which dropping it removes.
StroboscopicMap with_neutral(const Oscillator& osc) {
  return [&osc](const VectorXd& s) -> VectorXd {
    const Vector2d z = osc.period_map(Vector2d(s[0], s[1]));
    VectorXd out(3);
    out << z[0], z[1], s[2] + 0.3 + 0.1 * s[0];
    return out;
  };
}

TEST(Floquet, NeutralDirectionGivesUnitMultiplierAndDroppingItRemovesIt) {
  const Oscillator osc{0.2, 2 * M_PI, 1.0, 1.0};
  const Vector2d z = osc.fixed_point();
  VectorXd x0(3);
  x0 << z[0], z[1], 5.0;
  const VectorXd h = VectorXd::Constant(3, 1e-3);

  const FloquetResult all = floquet_multipliers(with_neutral(osc), x0, h);
  ASSERT_EQ(all.multipliers.size(), 3u);
  EXPECT_NEAR(all.multipliers[0].real(), 1.0, 1e-9);  // the largest: the others are damped
  EXPECT_EQ(all.multipliers[0].imag(), 0.0);
  EXPECT_NEAR(all.max_magnitude, 1.0, 1e-9);
  // The neutral component drifts by 0.3 per period: x0 is not a fixed point in it.
  EXPECT_GT(all.fixed_point_residual, 100);

  const FloquetResult kept = floquet_multipliers(with_neutral(osc), x0, h, {2});
  EXPECT_EQ(kept.kept, (std::vector<int>{0, 1}));
  EXPECT_EQ(kept.map_evaluations, 5);
  expect_multipliers(kept, osc.expected(), 1e-6);
  EXPECT_LT(kept.max_magnitude, 1.0);
  EXPECT_LT(kept.fixed_point_residual, 1e-6);
}

TEST(Floquet, ParallelEvaluationsGiveTheSameResult) {
  const Oscillator osc{0.2, 2 * M_PI, 1.0, 1.0};
  const Vector2d z = osc.fixed_point();
  VectorXd x0(3);
  x0 << z[0], z[1], 5.0;
  const VectorXd h = VectorXd::Constant(3, 1e-3);
  const FloquetResult serial = floquet_multipliers(with_neutral(osc), x0, h, {2}, 1);
  const FloquetResult parallel = floquet_multipliers(with_neutral(osc), x0, h, {2}, 2);
  EXPECT_EQ(serial.jacobian, parallel.jacobian);
  EXPECT_EQ(serial.multipliers, parallel.multipliers);
  EXPECT_EQ(serial.fixed_point_residual, parallel.fixed_point_residual);
}

TEST(Floquet, ResidualReportsAPointOffTheOrbit) {
  const Oscillator osc{0.1, 2 * M_PI * 1.3, 0.5, 1.0};
  const Vector2d off = osc.fixed_point() + Vector2d(0.05, 0);
  const FloquetResult r = floquet_multipliers(osc.map(), off, Vector2d(1e-3, 1e-3));
  EXPECT_GT(r.fixed_point_residual, 1.0);
  expect_multipliers(r, osc.expected(), 1e-6);  // the map is affine: J is the same everywhere
}

TEST(Floquet, BadArgumentsAreInputErrors) {
  const Oscillator osc{0.1, 2 * M_PI, 0.5, 1.0};
  const Vector2d x0 = Vector2d::Zero();
  const Vector2d h(1e-3, 1e-3);
  const auto message_of = [&](const VectorXd& x, const VectorXd& steps, const std::vector<int>& drop, int jobs) {
    return test::error_of([&] { floquet_multipliers(osc.map(), x, steps, drop, jobs); });
  };
  // The arguments are not a file: the message starts with the key it names.
  const auto names = [](const std::string& key) { return StartsWith("key '" + key + "': "); };
  EXPECT_THAT(message_of(x0, VectorXd::Constant(3, 1e-3), {}, 1), names("h"));
  EXPECT_THAT(message_of(x0, Vector2d(1e-3, 0), {}, 1), names("h[1]"));
  EXPECT_THAT(message_of(x0, Vector2d(-1e-3, 1e-3), {}, 1), names("h[0]"));
  EXPECT_THAT(message_of(x0, Vector2d(1e-3, std::nan("")), {}, 1), names("h[1]"));
  EXPECT_THAT(message_of(x0, h, {2}, 1), names("drop[0]"));
  EXPECT_THAT(message_of(x0, h, {-1}, 1), names("drop[0]"));
  EXPECT_THAT(message_of(x0, h, {1, 1}, 1), names("drop[1]"));
  EXPECT_THAT(message_of(x0, h, {0, 1}, 1), names("drop"));
  EXPECT_THAT(message_of(x0, h, {}, -1), names("jobs"));
  EXPECT_THAT(message_of(VectorXd(), VectorXd(), {}, 1), names("x0"));
  // A dropped component's step is not used, so it may be 0.
  EXPECT_EQ(message_of(x0, Vector2d(1e-3, 0), {1}, 1), "(no error)");
}

TEST(Floquet, MapFailuresPropagate) {
  const Vector2d x0 = Vector2d::Zero(), h(1e-3, 1e-3);
  const StroboscopicMap wrong_size = [](const VectorXd&) -> VectorXd { return VectorXd::Zero(3); };
  EXPECT_THROW(floquet_multipliers(wrong_size, x0, h), std::runtime_error);
  const StroboscopicMap nonfinite = [](const VectorXd& x) -> VectorXd {
    VectorXd y = x;
    if (x[1] < 0) y[0] = std::nan("");
    return y;
  };
  try {
    floquet_multipliers(nonfinite, x0, h, {}, 2);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("P(x0 - h e_1)"), std::string::npos) << e.what();
  }
  const StroboscopicMap throws = [](const VectorXd&) -> VectorXd { throw std::logic_error("robot fell"); };
  EXPECT_THROW(floquet_multipliers(throws, x0, h, {}, 2), std::logic_error);
}

}  // namespace
}  // namespace sprawl::opt
