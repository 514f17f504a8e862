#include "optimize/surrogate.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "doe/designs.h"
#include "doe/seed.h"

namespace sprawl::opt {

namespace {

// Grids of the hyperparameter search (normalized coordinates; nugget relative to the unit signal
// variance of the standardized data). Chosen to span a feature of 3 % of the box to one larger
// than the box, and data from nearly exact to mostly noise.
constexpr double kLengthScales[] = {0.03, 0.05, 0.08, 0.12, 0.2, 0.3, 0.5, 0.8, 1.3};
constexpr double kNuggets[] = {1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3};
constexpr int kSweeps = 2;
const double kSqrt5 = std::sqrt(5.0);

double matern52(const double* a, const double* b, const std::vector<double>& ls) {
  double r2 = 0;
  for (std::size_t j = 0; j < ls.size(); ++j) {
    const double t = (a[j] - b[j]) / ls[j];
    r2 += t * t;
  }
  const double r = std::sqrt(r2);
  return (1 + kSqrt5 * r + 5.0 / 3.0 * r2) * std::exp(-kSqrt5 * r);
}

// The squared Euclidean distance of two points of the same dimension (normalized coordinates).
double squared_distance(const std::vector<double>& a, const std::vector<double>& b) {
  double d2 = 0;
  for (std::size_t j = 0; j < a.size(); ++j) d2 += (a[j] - b[j]) * (a[j] - b[j]);
  return d2;
}

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

RowMatrix to_matrix(const std::vector<std::vector<double>>& x) {
  const Eigen::Index n = static_cast<Eigen::Index>(x.size());
  const Eigen::Index d = n ? static_cast<Eigen::Index>(x[0].size()) : 0;
  RowMatrix m(n, d);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < d; ++j) m(i, j) = x[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
  return m;
}

Eigen::MatrixXd covariance(const RowMatrix& x, const std::vector<double>& ls, double nugget) {
  const Eigen::Index n = x.rows();
  Eigen::MatrixXd k(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    k(i, i) = 1 + nugget;
    for (Eigen::Index j = 0; j < i; ++j) k(i, j) = k(j, i) = matern52(x.row(i).data(), x.row(j).data(), ls);
  }
  return k;
}

// Log marginal likelihood of standardized y (without the constant); -inf when K is not positive definite.
double log_likelihood(const RowMatrix& x, const Eigen::VectorXd& y, const std::vector<double>& ls, double nugget) {
  Eigen::LLT<Eigen::MatrixXd> llt(covariance(x, ls, nugget));
  if (llt.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
  const Eigen::VectorXd alpha = llt.solve(y);
  double logdet = 0;
  for (Eigen::Index i = 0; i < y.size(); ++i) logdet += std::log(llt.matrixL()(i, i));
  return -0.5 * y.dot(alpha) - logdet;
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
double normal_pdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2 * 3.14159265358979323846); }

}  // namespace

struct GaussianProcess::State {
  RowMatrix x;
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd alpha;
};

GaussianProcess::GaussianProcess() = default;
GaussianProcess::~GaussianProcess() = default;
GaussianProcess::GaussianProcess(GaussianProcess&&) noexcept = default;
GaussianProcess& GaussianProcess::operator=(GaussianProcess&&) noexcept = default;

void GaussianProcess::fit(const std::vector<std::vector<double>>& x, const std::vector<double>& y) {
  if (x.empty() || x.size() != y.size()) throw std::invalid_argument("GaussianProcess::fit: no data or sizes differ");
  const std::size_t n = y.size(), d = x[0].size();
  mean_ = 0;
  for (double v : y) mean_ += v;
  mean_ /= static_cast<double>(n);
  double var = 0;
  for (double v : y) var += (v - mean_) * (v - mean_);
  sd_ = n > 1 ? std::sqrt(var / static_cast<double>(n - 1)) : 0;
  if (!(sd_ > 1e-12 * std::max(1.0, std::fabs(mean_)))) sd_ = 1;
  auto state = std::make_unique<State>();
  state->x = to_matrix(x);
  Eigen::VectorXd ys(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) ys(static_cast<Eigen::Index>(i)) = (y[i] - mean_) / sd_;

  // Coordinate search over the grids: each sweep tries every value of each length scale in turn,
  // then every nugget, keeping the best (the first on ties).
  ls_.assign(d, 0.2);
  nugget_ = 1e-2;
  double best = log_likelihood(state->x, ys, ls_, nugget_);
  for (int sweep = 0; sweep < kSweeps; ++sweep) {
    for (std::size_t j = 0; j < d; ++j)
      for (double l : kLengthScales) {
        std::vector<double> trial = ls_;
        trial[j] = l;
        const double v = log_likelihood(state->x, ys, trial, nugget_);
        if (v > best) {
          best = v;
          ls_ = trial;
        }
      }
    for (double g : kNuggets) {
      const double v = log_likelihood(state->x, ys, ls_, g);
      if (v > best) {
        best = v;
        nugget_ = g;
      }
    }
  }
  state->llt.compute(covariance(state->x, ls_, nugget_));
  if (state->llt.info() != Eigen::Success) {  // the largest nugget makes K diagonally dominant enough
    nugget_ = 1.0;
    state->llt.compute(covariance(state->x, ls_, nugget_));
  }
  state->alpha = state->llt.solve(ys);
  state_ = std::move(state);
}

void GaussianProcess::predict(const std::vector<std::vector<double>>& u, std::vector<double>& mean,
                              std::vector<double>& sd) const {
  if (!state_) throw std::logic_error("GaussianProcess::predict before fit");
  const RowMatrix c = to_matrix(u);
  const Eigen::Index n = state_->x.rows(), m = c.rows();
  Eigen::MatrixXd ks(n, m);
  for (Eigen::Index b = 0; b < m; ++b)
    for (Eigen::Index a = 0; a < n; ++a) ks(a, b) = matern52(state_->x.row(a).data(), c.row(b).data(), ls_);
  const Eigen::VectorXd mu = ks.transpose() * state_->alpha;
  const Eigen::MatrixXd v = state_->llt.matrixL().solve(ks);
  mean.resize(static_cast<std::size_t>(m));
  sd.resize(static_cast<std::size_t>(m));
  for (Eigen::Index b = 0; b < m; ++b) {
    const double var = std::max(0.0, 1.0 - v.col(b).squaredNorm());
    mean[static_cast<std::size_t>(b)] = mean_ + sd_ * mu(b);
    sd[static_cast<std::size_t>(b)] = sd_ * std::sqrt(var);
  }
}

void GaussianProcess::predict(const std::vector<double>& u, double& mean, double& sd) const {
  std::vector<double> m, s;
  predict(std::vector<std::vector<double>>{u}, m, s);
  mean = m[0];
  sd = s[0];
}

Proposal propose(const std::vector<SurrogatePoint>& points, int dims, std::uint64_t seed, bool local_only,
                 int cluster) {
  if (points.empty() || dims < 1) throw std::invalid_argument("propose: no points");
  const std::size_t d = static_cast<std::size_t>(dims);
  // The models.
  std::vector<std::vector<double>> xo, xh;
  std::vector<double> yo, yh;
  double best = 0;
  bool any_feasible = false;
  std::vector<std::size_t> feasible;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const SurrogatePoint& p = points[i];
    xh.push_back(p.u);
    yh.push_back(p.h);
    if (p.ran) {
      xo.push_back(p.u);
      yo.push_back(p.score);
    }
    if (p.feasible && p.ran) {
      feasible.push_back(i);
      if (!any_feasible || p.score > best) best = p.score;
      any_feasible = true;
    }
  }
  // A point that did not run (nose dive, flip, failure) enters the objective model at the lowest
  // score seen: it says "no better than the worst here", so the expected improvement does not
  // pull the search into regions where nothing runs.
  if (!xo.empty()) {
    const double worst = *std::min_element(yo.begin(), yo.end());
    for (const auto& p : points)
      if (!p.ran) {
        xo.push_back(p.u);
        yo.push_back(worst);
      }
  }
  GaussianProcess objective, feasibility;
  const bool have_objective = !xo.empty();
  if (have_objective) objective.fit(xo, yo);
  feasibility.fit(xh, yh);

