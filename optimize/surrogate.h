// A surrogate of the evaluations so far that proposes the next point: Gaussian-process models
// of the objective and of feasibility, and constrained expected improvement (the "surrogate"
// phase of SCREEN+<local>, optimize/optimizer.h and optimize/spec.h).
//
// Coordinates are normalized to the unit cube, u_j = (x_j - lo_j) / (hi_j - lo_j).
//
// ---- The two models ----
// Each is a Gaussian process (zero-mean prior on the standardized data: y' = (y - mean) / sd,
// sd = 1 when the data do not vary) with a Matern 5/2 kernel, one length scale per variable
// (ARD), unit signal variance and a nugget (observation noise, relative to the signal):
//   k(a, b) = (1 + sqrt5 r + 5 r^2 / 3) exp(-sqrt5 r),  r^2 = sum_j ((a_j - b_j) / l_j)^2.
// Hyperparameters are chosen by the log marginal likelihood, by coordinate search over fixed
// grids (kLengthScales for each l_j, kNuggets), two sweeps from l = 0.2, nugget = 1e-2: a
// deterministic choice (no random restarts), the same for the same data.
//   objective model: the score (the objective, negated when minimizing) of every point with a
//     value, feasible or not, whatever its status (a nose dive has a speed): the speed is
//     smoother than the stability verdict; a point without a value (the run threw) enters at the
//     lowest score seen, so that the expected improvement does not pull towards what cannot run;
//   feasibility model: h of every point, h <= 0 feasible (Point::h; failed runs h = kFailedH),
//     so the probability of feasibility is PoF(u) = Phi(-mean_h(u) / sd_h(u)).
//
// ---- The proposal ----
// a(u) = EI(u) * PoF(u), EI the expected improvement of the objective model over the best
// feasible score seen (Jones, Schonlau, Welch 1998; the product with PoF: Schonlau, Welch,
// Jones 1998, Gardner et al. 2014); without a feasible point a(u) = PoF(u). EI takes the
// latent mean's spread sd(u) in the global phase; in the local one (local_only) the spread of an
// observation, sqrt(sd(u)^2 + noise variance): the best feasible score is itself one
// observation of a scattering (chaotic) gait, and the next observation is what must beat it
// (measured: with it in both phases, re-sampling the first good cluster crowded out the search
// for better ones, docs/optimize.md). The maximum is
// taken over a deterministic candidate set: a Latin hypercube of kCandidates points (seeded by
// `seed`; every third one with one coordinate, in turn, moved to its lower or upper bound, drawn:
// a box-constrained optimum often lies on a face) and, around each of up to kLocalCentres best
// feasible points (by score, each at least kCentreSeparation from the centres before it),
// kLocalPerCentre points uniform in cubes of half-width 0.01, 0.03 and 0.1 (in turn), clamped to
// the unit cube.
// With local_only (the last kLocalFraction of the surrogate's points, optimizer.cpp) only the
// cubes are candidates: the budget's end goes to the neighbourhood of the best points.
// Candidates within kMinSeparation of a point already evaluated are skipped (a repeat would
// teach the model nothing). The first candidate of largest a(u) wins (candidate order is fixed).
// Everything depends only on the points, their values and `seed`: the same history gives the
// same proposal on every machine that runs the same binary (no threads, no clocks).
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace sprawl::opt {

// An evaluated point as the models see it.
struct SurrogatePoint {
  std::vector<double> u;  // normalized coordinates, each in [0, 1]
  bool ran = false;       // status ok: `score` is known
  double score = 0;       // objective when maximizing, -objective when minimizing
  double h = 0;           // feasibility measure: <= 0 feasible (optimizer.cpp: feasibility_measure)
  bool feasible = false;  // the optimizer's verdict (h <= 0 agrees with it)
};

inline constexpr double kFailedH = 2.0;  // h of a run that failed (the cap of h)
inline constexpr int kCandidates = 2000;
inline constexpr int kLocalCentres = 5;
inline constexpr int kLocalPerCentre = 150;
inline constexpr double kMinSeparation = 1e-4;
inline constexpr double kLocalFraction = 1.0 / 3;  // of the surrogate's points, at its end: local candidates only
inline constexpr double kCentreSeparation = 0.1;   // between the centres of the local cubes (normalized)
// The spec's surrogate_stall at most: a bound on the integer read, checked before the real bound
// (less than the local third's length, optimize/spec.h); chosen, not measured (10 is shipped).
inline constexpr int kMaxStall = 1000;

// The surrogate phase's points before its local third, for `surrogate` = M points: the least n
// with n >= (1 - kLocalFraction) M. Points n = this .. M - 1 are the local third (optimizer.cpp).
inline int local_third_start(int surrogate) {
  return static_cast<int>(std::ceil((1 - kLocalFraction) * static_cast<double>(surrogate)));
}

struct Proposal {
  std::vector<double> u;  // the point, normalized
  double acquisition = 0, ei = 0, pof = 0;
  double objective_mean = 0, objective_sd = 0;  // the objective model's prediction there (score units)
};

// The next point to evaluate, given at least one point. `dims` = number of variables.
// local_only: candidates only around the best feasible points (no Latin hypercube), when there is one.
// cluster >= 0 (with local_only): only around centre `cluster` mod the number of centres (0 = the
// best feasible point's cluster, 1 = the best one kCentreSeparation away from it, ...);
// -1: around every centre at once.
Proposal propose(const std::vector<SurrogatePoint>& points, int dims, std::uint64_t seed, bool local_only = false,
                 int cluster = -1);

// A Gaussian process as above, exposed for the tests: fit on rows of X (normalized) and y.
class GaussianProcess {
 public:
  // Chooses the hyperparameters and factorizes; y may be constant.
  void fit(const std::vector<std::vector<double>>& x, const std::vector<double>& y);
  // Posterior mean and standard deviation (of the latent function, without the nugget), in y's units.
  void predict(const std::vector<double>& u, double& mean, double& sd) const;
  // The same for many points at once (rows of u), into mean and sd (resized).
  void predict(const std::vector<std::vector<double>>& u, std::vector<double>& mean, std::vector<double>& sd) const;
  const std::vector<double>& length_scales() const { return ls_; }
  double nugget() const { return nugget_; }
  // The observation noise in y's units squared: nugget * sd^2.
  double noise_variance() const { return nugget_ * sd_ * sd_; }

  GaussianProcess();
  ~GaussianProcess();
  GaussianProcess(GaussianProcess&&) noexcept;
  GaussianProcess& operator=(GaussianProcess&&) noexcept;

 private:
  struct State;  // the factorized covariance and the weights (Eigen types, in the .cpp)
  std::vector<double> ls_;
  double nugget_ = 1e-2;
  double mean_ = 0, sd_ = 1;
  std::unique_ptr<State> state_;
};

}  // namespace sprawl::opt
