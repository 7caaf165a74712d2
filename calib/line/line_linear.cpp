#include "calib/line/line_linear.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "calib/core/error.hpp"

namespace spancal {

namespace {
std::string sci(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2g", v);
  return b;
}
}  // namespace

CompletedView completeView(const BarTarget& target, const CameraIntrinsics& intrinsics,
                           const TargetView& view, CompletionMethod method) {
  if (view.circles.size() < 3)
    throw SolveError("camera " + view.camera + ", placement " + std::to_string(view.placement) +
                     ": " + std::to_string(view.circles.size()) +
                     " bar points detected, at least 3 are needed to complete the bar's image");
  std::vector<double> s;
  std::vector<Eigen::Vector2d> xn;
  for (const auto& p : view.circles) {
    if (p.id < 0 || p.id >= target.size())
      throw InputError("camera " + view.camera + ", placement " + std::to_string(view.placement) +
                       ": point id " + std::to_string(p.id) + " is not on the bar");
    s.push_back(target.position(p.id));
    xn.push_back(intrinsics.pixelToNormalised(p.centre_px));
  }
  CompletedView out;
  out.placement = view.placement;
  out.camera = view.camera;
  out.map = fitLineMap(method, s, xn);
  for (int k = 0; k < target.size(); ++k) out.xn.push_back(out.map(target.position(k)));
  return out;
}

BarPlacement fitPlacement(const BarTarget& target, int placement,
                          const std::vector<Eigen::Vector3d>& points_base) {
  const int n = static_cast<int>(points_base.size());
  double s_mean = 0;
  Eigen::Vector3d X_mean = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k)
    s_mean += target.position(k) / n, X_mean += points_base[static_cast<size_t>(k)] / n;
  double ss = 0;
  Eigen::Vector3d sx = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const double ds = target.position(k) - s_mean;
    ss += ds * ds;
    sx += ds * (points_base[static_cast<size_t>(k)] - X_mean);
  }
  BarPlacement b;
  b.placement = placement;
  const Eigen::Vector3d d = sx / ss;
  b.setDirection(d);
  b.first = X_mean - s_mean * b.direction();
  return b;
}

BarPlacement placementFromViews(const BarTarget& target, const std::vector<CompletedView>& views,
                                const std::map<std::string, Pose>& T_base_cam) {
  std::vector<Pose> T_cam_base;
  for (const auto& v : views) T_cam_base.push_back(T_base_cam.at(v.camera).inverse());
  std::vector<Eigen::Vector3d> X;
  for (int k = 0; k < target.size(); ++k) {
    std::vector<Eigen::Vector2d> xn;
    for (const auto& v : views) xn.push_back(v.xn[static_cast<size_t>(k)]);
    X.push_back(triangulate(T_cam_base, xn));
  }
  return fitPlacement(target, views.front().placement, X);
}

PairLinearResult solvePairLinear(const BarTarget& target, const std::vector<CompletedView>& views_a,
                                 const std::vector<CompletedView>& views_b,
                                 const LineLinearOptions& options) {
  const std::string cams =
      views_a.empty() || views_b.empty()
          ? std::string("cameras")
          : "cameras " + views_a.front().camera + " and " + views_b.front().camera;
  std::vector<std::pair<const CompletedView*, const CompletedView*>> common;
  for (const auto& a : views_a)
    for (const auto& b : views_b)
      if (a.placement == b.placement) common.emplace_back(&a, &b);
  if (common.size() < 2)
    throw SolveError(cams + ": " + std::to_string(common.size()) +
                     " placement(s) seen by both; method L needs at least 2 non-parallel "
                     "placements of the bar");
  std::vector<Eigen::Vector2d> xa, xb;
  for (const auto& [a, b] : common) {
    xa.insert(xa.end(), a->xn.begin(), a->xn.end());
    xb.insert(xb.end(), b->xn.begin(), b->xn.end());
  }
  PairLinearResult out;
  out.eight_point = essentialEightPoint(xa, xb);
  const auto& sv = out.eight_point.design_singular_values;
  const double conditioning = sv[7] / sv[0];
  if (!(conditioning >= options.min_design_conditioning))
    throw SolveError(
        cams + ": the " + std::to_string(common.size()) +
        " placements do not determine the essential matrix (second-smallest singular value " +
        sci(conditioning) + " of the largest, below " + sci(options.min_design_conditioning) +
        "): the bars lie in one plane (e.g. parallel placements) or in planes through the "
        "baseline; place the bar in more orientations, tilted towards and away from the "
        "cameras");
  const RelativePose rel = decomposeEssential(out.eight_point.E, xa, xb);

  // Unit-baseline reconstruction, then the scale from the known point positions.
  Pose T_b_a = Pose::Identity();
  T_b_a.linear() = rel.R;
  T_b_a.translation() = rel.t;
  const std::vector<Pose> views{Pose::Identity(), T_b_a};
  double num = 0, den = 0;
  std::vector<std::vector<Eigen::Vector3d>> recon;
  for (const auto& [a, b] : common) {
    std::vector<Eigen::Vector3d> X;
    for (int k = 0; k < target.size(); ++k)
      X.push_back(
          triangulate(views, {a->xn[static_cast<size_t>(k)], b->xn[static_cast<size_t>(k)]}));
    // Spread of the reconstruction along the bar (about its centroid) against the true
    // positions: the least-squares scale over every point.
    const BarPlacement unit = fitPlacement(target, a->placement, X);
    Eigen::Vector3d X_mean = Eigen::Vector3d::Zero();
    for (const auto& p : X) X_mean += p / static_cast<double>(X.size());
    const double s_mean = 0.5 * target.length();
    for (int k = 0; k < target.size(); ++k) {
      const double u = (X[static_cast<size_t>(k)] - X_mean).dot(unit.direction());
      num += u * (target.position(k) - s_mean);
      den += u * u;
    }
    recon.push_back(std::move(X));
  }
  if (!(den > 0 && num > 0))
    throw SolveError(cams + ": the reconstruction of the bar has no extent; cannot fix the scale");
  const double scale = num / den;
  T_b_a.translation() *= scale;
  out.T_a_b = T_b_a.inverse();
  for (size_t i = 0; i < common.size(); ++i) {
    for (auto& X : recon[i]) X *= scale;
    out.placements.push_back(fitPlacement(target, common[i].first->placement, recon[i]));
  }
  double spread = 0;
  for (const auto& p : out.placements)
    for (const auto& q : out.placements)
      spread = std::max(
          spread, std::acos(std::clamp(std::abs(p.direction().dot(q.direction())), 0.0, 1.0)));
  out.direction_spread_deg = spread * 180.0 / M_PI;
  if (out.direction_spread_deg < options.min_direction_spread_deg)
    throw SolveError(cams + ": all " + std::to_string(common.size()) +
                     " placements are parallel (largest angle between two bars " +
                     std::to_string(out.direction_spread_deg) + " deg, below " +
                     std::to_string(options.min_direction_spread_deg) +
                     " deg); turn the bar between placements");
  return out;
}

}  // namespace spancal
