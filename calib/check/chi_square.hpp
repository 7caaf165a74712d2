#pragma once
// The χ² distribution, for the tests of the rig check (rig_check.hpp): a statistic that is a
// sum of k squared standard normals under the null hypothesis is compared with the quantile
// that gives the chosen false-alarm rate.
namespace spancal {

// P(X <= x) for X ~ χ²(k), k > 0 (regularised lower incomplete gamma P(k/2, x/2)).
double chiSquareCdf(double x, double k);

// The x with chiSquareCdf(x, k) = p, 0 < p < 1.
double chiSquareQuantile(double p, double k);

}  // namespace spancal
