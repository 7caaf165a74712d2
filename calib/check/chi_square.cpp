#include "calib/check/chi_square.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace spancal {
namespace {

// Regularised lower incomplete gamma P(a, x): the power series where it converges fast
// (x < a + 1), else 1 − Q from the continued fraction for Q (Lentz's method).
double lowerGammaRegularised(double a, double x) {
  if (x <= 0) return 0;
  const double log_prefactor = a * std::log(x) - x - std::lgamma(a);
  constexpr double kEps = 1e-15;
  if (x < a + 1) {
    double term = 1 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * kEps) break;
    }
    return sum * std::exp(log_prefactor);
  }
  constexpr double kTiny = 1e-300;
  double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int n = 1; n < 10000; ++n) {
    const double an = -n * (n - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < kEps) break;
  }
  return 1 - std::exp(log_prefactor) * h;
}

// Continued fraction of the incomplete beta function (Lentz's method); converges fast for
// x < (a + 1) / (a + b + 2).
double betaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-15;
  auto clamp = [&](double v) { return std::abs(v) < kTiny ? kTiny : v; };
  double c = 1, d = 1 / clamp(1 - (a + b) * x / (a + 1)), h = d;
  for (int m = 1; m < 100000; ++m) {
    const double even = m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m));
    d = 1 / clamp(1 + even * d);
    c = clamp(1 + even / c);
    h *= d * c;
    const double odd = -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1));
    d = 1 / clamp(1 + odd * d);
    c = clamp(1 + odd / c);
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < kEps) break;
  }
  return h;
}

// Regularised incomplete beta I_x(a, b).
double betaRegularised(double a, double b, double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  const double log_prefactor =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  if (x < (a + 1) / (a + b + 2))
    return std::exp(log_prefactor) * betaContinuedFraction(a, b, x) / a;
  return 1 - std::exp(log_prefactor) * betaContinuedFraction(b, a, 1 - x) / b;
}

}  // namespace

double fisherCdf(double x, double d1, double d2) {
  if (!(d1 > 0) || !(d2 > 0) || std::isnan(x))
    throw std::invalid_argument("fisherCdf: needs d1 > 0 and d2 > 0");
  if (x <= 0) return 0;
  if (x == std::numeric_limits<double>::infinity()) return 1;
  return betaRegularised(d1 / 2, d2 / 2, d1 * x / (d1 * x + d2));
}

double fisherQuantile(double p, double d1, double d2) {
  if (!(p > 0 && p < 1) || !(d1 > 0) || !(d2 > 0))
    throw std::invalid_argument("fisherQuantile: needs 0 < p < 1, d1 > 0 and d2 > 0");
  double lo = 0, hi = 2;
  while (fisherCdf(hi, d1, d2) < p) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = (lo + hi) / 2;
    (fisherCdf(mid, d1, d2) < p ? lo : hi) = mid;
  }
  return (lo + hi) / 2;
}

double chiSquareCdf(double x, double k) {
  if (!(k > 0) || std::isnan(x)) throw std::invalid_argument("chiSquareCdf: needs k > 0");
  if (x == std::numeric_limits<double>::infinity()) return 1;
  return lowerGammaRegularised(k / 2, x / 2);
}

double chiSquareQuantile(double p, double k) {
  if (!(p > 0 && p < 1) || !(k > 0))
    throw std::invalid_argument("chiSquareQuantile: needs 0 < p < 1 and k > 0");
  double lo = 0, hi = k + 10 * std::sqrt(2 * k) + 50;
  while (chiSquareCdf(hi, k) < p) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = (lo + hi) / 2;
    (chiSquareCdf(mid, k) < p ? lo : hi) = mid;
  }
  return (lo + hi) / 2;
}

}  // namespace spancal
