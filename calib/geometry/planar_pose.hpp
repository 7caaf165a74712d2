#pragma once
// Pose of a plane from its homography, method R step 1 (Wu et al. 2018, eqs. 1-2; Zhang 2000,
// "A flexible new technique for camera calibration", sec. 3.1 and appendix C).
//
// With H = λ [r1 r2 t] mapping target (X, Y, 1) to undistorted normalised image coordinates,
// λ = 1/||h1|| (the mean of 1/||h1|| and 1/||h2||, which is less sensitive to noise), the sign
// chosen so the target lies in front of the camera (t_z > 0), r3 = r1 × r2, and the nearest
// rotation to [r1 r2 r3] in the Frobenius norm taken by SVD (Zhang, appendix C).
#include <Eigen/Core>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/core/pose.hpp"

namespace spancal {

// T_cam_target from a normalised-coordinate homography. Throws SolveError if H is singular.
Pose poseFromHomography(const Eigen::Matrix3d& H_normalised);

// Convenience: T_cam_target from target-plane points (X, Y) and their pixels, through the
// homography above (pixels undistorted with the intrinsics). Initial value only — refine it
// with calib/optim/pose_refinement.hpp.
Pose planarPoseInitial(const CameraIntrinsics& cam, const std::vector<Eigen::Vector2d>& plane,
                       const std::vector<Eigen::Vector2d>& pixels);

}  // namespace spancal
