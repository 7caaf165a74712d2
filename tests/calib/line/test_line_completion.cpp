// Completion of the bar's image (line_map.hpp) and the bar model (bar_target.hpp).
#include <gtest/gtest.h>

#include <random>

#include "calib/core/error.hpp"
#include "calib/line/line_map.hpp"
#include "calib/target/bar_target.hpp"

namespace spancal {
namespace {

// A bar in front of a pinhole: normalised images of points at s = 0, 15.84, ...
struct Bar {
  Eigen::Vector3d P0{-60, 20, 1000}, d = Eigen::Vector3d(0.9, 0.2, 0.38).normalized();
  Eigen::Vector2d image(double s) const {
    const Eigen::Vector3d p = P0 + s * d;
    return p.head<2>() / p.z();
  }
};

TEST(BarTarget, PaperDefaultsAndValidation) {
  const BarTarget bar(paperBarConfig());
  EXPECT_EQ(bar.size(), 21);
  EXPECT_NEAR(bar.length(), 316.8, 1e-9);
  EXPECT_NEAR(bar.position(10), 158.4, 1e-9);
  EXPECT_TRUE(bar.isMarker(0));
  EXPECT_FALSE(bar.isMarker(5));
  ASSERT_TRUE(bar.rangeOf("cam2"));
  EXPECT_EQ(bar.rangeOf("cam2")->first, 11);
  EXPECT_FALSE(bar.rangeOf("cam9"));
  BarTargetConfig c = paperBarConfig();
  c.num_points = 2;
  EXPECT_THROW(BarTarget{c}, InputError);
  c = paperBarConfig();
  c.marker_ids = {25};
  EXPECT_THROW(BarTarget{c}, InputError);
  c = paperBarConfig();
  c.camera_ranges["cam1"] = {5, 6};
  EXPECT_THROW(BarTarget{c}, InputError);
}

TEST(LineMap, BothMethodsAreExactWithoutNoise) {
  const Bar bar;
  std::vector<double> s;
  std::vector<Eigen::Vector2d> x;
  for (int k = 0; k < 10; ++k) s.push_back(15.84 * k), x.push_back(bar.image(15.84 * k));
  for (auto m : {CompletionMethod::AllPointFit, CompletionMethod::CrossRatio3}) {
    const LineImageMap map = fitLineMap(m, s, x);
    for (int k = 0; k < 21; ++k)  // including the points outside the "view" (k >= 10)
      EXPECT_LT((map(15.84 * k) - bar.image(15.84 * k)).norm(), 1e-12) << toString(m) << " " << k;
  }
}

TEST(LineMap, AllPointFitBeatsThreePointsUnderNoise) {
  const Bar bar;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0, 0.05 / 5934);  // 0.05 px at f = 5934 px
  double e_all = 0, e_cr = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> s;
    std::vector<Eigen::Vector2d> x;
    for (int k = 0; k < 10; ++k)
      s.push_back(15.84 * k),
          x.push_back(bar.image(15.84 * k) + Eigen::Vector2d(noise(rng), noise(rng)));
    const double far = 15.84 * 20;  // the far end, extrapolated
    e_all += (fitLineMapAllPoints(s, x)(far) - bar.image(far)).squaredNorm();
    e_cr += (lineMapCrossRatio3(s, x)(far) - bar.image(far)).squaredNorm();
  }
  EXPECT_LT(e_all, 0.7 * e_cr);
}

TEST(LineMap, RefusesTooFewPoints) {
  const Bar bar;
  EXPECT_THROW(fitLineMapAllPoints({0, 15.84}, {bar.image(0), bar.image(15.84)}), SolveError);
  EXPECT_THROW(lineMapCrossRatio3({0, 0, 0}, {bar.image(0), bar.image(0), bar.image(0)}),
               SolveError);
}

}  // namespace
}  // namespace spancal
