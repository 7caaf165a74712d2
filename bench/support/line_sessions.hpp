#pragma once
// What the rendered method-L studies share (study_line_rendered, study_line_tolerances): the
// session of the paper's rig with the bar placed by hand, rendered, and the truth of a view.
#include <Eigen/Core>

#include "calib/line/line_simulation.hpp"

namespace spancal::study {

// Session `trial` (seeded 7000 + trial): `placements` free placements, all rendered at these
// settings, no evaluation placements, the true area centroids (the noise is in the images).
LineSimConfig renderedFreeSession(int trial, int placements, double noise_grey, double blur_px,
                                  int supersample);

// The bar's true pose in `camera` at `placement` (T_cam_target).
Pose barInCamera(const BarTarget& target, const LineSimPlacement& placement,
                 const LineSimCamera& camera);
// The true image area centroid of the disc at x_mm along the bar seen at T_cam_target.
Eigen::Vector2d trueBarCentroid(const CameraIntrinsics& K, const Pose& T_cam_target, double x_mm,
                                double diameter_mm);

}  // namespace spancal::study
