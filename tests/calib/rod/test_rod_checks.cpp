// Reverse calculation and leave-one-placement-out (calib/rod/rod_checks.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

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

// The warm-started leave-one-out against the exact re-solve from the closed form: the same
// placements skipped for the same reasons, the same views predicted, every shift within
// tol_arcsec / tol_mm and every prediction RMS within tol_px.
struct Tolerance {
  double arcsec = 0, mm = 0, px = 0;
};
void expectSameLeaveOneOut(const LeaveOneOutReport& exact, const LeaveOneOutReport& warm,
                           const Tolerance& tol, const char* what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(exact.placements.size(), warm.placements.size());
  EXPECT_EQ(exact.predicted_points, warm.predicted_points);
  EXPECT_NEAR(exact.prediction_rms_px, warm.prediction_rms_px, tol.px);
  EXPECT_NEAR(exact.max_shift_arcsec, warm.max_shift_arcsec, tol.arcsec);
  EXPECT_NEAR(exact.max_shift_mm, warm.max_shift_mm, tol.mm);
  double worst_arcsec = 0, worst_mm = 0, worst_px = 0;
  for (size_t p = 0; p < exact.placements.size(); ++p) {
    const auto &e = exact.placements[p], &w = warm.placements[p];
    EXPECT_EQ(e.placement, w.placement);
    EXPECT_EQ(e.skipped, w.skipped);
    ASSERT_EQ(e.predictions.size(), w.predictions.size());
    ASSERT_EQ(e.shifts.size(), w.shifts.size());
    for (size_t k = 0; k < e.predictions.size(); ++k) {
      EXPECT_EQ(e.predictions[k].camera, w.predictions[k].camera);
      EXPECT_EQ(e.predictions[k].points, w.predictions[k].points);
      EXPECT_NEAR(e.predictions[k].rms_px, w.predictions[k].rms_px, tol.px);
      worst_px = std::max(worst_px, std::abs(e.predictions[k].rms_px - w.predictions[k].rms_px));
    }
    for (size_t k = 0; k < e.shifts.size(); ++k) {
      EXPECT_EQ(e.shifts[k].camera, w.shifts[k].camera);
      EXPECT_NEAR(e.shifts[k].rotation_arcsec, w.shifts[k].rotation_arcsec, tol.arcsec);
      EXPECT_NEAR(e.shifts[k].translation_mm, w.shifts[k].translation_mm, tol.mm);
      worst_arcsec = std::max(worst_arcsec,
                              std::abs(e.shifts[k].rotation_arcsec - w.shifts[k].rotation_arcsec));
      worst_mm =
          std::max(worst_mm, std::abs(e.shifts[k].translation_mm - w.shifts[k].translation_mm));
    }
  }
  std::printf(
      "%s: max shift %.4f arcsec %.5f mm; largest difference warm vs exact: shift %.2e arcsec "
      "%.2e mm, one view's prediction RMS %.2e px\n",
      what, exact.max_shift_arcsec, exact.max_shift_mm, worst_arcsec, worst_mm, worst_px);
}

// A tenth of the smallest 1σ of any non-base camera of `sol`: far below what a verdict can
// turn on.
Tolerance tenthOfSigma(const RodSolution& sol) {
  Tolerance t{1e9, 1e9, 0};
  for (size_t k = 1; k < sol.extrinsics.cameras.size(); ++k) {
    const CameraSigma s = cameraSigma(sol.extrinsics.cameras[k].covariance);
    t.arcsec = std::min(t.arcsec, 0.1 * s.rotation_arcsec);
    t.mm = std::min(t.mm, 0.1 * s.translation_mm);
  }
  return t;
}

TEST(RodChecks, LeaveOneOutFromTheJointSolutionEqualsTheExactReSolve) {
  // Exact inputs: one adjustment of the poses, the same minimum from either start (to the
  // solver's tolerances: 3e-5 arcsec on 27 arcsec shifts when written).
  const auto sim = makeRodCase(3, 4, 8, 0.05);
  const auto sol = solveRodJoint(sim.input);
  RodSolveOptions one;
  one.threads = 1;
  expectSameLeaveOneOut(leaveOnePlacementOut(sim.input, sol, one, LeaveOneOutStart::ClosedForm),
                        leaveOnePlacementOut(sim.input, sol, one), {1e-3, 1e-5, 1e-6},
                        "exact inputs");
  // Stated tolerances: the weighted passes stop when the residual scale is within 2 % of the
  // fit's own, from the closed form's scale or from the full solution's, so the two weigh
  // images against priors a few % differently: the same to a tenth of the extrinsics' 1σ.
  RodInput tol = sim.input;
  stateStudyTolerances(tol);
  const auto st = solveRodJoint(tol);
  ASSERT_GT(st.refined.passes, 0);
  Tolerance t = tenthOfSigma(st);
  t.px = 1e-3;
  std::printf("tolerance: %.3f arcsec, %.4f mm\n", t.arcsec, t.mm);
  expectSameLeaveOneOut(leaveOnePlacementOut(tol, st, one, LeaveOneOutStart::ClosedForm),
                        leaveOnePlacementOut(tol, st, one), t, "stated tolerances");
}

