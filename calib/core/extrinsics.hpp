#pragma once
// The result every extrinsics solver returns (method R and method L alike), so that output
// writers, quality gates and reports need not know which method produced it.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "calib/core/camera.hpp"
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

// A camera's 1σ (docs/conventions.md, "A camera's 1σ"): the 3-D norm of the per-axis 1σ of its
// T_base_cam, i.e. √trace of the translation and of the rotation block of its covariance. The one
// quantity that the quality gates judge and that the error budget's total, `spancal compare`,
// `status`, the report and the demo print, always translation first.
struct CameraSigma {
  double translation_mm = 0;
  double rotation_arcsec = 0;
};
// Of a covariance of [dθ (rad), dt (mm)] as CameraExtrinsics::covariance; also of one source's
// share of it (the error budget's parts).
CameraSigma cameraSigma(const Eigen::Matrix<double, 6, 6>& covariance);

// 1σ of a camera's T_base_cam by source (cameraSigma of each source's share); the squares add
// up to the total, which is cameraSigma of the camera's covariance.
struct ErrorBudget {
  std::string camera;
  double noise_arcsec = 0, noise_mm = 0;            // detection noise (image residuals)
  double intrinsics_arcsec = 0, intrinsics_mm = 0;  // intrinsics of every camera
  double rod_arcsec = 0, rod_mm = 0;                // rod group offsets (method R)
  double target_arcsec = 0, target_mm = 0;          // plate scale (R), bar spacing (L)
  double total_arcsec = 0, total_mm = 0;
};

struct CameraExtrinsics {
  std::string camera;
  Pose T_base_cam = Pose::Identity();
  // Covariance of [dtheta (rad), dt (mm)] where the estimate is perturbed as
  // R = exp([dtheta]x) * R_hat, t = t_hat + dt, both in base coordinates; scaled by sigma0^2.
  // Zero for the base camera.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  // The same covariance conditional on every camera's intrinsics, held at `intrinsics` (Schur
  // complement of the joint covariance; without their consider terms where they were held):
  // what a rig check that holds these intrinsics tests its change against (docs/check.md).
  // Equals `covariance` when the intrinsics were exact. has_... = false: not known (a file
  // written before the field).
  bool has_covariance_given_intrinsics = false;
  Eigen::Matrix<double, 6, 6> covariance_given_intrinsics = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Vector3d sigma_rotation_arcsec = Eigen::Vector3d::Zero();  // sqrt(diag), about base x y z
  Eigen::Vector3d sigma_translation_mm = Eigen::Vector3d::Zero();   // sqrt(diag), base x y z
  int points = 0;                                                   // observations used
  double rms_px = 0;  // reprojection RMS over this camera's observations
  // Inputs with a stated 1σ (issue 12): the camera's intrinsics as the adjustment left them,
  // how far each moved in units of its prior σ (camera.hpp order), and their covariance after
  // the adjustment (marginal; zero rows for held components). intrinsics_refined = false:
  // the given intrinsics were used as they are.
  bool intrinsics_refined = false;
  CameraIntrinsics intrinsics;
  std::array<double, 10> intrinsics_shift_sigma{};
  IntrinsicsCovariance intrinsics_covariance = IntrinsicsCovariance::Zero();
  // The 1σ of T_base_cam by source; has_budget = false for the base camera and solutions
  // without covariance.
  bool has_budget = false;
  ErrorBudget budget;
  // This camera's own residual scale √(SSR/ν) per coordinate and its share ν of the solution's
  // dof (calib/core/residual_scale.hpp): what the rig check tests a check's residuals against.
  // 0 where unknown (another method, a file written before the field).
  double residual_sigma_px = 0;
  double residual_dof = 0;
};

// cameraSigma(c.covariance): zero for the base camera.
CameraSigma cameraSigma(const CameraExtrinsics& c);

struct ExtrinsicsSolution {
  std::string method;  // e.g. "R-closed-form", "R-joint", "L-linear", "L-bundle"
  std::string base_camera;
  std::vector<CameraExtrinsics> cameras;  // base camera included, identity
  std::vector<ViewResidual> views;
  double sigma0_px = 0;  // sqrt(SSR / dof): the residual scale the covariances carry
  int dof = 0;           // observations minus parameters
};

}  // namespace spancal
