#pragma once
// Ground truth for a rendered disc: area, area centroid and second central moments of its
// exact image, by quadrature over the disc on the plane with the Jacobian of the full camera
// map (pinhole + distortion): ∬_image f du dv = ∬_disc f(π(X)) |det ∂π/∂X| dX.
// Gauss–Legendre in radius, trapezoid in angle (periodic: geometric convergence). Independent
// of the renderer's supersampling, so it checks it, and of calib/geometry's contour integral.
#include <Eigen/Core>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/render/planar_scene.hpp"

namespace spancal {

struct DiscImage {
  double area_px = 0;                                              // px²
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();           // area centroid
  Eigen::Matrix2d second_moments_px = Eigen::Matrix2d::Zero();     // central, px²
  Eigen::Vector2d centre_projection_px = Eigen::Vector2d::Zero();  // image of the disc centre
  bool in_front = false;      // the whole disc lies in front of the camera
  bool inside_image = false;  // the whole image of the rim lies inside the image
};

DiscImage imageOfDisc(const CameraIntrinsics& cam, const Pose& T_cam_target, const Disc& disc,
                      int radial_nodes = 16, int angular_nodes = 96);

}  // namespace spancal
