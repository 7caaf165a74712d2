#include "calib/core/residual_scale.hpp"

#include <cmath>
#include <map>

#include "calib/core/method.hpp"

namespace spancal {

void setCameraResidualScales(ExtrinsicsSolution& s) {
  for (auto& c : s.cameras) c.residual_sigma_px = c.residual_dof = 0;
  // The method's table says whether its solution shares parameters among a placement's views
  // (method R's rod pose, method L's joint bundle) and how many.
  const MethodTraits* m = methodOfSolution(s.method);
  if (!m || !m->shares_placement_parameters(s.method) || s.views.empty()) return;
  std::map<int, double> placement_points;
  for (const auto& v : s.views) placement_points[v.placement] += v.points;
  // Parameters per placement: 6 for the rod pose; for the bar what the solution's dof leaves
  // after the cameras' poses (5 or 6).
  double per_placement = m->placement_parameters;
  if (per_placement == 0) {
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