  // The candidates: a seeded Latin hypercube, then cubes around the best feasible points.
  std::vector<std::vector<double>> cand;
  if (!local_only || feasible.empty())
    cand = doe::latin_hypercube(kCandidates, dims, doe::splitmix64_mix(seed ^ 0x7375727267617465ULL), false);
  // Faces: every third of them has one coordinate (in turn) on its lower or upper bound, since a
  // box-constrained optimum often lies there and a Latin hypercube never does.
  doe::SplitMix64 faces(doe::splitmix64_mix(seed ^ 0x666163657321212BULL));  // "faces!!+"
  for (std::size_t i = 0; i < cand.size(); i += 3) cand[i][(i / 3) % d] = faces.next() >> 63 ? 1.0 : 0.0;
  std::stable_sort(feasible.begin(), feasible.end(),
                   [&](std::size_t a, std::size_t b) { return points[a].score > points[b].score; });
  // The centres: the best feasible points, each at least kCentreSeparation from those chosen
  // before (so that they are not one cluster), best first.
  std::vector<std::size_t> centres;
  for (std::size_t f : feasible) {
    if (centres.size() >= static_cast<std::size_t>(kLocalCentres)) break;
    bool apart = true;
    for (std::size_t c : centres)
      apart = apart && squared_distance(points[f].u, points[c].u) >= kCentreSeparation * kCentreSeparation;
    if (apart) centres.push_back(f);
  }
  // One cluster only (local phase, cluster >= 0): the cubes of centre cluster mod (number of
  // centres), as many candidates as all the centres' cubes would hold.
  int per_centre = kLocalPerCentre;
  if (local_only && cluster >= 0 && !centres.empty()) {
    centres = {centres[static_cast<std::size_t>(cluster) % centres.size()]};
    per_centre = kLocalPerCentre * kLocalCentres;
  }
  doe::SplitMix64 rng(doe::splitmix64_mix(seed ^ 0x6C6F63616C2B2B2BULL));  // "local+++"
  const double widths[] = {0.01, 0.03, 0.1};
  for (std::size_t c : centres) {
    const std::vector<double>& centre = points[c].u;
    for (int k = 0; k < per_centre; ++k) {
      const double w = widths[k % 3];
      std::vector<double> u(d);
      for (std::size_t j = 0; j < d; ++j) u[j] = std::min(1.0, std::max(0.0, centre[j] + w * (2 * rng.uniform() - 1)));
      cand.push_back(std::move(u));
    }
  }
  // Drop candidates on top of an evaluated point.
  std::vector<std::vector<double>> kept;
  kept.reserve(cand.size());
  for (auto& u : cand) {
    bool near = false;
    for (const auto& p : points)
      if (squared_distance(u, p.u) < kMinSeparation * kMinSeparation) {
        near = true;
        break;
      }
    if (!near) kept.push_back(std::move(u));
  }
  if (kept.empty()) throw std::runtime_error("propose: every candidate is an evaluated point");