TEST(RodChecks, LeaveOneOutSkipsTheSamePlacementsFromEitherStart) {
  // cam3 only in placement 0, and placement 2 with one view: leaving placement 0 out
  // disconnects cam3 (validation names it, with no closed form to fail), placement 2 has
  // nothing to predict from.
  auto sim = makeRodCase(3, 3, 6, 0.05);
  std::erase_if(sim.input.views, [](const TargetView& v) {
    return (v.camera == "cam3" && v.placement != 0) || (v.placement == 2 && v.camera != "cam1");
  });
  const auto sol = solveRodJoint(sim.input);
  const auto exact = leaveOnePlacementOut(sim.input, sol, {}, LeaveOneOutStart::ClosedForm);
  const auto warm = leaveOnePlacementOut(sim.input, sol);
  ASSERT_EQ(warm.placements.size(), 3u);
  EXPECT_NE(warm.placements[0].skipped.find("cam3"), std::string::npos)
      << warm.placements[0].skipped;
  EXPECT_TRUE(warm.placements[1].skipped.empty()) << warm.placements[1].skipped;
  EXPECT_NE(warm.placements[2].skipped.find("only one view"), std::string::npos);
  expectSameLeaveOneOut(exact, warm, {1e-3, 1e-5, 1e-6}, "with skips");
}

TEST(RodChecks, LeaveOneOutOnThreadsIsBitIdenticalToOneThread) {
  RodInput in = makeRodCase(3, 5, 9, 0.05).input;
  stateStudyTolerances(in);
  const auto sol = solveRodJoint(in);
  RodSolveOptions o;
  o.threads = 1;
  const LeaveOneOutReport a = leaveOnePlacementOut(in, sol, o);
  for (int threads : {2, 4}) {
    o.threads = threads;
    const LeaveOneOutReport b = leaveOnePlacementOut(in, sol, o);
    // Exact equality: each placement is solved on one thread whichever it is, and the report
    // is combined in placement order.
    EXPECT_EQ(a.prediction_rms_px, b.prediction_rms_px);
    EXPECT_EQ(a.predicted_points, b.predicted_points);
    EXPECT_EQ(a.max_shift_arcsec, b.max_shift_arcsec);
    EXPECT_EQ(a.max_shift_mm, b.max_shift_mm);
    ASSERT_EQ(a.placements.size(), b.placements.size());
    for (size_t p = 0; p < a.placements.size(); ++p) {
      const auto &x = a.placements[p], &y = b.placements[p];
      EXPECT_EQ(x.skipped, y.skipped);
      ASSERT_EQ(x.predictions.size(), y.predictions.size());
      ASSERT_EQ(x.shifts.size(), y.shifts.size());
      for (size_t k = 0; k < x.predictions.size(); ++k) {
        EXPECT_EQ(x.predictions[k].rms_px, y.predictions[k].rms_px);
        EXPECT_EQ(x.predictions[k].max_px, y.predictions[k].max_px);
      }
      for (size_t k = 0; k < x.shifts.size(); ++k) {
        EXPECT_EQ(x.shifts[k].rotation_arcsec, y.shifts[k].rotation_arcsec);
        EXPECT_EQ(x.shifts[k].translation_mm, y.shifts[k].translation_mm);
      }
    }
  }
}

TEST(RodChecks, WarmStartedAdjustmentOfTheSameViewsStaysAtTheSolution) {
  // From the joint solution of the same views the adjustment is already at its minimum.
  RodInput in = makeRodCase(2, 4, 10, 0.05).input;
  stateStudyTolerances(in);
  const auto sol = solveRodJoint(in);
  RodSolveOptions o;
  o.covariance = false;
  const auto again = refineRodJointFrom(in, sol, o);
  ASSERT_EQ(again.view_poses.size(), sol.view_poses.size());
  const auto d =
      poseDifference(sol.extrinsics.cameras[1].T_base_cam, again.extrinsics.cameras[1].T_base_cam);
  EXPECT_LT(d.translation_mm, 1e-5);
  EXPECT_LT(d.rotation_arcsec, 1e-3);
  EXPECT_NEAR(again.extrinsics.sigma0_px, sol.extrinsics.sigma0_px,
              1e-3 * sol.extrinsics.sigma0_px);
  EXPECT_EQ(again.refined.passes, 1);  // its residual scale is already the fit's own
  // A solution of other cameras is refused, not silently misread.
  RodInput more = makeRodCase(3, 4, 10, 0.05).input;
  EXPECT_THROW(refineRodJointFrom(more, sol, o), InputError);
}

}  // namespace
}  // namespace spancal
