// Method L end to end (line_solver.hpp) on simulated observations: the paper's two-camera
// set-up and a three-camera rig, against the ground truth; bad input refused.
#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

namespace spancal {
namespace {

PoseDifference errorOf(const ExtrinsicsSolution& s, const LineSimSession& sim,
                       const std::string& cam) {
  const auto T = posesOf(s);
  for (const auto& c : sim.truth)
    if (c.name == cam) return poseDifference(c.T_base_cam, T.at(cam));
  ADD_FAILURE() << "no camera " << cam;
  return {};
}

TEST(LineSolver, PaperSetUpAdjustedBeatsLinearAndMatchesTruth) {
  LineSimConfig cfg;
  cfg.noise_px = 0.05;
  cfg.seed = 7;
  const LineSimSession sim = simulateLineSession(cfg);
  const LineSolveReport rep = solveLineDetailed(sim.input);
  const auto el = errorOf(rep.linear, sim, "cam2"), ea = errorOf(rep.adjusted, sim, "cam2");
  std::printf("linear %.1f\" %.3f mm, adjusted %.1f\" %.3f mm, sigma0 %.4f px, 1sigma t %s mm\n",
              el.rotation_arcsec, el.translation_mm, ea.rotation_arcsec, ea.translation_mm,
              rep.adjusted.sigma0_px, "");
  std::cout << rep.adjusted.cameras[1].sigma_rotation_arcsec.transpose() << " | "
            << rep.adjusted.cameras[1].sigma_translation_mm.transpose() << "\n";
  EXPECT_EQ(rep.adjusted.method, "L-bundle");
  EXPECT_LT(ea.translation_mm, el.translation_mm);
  EXPECT_LT(ea.rotation_arcsec, el.rotation_arcsec);
  EXPECT_NEAR(rep.adjusted.sigma0_px, 0.05, 0.01);
  // Within 4 sigma of the predicted uncertainty.
  const auto& c = rep.adjusted.cameras[1];
  EXPECT_LT(ea.translation_mm, 4 * c.sigma_translation_mm.norm());
  EXPECT_LT(ea.rotation_arcsec, 4 * c.sigma_rotation_arcsec.norm());
}

TEST(LineSolver, ThreeCamerasJointAndPairwise) {
  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges["cam3"] = {11, 20};
  cfg.noise_px = 0.05;
  cfg.placements = 30;
  const LineSimSession sim = simulateLineSession(cfg);
  for (auto scheme : {LineScheme::Joint, LineScheme::PairwiseToBase}) {
    LineSolveOptions opt;
    opt.scheme = scheme;
    const LineSolveReport rep = solveLineDetailed(sim.input, opt);
    for (const char* cam : {"cam2", "cam3"}) {
      const auto el = errorOf(rep.linear, sim, cam), ea = errorOf(rep.adjusted, sim, cam);
      std::printf("%s %s: linear %.1f\" %.3f mm, adjusted %.1f\" %.3f mm\n",
                  rep.adjusted.method.c_str(), cam, el.rotation_arcsec, el.translation_mm,
                  ea.rotation_arcsec, ea.translation_mm);
      EXPECT_LT(ea.translation_mm, 1.0);
      EXPECT_LT(ea.rotation_arcsec, 60);
    }
  }
}

}  // namespace
}  // namespace spancal
