#pragma once
// The χ² and F distributions, for the tests of the rig check (rig_check.hpp): a statistic that is a
// sum of k squared standard normals under the null hypothesis is compared with the quantile
// that gives the chosen false-alarm rate.
namespace spancal {

// P(X <= x) for X ~ χ²(k), k > 0 (regularised lower incomplete gamma P(k/2, x/2)).
double chiSquareCdf(double x, double k);

// The x with chiSquareCdf(x, k) = p, 0 < p < 1.
double chiSquareQuantile(double p, double k);

// The F distribution: the ratio (χ²(d1)/d1) / (χ²(d2)/d2) of two independent scaled χ² — a
// residual scale² of the check over the committed calibration's own, each estimated from finite
// dof. P(X <= x) for X ~ F(d1, d2), d1, d2 > 0 (regularised incomplete beta).
double fisherCdf(double x, double d1, double d2);

// The x with fisherCdf(x, d1, d2) = p, 0 < p < 1.
double fisherQuantile(double p, double d1, double d2);

}  // namespace spancal
