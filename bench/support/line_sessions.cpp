#include "bench/support/line_sessions.hpp"

#include "bench/support/disc_truth.hpp"

namespace spancal::study {

LineSimConfig renderedFreeSession(int trial, int placements, double noise_grey, double blur_px,
                                  int supersample) {
  LineSimConfig cfg;
  cfg.seed = 7000 + static_cast<std::uint64_t>(trial);
  cfg.placements = placements;
  cfg.evaluation_placements = 0;
  cfg.noise_px = 0;
  cfg.centre = SimCentreModel::AreaCentroid;
  cfg.free.enabled = true;
  cfg.render = true;
  cfg.render_options = RenderOptions{supersample, blur_px, noise_grey, 8, 1, 0, 0};
  return cfg;
}

Pose barInCamera(const BarTarget& target, const LineSimPlacement& placement,
                 const LineSimCamera& camera) {
  Pose T_base_target;
  barScene(target, placement, 0, 0, &T_base_target);
  return camera.T_base_cam.inverse() * T_base_target;
}

Eigen::Vector2d trueBarCentroid(const CameraIntrinsics& K, const Pose& T_cam_target, double x_mm,
                                double diameter_mm) {
  return trueDiscCentroid(K, T_cam_target, x_mm, 0.0, diameter_mm, 64);
}

}  // namespace spancal::study
