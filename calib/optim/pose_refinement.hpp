#pragma once
// Per-camera target pose, method R step 1 (Wu et al. 2018, eqs. 1-2): homography initial value
// (calib/geometry/planar_pose.hpp), then Levenberg-Marquardt on the image reprojection error
// WITH distortion (the paper refines H; refining the pose with the full camera model is the
// same step done right). The centre model (observation.hpp) selects the bias-corrected disc
// centroid (default) or the papers' projected centre.
#include <Eigen/Core>
#include <string>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"
#include "calib/optim/covariance.hpp"
#include "calib/optim/observation.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal {

struct TargetPoseOptions {
  CentreModel centre_model = CentreModel::AreaCentroid;
  double huber_px = 0;  // > 0: Huber loss with this scale; 0: plain least squares
  int max_iterations = 100;
};

struct TargetPoseResult {
  Pose T_cam_target = Pose::Identity();
  int points = 0;
  double rms_px = 0, max_px = 0;
  double sigma0_px = 0;  // sqrt(SSR / (2n - 6))
  // Perturbation covariance (covariance.hpp) in camera coordinates, scaled by sigma0².
  Matrix6d covariance = Matrix6d::Zero();
};

// Homography + LM. `who` names the view in error messages (e.g. "camera cam2, placement 3").
// Throws SolveError: fewer than 4 circles, unknown or repeated circle id, non-finite data,
// degenerate geometry, target behind the camera, or no convergence.
TargetPoseResult estimateTargetPose(const CameraIntrinsics& cam, const CircleGridTarget& target,
                                    const CircleObservations& obs, const TargetPoseOptions& opt,
                                    const std::string& who);

// LM only, from a given initial pose.
TargetPoseResult refineTargetPose(const CameraIntrinsics& cam, const CircleGridTarget& target,
                                  const CircleObservations& obs, const Pose& initial,
                                  const TargetPoseOptions& opt, const std::string& who);

// Throws SolveError naming `who` unless obs has >= 4 distinct, known, finite circles.
void checkViewObservations(const CircleGridTarget& target, const CircleObservations& obs,
                           const std::string& who);

}  // namespace spancal

namespace spancal {

// Model prediction of one circle's measured centre (px) through T_cam_target.
Eigen::Vector2d predictCircleCentre(const CameraIntrinsics& cam, const TargetCircle& circle,
                                    const Pose& T_cam_target, CentreModel model);

// Residual statistics of one view under T_cam_target (predicted − observed).
struct ViewFit {
  int points = 0;
  double ssr_px2 = 0, rms_px = 0, max_px = 0;
};
ViewFit viewFit(const CameraIntrinsics& cam, const CircleGridTarget& target,
                const CircleObservations& obs, const Pose& T_cam_target, CentreModel model);

}  // namespace spancal