  // The acquisition of each row of u, into `scored` (one Proposal per row).
  const auto acquire = [&](const std::vector<std::vector<double>>& u, std::vector<Proposal>& scored) {
    std::vector<double> mo, so, mh, sh;
    if (have_objective) objective.predict(u, mo, so);
    feasibility.predict(u, mh, sh);
    scored.assign(u.size(), Proposal());
    for (std::size_t i = 0; i < u.size(); ++i) {
      const double pof = sh[i] > 0 ? normal_cdf(-mh[i] / sh[i]) : (mh[i] <= 0 ? 1.0 : 0.0);
      double ei = 1;
      if (any_feasible && have_objective) {
        // Local phase: the spread of an observation, not only of the latent mean (what is compared is
        // the next observed value against the best observed one, and a chaotic gait's scatter can
        // lift it). Global phase: the latent mean's alone, or re-sampling the best would win.
        const double sd = std::sqrt(so[i] * so[i] + (local_only ? objective.noise_variance() : 0.0));
        const double delta = mo[i] - best;
        if (sd > 0) {
          const double z = delta / sd;
          ei = delta * normal_cdf(z) + sd * normal_pdf(z);
        } else {
          ei = std::max(0.0, delta);
        }
      }
      Proposal& p = scored[i];
      p.acquisition = ei * pof;
      p.ei = ei;
      p.pof = pof;
      p.u = u[i];
      p.objective_mean = have_objective ? mo[i] : 0;
      p.objective_sd = have_objective ? so[i] : 0;
    }
  };
  std::vector<Proposal> scored;
  acquire(kept, scored);
  Proposal out;
  out.acquisition = -1;
  for (const Proposal& p : scored)
    if (p.acquisition > out.acquisition) out = p;
  return out;
}

}  // namespace sprawl::opt
