// Method L refuses input that cannot determine the answer, with the reason.
#include <gtest/gtest.h>

#include "calib/core/error.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/line/line_solver.hpp"

namespace spancal {
namespace {

// Views of given placements by the paper's rig (exact projections of the configured ranges).
LineSolveInput viewsOf(const std::vector<BarPlacement>& bars) {
  LineSimConfig cfg;
  const BarTarget target(cfg.target);
  LineSolveInput in;
  in.target = cfg.target;
  for (const auto& c : cfg.cameras) in.cameras.push_back({c.name, c.intrinsics});
  for (size_t i = 0; i < bars.size(); ++i)
    for (const auto& c : cfg.cameras) {
      TargetView v{static_cast<int>(i), c.name, -1, {}};
      const auto r = *target.rangeOf(c.name);
      for (int id = r.first; id <= r.last; ++id)
        v.circles.push_back({id, c.intrinsics.project(c.T_base_cam.inverse() *
                                                      bars[i].point(target.position(id)))});
      in.views.push_back(v);
    }
  return in;
}

std::vector<BarPlacement> simulatedBars(int n) {
  LineSimConfig cfg;
  cfg.placements = n;
  cfg.evaluation_placements = 0;
  std::vector<BarPlacement> out;
  for (const auto& p : simulateLineSession(cfg).placements) out.push_back(p.truth);
  return out;
}

std::string solveError(const LineSolveInput& in) {
  try {
    solveLine(in);
  } catch (const SolveError& e) {
    return e.what();
  }
  return "";
}

TEST(LineDegenerate, GoodDesignIsAccepted) { EXPECT_EQ(solveError(viewsOf(simulatedBars(8))), ""); }

TEST(LineDegenerate, OnePlacement) {
  const std::string e = solveError(viewsOf(simulatedBars(1)));
  EXPECT_NE(e.find("at least 2"), std::string::npos) << e;
}

TEST(LineDegenerate, AllPlacementsParallel) {
  auto bars = simulatedBars(12);
  for (auto& b : bars) b.alpha = bars[0].alpha, b.beta = bars[0].beta;
  const std::string e = solveError(viewsOf(bars));
  EXPECT_TRUE(e.find("parallel") != std::string::npos) << e;
}

TEST(LineDegenerate, TwoParallelPlacementsAreCoplanar) {
  auto bars = simulatedBars(2);
  bars[1].alpha = bars[0].alpha, bars[1].beta = bars[0].beta;
  const std::string e = solveError(viewsOf(bars));
  EXPECT_NE(e.find("do not determine the essential matrix"), std::string::npos) << e;
}

TEST(LineDegenerate, AllBarsInOnePlaneThroughTheBaseline) {
  LineSimConfig cfg;
  const Eigen::Vector3d c2 = cfg.cameras[1].T_base_cam.translation();
  const Eigen::Vector3d ahead(60, 0, 1000);
  const Eigen::Vector3d n = c2.cross(ahead).normalized();  // plane through C1 = 0, C2, ahead
  const Eigen::Vector3d u = ahead.normalized(), v = n.cross(u);
  std::vector<BarPlacement> bars;
  for (int i = 0; i < 8; ++i) {
    BarPlacement b;
    b.placement = i;
    const double a = 0.15 * (i - 4);
    b.setDirection(std::cos(a) * v + std::sin(a) * u);
    b.first = ahead + (i * 20.0) * u - 120 * b.direction();
    bars.push_back(b);
  }
  const std::string e = solveError(viewsOf(bars));
  EXPECT_NE(e, "");
  std::printf("%s\n", e.c_str());
}

TEST(LineDegenerate, TooFewPointsAndMalformedInput) {
  LineSolveInput in = viewsOf(simulatedBars(4));
  in.views[1].circles.resize(2);
  const std::string e = solveError(in);
  EXPECT_NE(e.find("at least 3"), std::string::npos) << e;
  in = viewsOf(simulatedBars(4));
  in.views[0].camera = "cam7";
  EXPECT_THROW(solveLine(in), InputError);
  in = viewsOf(simulatedBars(4));
  in.views[0].circles[1].id = in.views[0].circles[0].id;
  EXPECT_THROW(solveLine(in), InputError);
  in = viewsOf(simulatedBars(4));
  in.views.push_back(in.views[0]);
  EXPECT_THROW(solveLine(in), InputError);
}

}  // namespace
}  // namespace spancal
