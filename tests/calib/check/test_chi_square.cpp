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

TEST(ChiSquare, RefusesMeaninglessArguments) {
  EXPECT_THROW(chiSquareQuantile(0, 6), std::invalid_argument);
  EXPECT_THROW(chiSquareQuantile(1, 6), std::invalid_argument);
  EXPECT_THROW(chiSquareQuantile(0.5, 0), std::invalid_argument);
  EXPECT_THROW(chiSquareCdf(1, -1), std::invalid_argument);
  EXPECT_THROW(chiSquareCdf(std::nan(""), 3), std::invalid_argument);
}

}  // namespace
}  // namespace spancal
