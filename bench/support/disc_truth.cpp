#include "bench/support/disc_truth.hpp"

namespace spancal::study {

Eigen::Vector2d trueDiscCentroid(const CameraIntrinsics& K, const Pose& T_cam_target, double x_mm,
                                 double y_mm, double diameter_mm, int rim_samples) {
  const auto lin = K.linearArray();
  const auto dist = K.dist.asArray();
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T_cam_target.rotation();
  const Eigen::Vector3d t = T_cam_target.translation();
  double px[2];
  discImageCentroid(lin.data(), dist.data(), R.data(), t.data(), x_mm, y_mm, diameter_mm, px,
                    rim_samples);
  return {px[0], px[1]};
}

}  // namespace spancal::study
