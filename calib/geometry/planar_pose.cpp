#include "calib/geometry/planar_pose.hpp"

#include <Eigen/SVD>
#include <cmath>

#include "calib/core/error.hpp"
#include "calib/geometry/homography.hpp"

namespace spancal {

Pose poseFromHomography(const Eigen::Matrix3d& H) {
  const double n1 = H.col(0).norm(), n2 = H.col(1).norm();
  if (!(n1 > 0 && n2 > 0) || !std::isfinite(n1 + n2))
    throw SolveError("pose from homography: the homography is singular");
  double lambda = 0.5 * (1.0 / n1 + 1.0 / n2);
  if (H(2, 2) < 0) lambda = -lambda;  // t_z = lambda * H(2,2) must be positive
  const Eigen::Vector3d r1 = lambda * H.col(0), r2 = lambda * H.col(1);
  Eigen::Matrix3d Q;
  Q << r1, r2, r1.cross(r2);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(Q, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d U = svd.matrixU();
    U.col(2) = -U.col(2);
    R = U * svd.matrixV().transpose();
  }
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = lambda * H.col(2);
  return T;
}

Pose planarPoseInitial(const CameraIntrinsics& cam, const std::vector<Eigen::Vector2d>& plane,
                       const std::vector<Eigen::Vector2d>& pixels) {
  std::vector<Eigen::Vector2d> xn;
  xn.reserve(pixels.size());
  for (const auto& p : pixels) xn.push_back(cam.pixelToNormalised(p));
  return poseFromHomography(homographyDlt(plane, xn));
}

}  // namespace spancal
