#include "calib/core/residual_scale.hpp"

#include <cmath>
#include <map>

namespace spancal {

void setCameraResidualScales(ExtrinsicsSolution& s) {
  for (auto& c : s.cameras) c.residual_sigma_px = c.residual_dof = 0;
  if (s.method.rfind("R", 0) != 0 || s.views.empty()) return;
  std::map<int, double> placement_points;
  for (const auto& v : s.views) placement_points[v.placement] += v.points;
  std::map<std::string, double> ssr, points, rod_share;
  for (const auto& v : s.views) {
    ssr[v.camera] += v.rms_px * v.rms_px * v.points;
    points[v.camera] += v.points;
    if (placement_points[v.placement] > 0)
      rod_share[v.camera] += 6.0 * v.points / placement_points[v.placement];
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
