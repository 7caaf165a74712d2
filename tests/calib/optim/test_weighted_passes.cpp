// The weighted passes of the adjustments with stated input uncertainty
// (calib/optim/weighted_passes.hpp): when they stop, and the σ_d they hand back.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "calib/optim/weighted_passes.hpp"

namespace spancal {
namespace {

TEST(WeightedPasses, SettlesWhenTheFitsScaleIsTheWeight) {
  // σ0 of a pass moves 90 % of the way from its weight to the data's 0.05 px (the fixed point):
  // weights 0.2, 0.065, 0.0515 (σ0 2.6 % off: again), 0.05015 (σ0 0.27 % off: settled).
  std::vector<double> weights;
  const auto r = runWeightedPasses(0.2, [&](double sigma) {
    weights.push_back(sigma);
    return 0.05 + 0.1 * (sigma - 0.05);
  });
  EXPECT_EQ(r.passes, 4);
  ASSERT_EQ(weights.size(), 4u);
  // Every pass after the first is weighted with the σ0 of the one before.
  for (size_t k = 1; k < weights.size(); ++k)
    EXPECT_DOUBLE_EQ(weights[k], 0.05 + 0.1 * (weights[k - 1] - 0.05));
  EXPECT_NEAR(weights[2], 0.0515, 1e-15);
  EXPECT_DOUBLE_EQ(r.sigma_px, weights.back());  // the weight of the last pass, not its σ0
  EXPECT_DOUBLE_EQ(r.sigma0_px, 0.05 + 0.1 * (r.sigma_px - 0.05));
}

TEST(WeightedPasses, OnePassWhenTheStartIsWithinTheSettleBand) {
  int calls = 0;
  const auto r = runWeightedPasses(0.05, [&](double sigma) {
    ++calls;
    return sigma * (1 + 0.99 * kWeightedPassSettle);
  });
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(r.passes, 1);
  EXPECT_DOUBLE_EQ(r.sigma_px, 0.05);
  // Just outside the band: a second pass, weighted with the first pass's σ0.
  std::vector<double> weights;
  const auto s = runWeightedPasses(0.05, [&](double sigma) {
    weights.push_back(sigma);
    return weights.size() == 1 ? sigma * (1 + 1.01 * kWeightedPassSettle) : sigma;
  });
  EXPECT_EQ(s.passes, 2);
  ASSERT_EQ(weights.size(), 2u);
  EXPECT_DOUBLE_EQ(weights[1], 0.05 * (1 + 1.01 * kWeightedPassSettle));
  EXPECT_DOUBLE_EQ(s.sigma_px, weights[1]);
}

TEST(WeightedPasses, StopsAfterTheLastPassWhenItDoesNotSettle) {
  // σ0 alternating between 0.01 and 0.02 px never settles.
  std::vector<double> weights;
  const auto r = runWeightedPasses(0.01, [&](double sigma) {
    weights.push_back(sigma);
    return sigma < 0.015 ? 0.02 : 0.01;
  });
  EXPECT_EQ(kMaxWeightedPasses, 6);
  EXPECT_EQ(r.passes, kMaxWeightedPasses);
  EXPECT_EQ(static_cast<int>(weights.size()), kMaxWeightedPasses);
  // The sixth pass was weighted with the fifth's σ0 (0.02) and returned 0.01.
  EXPECT_DOUBLE_EQ(r.sigma_px, 0.02);
  EXPECT_DOUBLE_EQ(r.sigma0_px, 0.01);
}

// The weights of the passes from `start` when every fit returns σ0 = 0 (noise-free data).
std::vector<double> weightsOnNoiseFreeData(double start, WeightedPassesResult& r) {
  std::vector<double> weights;
  r = runWeightedPasses(start, [&](double sigma) {
    weights.push_back(sigma);
    return 0.0;
  });
  return weights;
}

TEST(WeightedPasses, NoWeightBelowTheFloor) {
  // A start of 0 and fits with σ0 = 0 are weighted with the floor, and the passes settle there
  // instead of dividing by zero.
  WeightedPassesResult r;
  const std::vector<double> w0 = weightsOnNoiseFreeData(0.0, r);
  ASSERT_EQ(w0.size(), 1u);
  EXPECT_EQ(w0[0], kWeightedPassSigmaFloorPx);
  EXPECT_EQ(r.passes, 1);
  EXPECT_EQ(r.sigma_px, kWeightedPassSigmaFloorPx);
  EXPECT_EQ(r.sigma0_px, kWeightedPassSigmaFloorPx);
  // From a real start, a σ0 of 0 sends the next pass to the floor.
  const std::vector<double> w1 = weightsOnNoiseFreeData(0.03, r);
  ASSERT_EQ(w1.size(), 2u);
  EXPECT_EQ(w1[1], kWeightedPassSigmaFloorPx);
  EXPECT_EQ(r.passes, 2);
  EXPECT_TRUE(std::isfinite(1 / (r.sigma_px * r.sigma_px)));
}

}  // namespace
}  // namespace spancal
