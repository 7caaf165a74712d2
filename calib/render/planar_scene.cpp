#include "calib/render/planar_scene.hpp"

namespace spancal {

PlanarScene sceneFromCircleGrid(const CircleGridTarget& target) {
  const auto& c = target.config();
  PlanarScene s;
  Eigen::Vector2d lo(0, 0), hi(0, 0);
  for (const auto& t : target.circles()) {
    s.discs.push_back({t.centre_target, t.diameter_mm});
    lo = lo.cwiseMin(t.centre_target.head<2>());
    hi = hi.cwiseMax(t.centre_target.head<2>());
  }
  const Eigen::Vector2d m(c.plate_margin_mm, c.plate_margin_mm);
  s.plate_mm = Eigen::AlignedBox2d(lo - m, hi + m);
  const bool white_on_black = c.polarity == Polarity::WhiteOnBlack;
  s.plate_level = white_on_black ? 0.08 : 0.85;
  s.disc_level = white_on_black ? 0.85 : 0.08;
  s.background_level = 0.25;
  return s;
}

}  // namespace spancal
