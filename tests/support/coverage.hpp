#pragma once
// Monte Carlo coverage of a stated 1σ (issue 21): the error of an estimate against the truth in
// units of the estimate's own covariance, and two-sided bands for the mean of N such Mahalanobis²
// values and for counts of tail events, derived from N so that a covariance too large fails as
// surely as one too small.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "calib/check/chi_square.hpp"
#include "calib/core/pose.hpp"
#include "calib/optim/observation.hpp"

namespace spancal::testing {

// Confidence of every band in the coverage tests: a correct 1σ fails a band 1 time in 1000.
inline constexpr double kBandConfidence = 0.999;

// Error of `est` against `truth` as the 6-vector of the covariance convention of
// calib/core/extrinsics.hpp: R_est = exp([dθ]x) R_true, t_est = t_true + dt (base coordinates).
inline Eigen::Matrix<double, 6, 1> poseError(const Pose& truth, const Pose& est) {
  const Eigen::AngleAxisd aa(est.rotation() * truth.rotation().transpose());
  Eigen::Matrix<double, 6, 1> e;
  e << aa.axis() * aa.angle(), est.translation() - truth.translation();
  return e;
}

// eᵀ Σ⁻¹ e; NaN when Σ is not positive definite (the caller's EXPECT then fails on it).
inline double mahalanobis2(const Eigen::Matrix<double, 6, 1>& e,
                           const Eigen::Matrix<double, 6, 6>& cov) {
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(cov);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return std::nan("");
  return e.dot(ldlt.solve(e));
}

// Two-sided band [lo, hi] for a statistic, with what it is for the printout.
struct Band {
  double lo = 0, hi = 0;
  bool contains(double x) const { return x >= lo && x <= hi; }
};

// The central `confidence` interval of the mean of n independent χ²(dof) draws: their sum is
// χ²(n·dof).
inline Band chiSquareMeanBand(double dof, int n, double confidence = kBandConfidence) {
  const double tail = 0.5 * (1 - confidence), N = n;
  return {chiSquareQuantile(tail, N * dof) / N, chiSquareQuantile(1 - tail, N * dof) / N};
}

// P(X <= k) for X ~ Binomial(n, p).
inline double binomialCdf(int k, int n, double p) {
  double sum = 0;
  for (int i = 0; i <= k; ++i)
    sum += std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) +
                    i * std::log(p) + (n - i) * std::log1p(-p));
  return sum;
}

// The central `confidence` interval of a Binomial(n, p) count: the largest lo with
// P(X < lo) <= tail and the smallest hi with P(X > hi) <= tail.
inline Band binomialBand(int n, double p, double confidence = kBandConfidence) {
  const double tail = 0.5 * (1 - confidence);
  Band b;
  int lo = 0;
  while (lo < n && binomialCdf(lo, n, p) <= tail) ++lo;  // P(X <= lo) > tail: lo is allowed
  b.lo = lo;
  int hi = 0;
  while (hi < n && 1 - binomialCdf(hi, n, p) > tail) ++hi;
  b.hi = hi;
  return b;
}

// Mean of the values, and a one-line record of it against its band (for docs/accuracy.md).
inline double meanOf(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

inline void printBand(const std::string& what, double value, const Band& band, int n) {
  std::printf("coverage: %s = %.3f, band [%.3f, %.3f] (N = %d)%s\n", what.c_str(), value, band.lo,
              band.hi, n, band.contains(value) ? "" : "  <-- OUTSIDE");
  std::fflush(stdout);
}

// Adds N(0, σ²) to both coordinates of every observed centre.
inline void addCentreNoise(std::vector<TargetView>& views, double sigma_px, std::mt19937_64& rng) {
  std::normal_distribution<double> N(0, sigma_px);
  for (auto& v : views)
    for (auto& c : v.circles) c.centre_px += Eigen::Vector2d(N(rng), N(rng));
}

}  // namespace spancal::testing
