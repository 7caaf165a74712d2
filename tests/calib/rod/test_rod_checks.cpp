// Reverse calculation and leave-one-placement-out (calib/rod/rod_checks.hpp).
#include <gtest/gtest.h>

#include <algorithm>

#include "calib/core/error.hpp"
#include "calib/rod/rod_checks.hpp"
#include "tests/calib/rod/rod_test_util.hpp"

namespace spancal {
namespace {

TEST(RodChecks, ReverseCalculationIsSelfConsistencyForOnePlacement) {
  // The paper's check on the data used to fit: zero by construction for the closed form.
  const auto sim = makeRodCase(2, 1, 1, 0.05);
  const auto cf = solveRodClosedForm(sim.input);
  const auto rc = reverseCalculation(sim.input, cf);
  ASSERT_EQ(rc.size(), 1u);
  EXPECT_EQ(rc[0].camera_a, "cam1");
  EXPECT_EQ(rc[0].camera_b, "cam2");
  EXPECT_NEAR(rc[0].expected_mm, 2340, 1e-9);
  EXPECT_GE(rc[0].points, 45);
  std::printf(
      "reverse calculation, closed form, 1 placement: mean %.2e, RMS %.2e, max %.2e mm "
      "(true extrinsics error %.3f mm)\n",
      rc[0].mean_deviation_mm, rc[0].rms_deviation_mm, rc[0].max_abs_deviation_mm,
      cameraError(sim, cf.extrinsics, 1).translation_mm);
  EXPECT_LT(rc[0].max_abs_deviation_mm, 1e-6);
}

TEST(RodChecks, ReverseCalculationSeesWrongExtrinsics) {
  const auto sim = makeRodCase(2, 3, 2, 0.05);
  auto sol = solveRodJoint(sim.input);
  const auto good = reverseCalculation(sim.input, sol);
  ASSERT_EQ(good.size(), 3u);
  for (const auto& r : good) EXPECT_LT(r.rms_deviation_mm, 0.5);
  // Move camera 2 by 2 mm along the rod: every pair's distances change by about that.
  sol.extrinsics.cameras[1].T_base_cam.translation() += 2.0 * Eigen::Vector3d::UnitX();
  for (const auto& r : reverseCalculation(sim.input, sol)) {
    EXPECT_GT(std::abs(r.mean_deviation_mm), 1.5);
    EXPECT_LT(std::abs(r.mean_deviation_mm), 2.5);
  }
}

TEST(RodChecks, LeaveOnePlacementOutPredictsAtNoiseLevel) {
  const auto sim = makeRodCase(2, 4, 3, 0.05);
  const auto sol = solveRodJoint(sim.input);
  const auto rep = leaveOnePlacementOut(sim.input, sol);
  ASSERT_EQ(rep.placements.size(), 4u);
  for (const auto& p : rep.placements) {
    EXPECT_TRUE(p.skipped.empty()) << p.skipped;
    EXPECT_EQ(p.predictions.size(), 2u);
    ASSERT_EQ(p.shifts.size(), 1u);
    EXPECT_EQ(p.shifts[0].camera, "cam2");
  }
  std::printf(
      "leave-one-out, 4 placements at 0.05 px: prediction RMS %.4f px over %d circles, "
      "max shift %.2f arcsec %.4f mm\n",
      rep.prediction_rms_px, rep.predicted_points, rep.max_shift_arcsec, rep.max_shift_mm);
  // A view predicted from the other camera carries that camera's pose error extrapolated
  // along 2340 mm of rod (and the extrinsics' error): several times the 0.05 px noise, yet an
  // order of magnitude below a real defect (next test: ~2 px for a target 1 mm off its pins).
  EXPECT_GT(rep.prediction_rms_px, 0.05);
  EXPECT_LT(rep.prediction_rms_px, 0.4);
  EXPECT_LT(rep.max_shift_mm, 1.0);

  // Noiseless data predict exactly: the prediction chain itself adds nothing.
  const auto exact = makeRodCase(2, 3, 3, 0.0);
  const auto rx = leaveOnePlacementOut(exact.input, solveRodJoint(exact.input));
  EXPECT_LT(rx.prediction_rms_px, 1e-6);
  EXPECT_LT(rx.max_shift_mm, 1e-6);
}

TEST(RodChecks, LeaveOnePlacementOutFlagsABadPlacement) {
  // Placement 2's camera-2 image is taken with the target 1 mm off its pins: that placement
  // predicts worst, well above the others (which the bad one also degrades a little).
  auto sim = makeRodCase(2, 6, 4, 0.02);
  RodTruth bad = sim.truth;
  RodInput one = sim.input;
  one.views.clear();
  for (const auto& v : sim.input.views)
    if (v.placement == 2 && v.camera == "cam2") one.views.push_back(v);
  bad.T_base_rod[2] = bad.T_base_rod[2] * Pose(Eigen::Translation3d(0, 1.0, 0));
  simulateRodObservations(one, bad, CentreModel::AreaCentroid, 0.02, 99);
  for (auto& v : sim.input.views)
    if (v.placement == 2 && v.camera == "cam2") v = one.views[0];
  const auto sol = solveRodJoint(sim.input);
  const auto rep = leaveOnePlacementOut(sim.input, sol);
  double worst = 0;
  std::vector<double> others;
  for (const auto& p : rep.placements) {
    double r = 0;
    for (const auto& v : p.predictions) r = std::max(r, v.rms_px);
    if (p.placement == 2)
      worst = r;
    else
      others.push_back(r);
  }
  std::sort(others.begin(), others.end());
  std::printf("bad placement: its prediction RMS %.3f px; the others' median %.3f, max %.3f px\n",
              worst, others[others.size() / 2], others.back());
  EXPECT_GT(worst, others.back());
  EXPECT_GT(worst, 3 * others[others.size() / 2]);
}

TEST(RodChecks, LeaveOneOutNeedsTwoPlacementsAndReportsSkips) {
  const auto one = makeRodCase(2, 1, 5, 0.05);
  EXPECT_THROW(leaveOnePlacementOut(one.input, solveRodJoint(one.input)), SolveError);
  // cam3 appears only in placement 1: leaving it out disconnects cam3.
  auto sim = makeRodCase(3, 2, 6, 0.05);
  std::erase_if(sim.input.views,
                [](const TargetView& v) { return v.camera == "cam3" && v.placement == 0; });
  const auto rep = leaveOnePlacementOut(sim.input, solveRodJoint(sim.input));
  ASSERT_EQ(rep.placements.size(), 2u);
  EXPECT_TRUE(rep.placements[0].skipped.empty());
  EXPECT_NE(rep.placements[1].skipped.find("cam3"), std::string::npos) << rep.placements[1].skipped;
}

}  // namespace
}  // namespace spancal
