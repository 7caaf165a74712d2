#pragma once
// Intrinsics from ≥ 10 views of the circle-grid target (Zhang 2000's set-up: a planar target
// in several attitudes). Initial value from cv::calibrateCamera on the detected centres, then
// our own Levenberg-Marquardt over intrinsics and every view's pose with the disc-centroid
// model of calib/geometry/disc_projection.hpp: cv::calibrateCamera models a detected centre as
// the projection of the circle centre, which is off by the perspective bias (~0.2-1 px here),
// and that bias leaks into the focal length and distortion.
#include <string>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/optim/observation.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal {

struct IntrinsicsOptions {
  CentreModel centre_model = CentreModel::AreaCentroid;
  bool fix_skew = true;  // most industrial sensors: square pixels in a rectangular grid
  bool fix_k3 = true;    // k3 only with strong wide-angle distortion and many views
  int min_views = 10;
  int max_iterations = 100;
};

struct IntrinsicsViewResult {
  int view = 0;  // index into the input
  int points = 0;
  double rms_px = 0;
  Pose T_cam_target = Pose::Identity();
};

struct IntrinsicsCalibration {
  CameraIntrinsics intrinsics;
  std::vector<IntrinsicsViewResult> views;
  double rms_px = 0;
  // 1σ (scaled by the residual) of fx fy cx cy skew k1 k2 p1 p2 k3 (0 where held fixed).
  std::array<double, 10> sigma{};
  // Their covariance (same order, px and unitless, scaled by sigma0^2; zero rows where fixed):
  // what an intrinsics file carries so the extrinsic solve can weigh it (calib/io/intrinsics_file).
  Eigen::Matrix<double, 10, 10> covariance = Eigen::Matrix<double, 10, 10>::Zero();
  CameraIntrinsics opencv_initial;  // cv::calibrateCamera's answer, for comparison
};

// Throws InputError with fewer than min_views views, or a view with fewer than 6 circles
// (named by its index), SolveError when the fit does not converge.
IntrinsicsCalibration calibrateIntrinsics(const CircleGridTarget& target,
                                          const std::vector<CircleObservations>& views,
                                          int image_width, int image_height,
                                          const IntrinsicsOptions& options = {});

}  // namespace spancal
