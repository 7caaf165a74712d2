// Leave-one-placement-out of method L (line_checks.hpp) with three cameras whose placements are
// seen in pairs (the base camera and one other): each left-out placement is predicted through
// the two cameras that saw it, and a placement the re-solve cannot do without is skipped with
// its reason rather than failing the check.
#include <gtest/gtest.h>

#include <iterator>
#include <set>

#include "calib/line/line_checks.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

namespace spancal {
namespace {

LineSimSession threeCamerasInPairs(int placements) {
  LineSimConfig cfg;
  cfg.cameras = paperRig(true);
  cfg.target.camera_ranges["cam3"] = {11, 20};
  cfg.noise_px = 0.05;
  cfg.placements = placements;
  cfg.evaluation_placements = 0;
  cfg.seed = 1;
  return simulateLineSession(cfg);
}

TEST(LineLeaveOneOut, ThreeCamerasInPairsPredictsThroughThePair) {
  const LineSimSession sim = threeCamerasInPairs(12);
  std::map<int, std::set<std::string>> seen;
  for (const auto& v : sim.input.views)
    if (!v.circles.empty()) seen[v.placement].insert(v.camera);
  for (const auto& [pl, cams] : seen)
    ASSERT_EQ(cams.size(), 2u) << "placement " << pl << " should be seen by one pair";
  const LineSolveReport rep = solveLineDetailed(sim.input);
  const LeaveOneOutCheck loo = leaveOnePlacementOut(sim.input, {}, rep);
  std::printf("leave-one-out: %zu placements, %zu skipped, predicted %.4f px, fitted %.4f px\n",
              loo.placements.size(), loo.skipped.size(), loo.predicted_rms_px, loo.fitted_rms_px);
  for (const auto& s : loo.skipped)
    std::printf("  skipped %d: %s\n", s.placement, s.reason.c_str());
  EXPECT_EQ(loo.placements.size() + loo.skipped.size(), rep.placements.size());
  ASSERT_GE(loo.placements.size(), rep.placements.size() - 2);
  for (const auto& p : loo.placements) {
    EXPECT_EQ(std::set<std::string>(p.cameras.begin(), p.cameras.end()), seen.at(p.placement));
    EXPECT_LT(p.translation_change_mm, 1.0);
  }
  EXPECT_GT(loo.predicted_rms_px, 0.5 * 0.05);
  EXPECT_LT(loo.predicted_rms_px, 2 * 0.05);
}

// Method L's linear start needs 3 placements per pair, its bundle adjustment only 2 per camera.
// So with the full solution as the start, a placement can be left out as long as every camera
// keeps 2; here the full solve used 16 placements, then the check gets a session where cam3
// saw only 2 of them (the solution's placements are the starting values, extra ones unused).
// Without either, cam3 would keep 1, which does not fix its rotation about the bar: both are
// skipped, naming cam3, and the others still run.
TEST(LineLeaveOneOut, PlacementACameraCannotDoWithoutIsSkippedWithReason) {
  const LineSimSession sim = threeCamerasInPairs(16);
  const LineSolveReport full = solveLineDetailed(sim.input);
  std::set<int> cam3_all, cam3_kept;
  for (const auto& v : sim.input.views)
    if (v.camera == "cam3" && !v.circles.empty()) cam3_all.insert(v.placement);
  ASSERT_GE(cam3_all.size(), 4u);
  cam3_kept = {*cam3_all.begin(), *std::next(cam3_all.begin())};
  LineSolveInput fewer = sim.input;
  std::erase_if(fewer.views, [&](const TargetView& v) {
    return cam3_all.count(v.placement) && !cam3_kept.count(v.placement);
  });
  LineSolveReport rep = full;
  std::erase_if(rep.placements, [&](const BarPlacement& p) {
    return cam3_all.count(p.placement) && !cam3_kept.count(p.placement);
  });
  const LeaveOneOutCheck loo = leaveOnePlacementOut(fewer, {}, rep);
  ASSERT_EQ(loo.skipped.size(), 2u);
  for (const auto& s : loo.skipped) {
    EXPECT_TRUE(cam3_kept.count(s.placement)) << s.placement;
    EXPECT_NE(s.reason.find("camera cam3 would keep 1 placement"), std::string::npos) << s.reason;
  }
  EXPECT_EQ(loo.placements.size(), rep.placements.size() - 2);
  for (const auto& p : loo.placements) EXPECT_FALSE(cam3_kept.count(p.placement));
  EXPECT_LT(loo.predicted_rms_px, 2 * 0.05);
}

}  // namespace
}  // namespace spancal

namespace spancal {
namespace {

// The re-solves run on several threads (calib/core/parallel.hpp): every figure equals the
// one-thread run's bit for bit, skipped placements included, on the three-camera session whose
// placements are seen in pairs (some skipped).
TEST(LineLeaveOneOut, ResultsDoNotDependOnTheThreadCount) {
  const LineSimSession sim = threeCamerasInPairs(12);
  const LineSolveReport rep = solveLineDetailed(sim.input);
  const LeaveOneOutCheck one = leaveOnePlacementOut(sim.input, {}, rep, 0, 1);
  ASSERT_GE(one.placements.size(), 6u);
  for (const int threads : {2, 3, 16}) {
    const LeaveOneOutCheck many = leaveOnePlacementOut(sim.input, {}, rep, 0, threads);
    EXPECT_EQ(many.predicted_rms_px, one.predicted_rms_px) << threads;
    EXPECT_EQ(many.fitted_rms_px, one.fitted_rms_px);
    ASSERT_EQ(many.placements.size(), one.placements.size());
    for (size_t i = 0; i < one.placements.size(); ++i) {
      const auto &a = one.placements[i], &b = many.placements[i];
      EXPECT_EQ(a.placement, b.placement);
      EXPECT_EQ(a.predicted_rms_px, b.predicted_rms_px) << "placement " << a.placement;
      EXPECT_EQ(a.rotation_change_arcsec, b.rotation_change_arcsec);
      EXPECT_EQ(a.translation_change_mm, b.translation_change_mm);
      EXPECT_EQ(a.cameras, b.cameras);
    }
    ASSERT_EQ(many.skipped.size(), one.skipped.size());
    for (size_t i = 0; i < one.skipped.size(); ++i) {
      EXPECT_EQ(many.skipped[i].placement, one.skipped[i].placement);
      EXPECT_EQ(many.skipped[i].reason, one.skipped[i].reason);
    }
  }
}

}  // namespace
}  // namespace spancal
