#include <gtest/gtest.h>

#include <cmath>

#include "calib/check/chi_square.hpp"

namespace spancal {
namespace {

TEST(ChiSquare, CdfMatchesClosedFormsAndTables) {
  // k = 2: P = 1 - exp(-x/2); k = 1: P = erf(sqrt(x/2)).
  for (double x : {0.01, 0.5, 2.0, 7.0, 40.0}) {
    EXPECT_NEAR(chiSquareCdf(x, 2), 1 - std::exp(-x / 2), 1e-13);
    EXPECT_NEAR(chiSquareCdf(x, 1), std::erf(std::sqrt(x / 2)), 1e-12);
  }
  EXPECT_EQ(chiSquareCdf(0, 6), 0);
  EXPECT_EQ(chiSquareCdf(-1, 6), 0);
}

TEST(ChiSquare, QuantilesMatchTables) {
  // Standard table values.
  EXPECT_NEAR(chiSquareQuantile(0.95, 1), 3.841459, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(0.99, 6), 16.811894, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(0.999, 6), 22.457744, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(0.05, 10), 3.940299, 1e-5);
  // Large k: the Wilson–Hilferty approximation is good to ~0.01 %.
  const double z = 2.3263478740, k = 190;
  EXPECT_NEAR(chiSquareQuantile(0.99, k),
              k * std::pow(1 - 2 / (9 * k) + z * std::sqrt(2 / (9 * k)), 3), 0.05);
  for (double p : {0.001, 0.3, 0.9, 0.9999})
    EXPECT_NEAR(chiSquareCdf(chiSquareQuantile(p, 7), 7), p, 1e-10);
}

TEST(Fisher, CdfMatchesClosedFormsAndTables) {
  // d1 = 2: P = 1 - (1 + 2x/d2)^(-d2/2).
  for (double x : {0.05, 0.7, 1.0, 3.0, 20.0})
    for (double d2 : {3.0, 40.0, 900.0})
      EXPECT_NEAR(fisherCdf(x, 2, d2), 1 - std::pow(1 + 2 * x / d2, -d2 / 2), 1e-12);
  EXPECT_EQ(fisherCdf(0, 5, 7), 0);
  EXPECT_EQ(fisherCdf(-2, 5, 7), 0);
  // Standard table values.
  EXPECT_NEAR(fisherQuantile(0.95, 5, 10), 3.3258, 1e-4);
  EXPECT_NEAR(fisherQuantile(0.99, 10, 20), 3.3682, 1e-4);
  EXPECT_NEAR(fisherQuantile(0.95, 1, 10), 4.9646, 1e-4);
  // d2 → ∞: d1·F → χ²(d1); the check's sizes (hundreds of dof on both sides) converge.
  EXPECT_NEAR(6 * fisherQuantile(0.99, 6, 1e8), chiSquareQuantile(0.99, 6), 1e-4);
  for (double p : {0.001, 0.3, 0.9, 0.9999})
    EXPECT_NEAR(fisherCdf(fisherQuantile(p, 270, 1400), 270, 1400), p, 1e-10);
  EXPECT_THROW(fisherQuantile(1, 5, 5), std::invalid_argument);
  EXPECT_THROW(fisherCdf(1, 0, 5), std::invalid_argument);
  EXPECT_THROW(fisherCdf(1, 5, -1), std::invalid_argument);
  EXPECT_THROW(fisherCdf(std::nan(""), 5, 5), std::invalid_argument);
}

TEST(ChiSquare, RefusesMeaninglessArguments) {
  EXPECT_THROW(chiSquareQuantile(0, 6), std::invalid_argument);
  EXPECT_THROW(chiSquareQuantile(1, 6), std::invalid_argument);
  EXPECT_THROW(chiSquareQuantile(0.5, 0), std::invalid_argument);
  EXPECT_THROW(chiSquareCdf(1, -1), std::invalid_argument);
  EXPECT_THROW(chiSquareCdf(std::nan(""), 3), std::invalid_argument);
}

}  // namespace
}  // namespace spancal
