#pragma once
// The truth the rendered studies measure a detector against: the image area centroid of a
// disc of the target plane (z = 0), through discImageCentroid (disc_projection.hpp).
#include <Eigen/Core>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/geometry/disc_projection.hpp"

namespace spancal::study {

// The disc centred at (x_mm, y_mm) of diameter_mm, seen at T_cam_target, with `rim_samples`
// points on its rim.
Eigen::Vector2d trueDiscCentroid(const CameraIntrinsics& K, const Pose& T_cam_target, double x_mm,
                                 double y_mm, double diameter_mm,
                                 int rim_samples = kDefaultRimSamples);

}  // namespace spancal::study
