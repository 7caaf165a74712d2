// Linear solution of method L (line_linear.hpp) on simulated observations of the paper's rig.
#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/line/line_linear.hpp"
#include "calib/line/line_simulation.hpp"

namespace spancal {
namespace {

std::vector<CompletedView> complete(const LineSimSession& s, const std::string& cam) {
  const BarTarget target(s.input.target);
  std::vector<CompletedView> out;
  for (const auto& v : s.input.views)
    if (v.camera == cam) {
      const auto& intr =
          cam == "cam1" ? s.input.cameras[0].intrinsics : s.input.cameras[1].intrinsics;
      out.push_back(completeView(target, intr, v, CompletionMethod::AllPointFit));
    }
  return out;
}

TEST(LineLinear, RecoversThePaperRigWithoutNoise) {
  LineSimConfig cfg;
  cfg.noise_px = 0;
  cfg.centre = SimCentreModel::ProjectedCentre;  // the linear solution's own model: exact
  cfg.placements = 10;
  const LineSimSession s = simulateLineSession(cfg);
  const BarTarget target(s.input.target);
  const auto r = solvePairLinear(target, complete(s, "cam1"), complete(s, "cam2"));
  const auto d = poseDifference(s.truth[1].T_base_cam, r.T_a_b);
  EXPECT_LT(d.rotation_arcsec, 0.05);
  EXPECT_LT(d.translation_mm, 1e-3);
  ASSERT_EQ(r.placements.size(), 10u);
  EXPECT_LT((r.placements[3].first - s.placements[3].truth.first).norm(), 1e-3);
}

TEST(LineLinear, NoisyIsCloseToTruth) {
  LineSimConfig cfg;
  cfg.noise_px = 0.05;
  const LineSimSession s = simulateLineSession(cfg);
  const BarTarget target(s.input.target);
  const auto r = solvePairLinear(target, complete(s, "cam1"), complete(s, "cam2"));
  const auto d = poseDifference(s.truth[1].T_base_cam, r.T_a_b);
  std::printf("linear: %.1f arcsec, %.3f mm, conditioning %.3g\n", d.rotation_arcsec,
              d.translation_mm,
              r.eight_point.design_singular_values[7] / r.eight_point.design_singular_values[0]);
  EXPECT_LT(d.rotation_arcsec, 600);
  EXPECT_LT(d.translation_mm, 20);
}

}  // namespace
}  // namespace spancal
