#pragma once
// The result every extrinsics solver returns (method R and method L alike), so that output
// writers, quality gates and reports need not know which method produced it.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "calib/core/pose.hpp"

namespace spancal {

// Residuals of one image (one camera in one placement).
struct ViewResidual {
  int placement = 0;   // placement index as in the session
  std::string camera;  // camera name
  int points = 0;
  double rms_px = 0;
  double max_px = 0;
};

struct CameraExtrinsics {
  std::string camera;
  Pose T_base_cam = Pose::Identity();
  // Covariance of [dtheta (rad), dt (mm)] where the estimate is perturbed as
  // R = exp([dtheta]x) * R_hat, t = t_hat + dt, both in base coordinates; scaled by sigma0^2.
  // Zero for the base camera.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Vector3d sigma_rotation_arcsec = Eigen::Vector3d::Zero();  // sqrt(diag), about base x y z
  Eigen::Vector3d sigma_translation_mm = Eigen::Vector3d::Zero();   // sqrt(diag), base x y z
  int points = 0;                                                   // observations used
  double rms_px = 0;  // reprojection RMS over this camera's observations
  // This camera's own residual scale √(SSR/ν) per coordinate and its share ν of the solution's
  // dof (calib/core/residual_scale.hpp): what the rig check tests a check's residuals against.
  // 0 where unknown (another method, a file written before the field).
  double residual_sigma_px = 0;
  double residual_dof = 0;
};

struct ExtrinsicsSolution {
  std::string method;  // e.g. "R-closed-form", "R-joint", "L-linear", "L-bundle"
  std::string base_camera;
  std::vector<CameraExtrinsics> cameras;  // base camera included, identity
  std::vector<ViewResidual> views;
  double sigma0_px = 0;  // sqrt(SSR / dof): the residual scale the covariances carry
  int dof = 0;           // observations minus parameters
};

}  // namespace spancal
