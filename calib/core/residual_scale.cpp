#include "calib/core/residual_scale.hpp"

#include <cmath>
#include <map>

namespace spancal {

void setCameraResidualScales(ExtrinsicsSolution& s) {
  for (auto& c : s.cameras) c.residual_sigma_px = c.residual_dof = 0;
  // Method R's rod pose and method L's joint bundle ("L-bundle": P_f, α, β and, with the
  // area-centroid model, the display's roll) are shared by a placement's views; the pair-wise
  // scheme repeats the base camera's views per pair and has no such split.
  const bool rod = s.method.rfind("R", 0) == 0, bar = s.method == "L-bundle";
  if ((!rod && !bar) || s.views.empty()) return;
  std::map<int, double> placement_points;
  for (const auto& v : s.views) placement_points[v.placement] += v.points;
  // Parameters per placement: 6 for the rod pose; for the bar what the solution's dof leaves
  // after the cameras' poses (5 or 6).
  double per_placement = 6;
  if (bar) {
    double n = 0;
    for (const auto& v : s.views) n += v.points;
    const double cams = static_cast<double>(s.cameras.size()) - 1;
    per_placement = std::round((2 * n - s.dof - 6 * cams) / placement_points.size());
    if (per_placement != 5 && per_placement != 6) return;  // not a dof count this model gives
  }
  std::map<std::string, double> ssr, points, rod_share;
  for (const auto& v : s.views) {
    ssr[v.camera] += v.rms_px * v.rms_px * v.points;
    points[v.camera] += v.points;
    if (placement_points[v.placement] > 0)
      rod_share[v.camera] += per_placement * v.points / placement_points[v.placement];
  }
  for (auto& c : s.cameras) {
    if (!points.count(c.camera)) continue;
    const double dof =
        2 * points[c.camera] - rod_share[c.camera] - (c.camera == s.base_camera ? 0 : 6);
    if (!(dof > 0)) continue;
    c.residual_dof = dof;
    c.residual_sigma_px = std::sqrt(ssr[c.camera] / dof);
  }
}

}  // namespace spancal
