#pragma once
// Two-view relative pose from an essential matrix, as method L's linear step uses it
// (Liu, Zhang, Wei 2008, section 2.3, eqs. 2-6; the normalised eight-point algorithm and the
// decomposition follow Hartley & Zisserman, Multiple View Geometry, 2nd ed., sections 11.2
// and 9.6).
//
// Convention: X_b = R X_a + t (R, t map frame a into frame b: T_b_a), normalised image points
// x_a, x_b, and x_b^T E x_a = 0 with E = [t]x R.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "calib/core/pose.hpp"

namespace spancal {

struct EightPointResult {
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();  // projected to singular values (1, 1, 0)
  // Singular values of the conditioned 9-column design matrix, descending. A well-posed
  // problem has exactly one near-zero value; s[7] / s[0] near zero flags a degenerate
  // configuration (coplanar points, all points in an epipolar plane).
  std::array<double, 9> design_singular_values{};
};

// Normalised eight-point. Throws SolveError with fewer than 8 correspondences.
EightPointResult essentialEightPoint(const std::vector<Eigen::Vector2d>& xa,
                                     const std::vector<Eigen::Vector2d>& xb);

// The four (R, t) of E = U diag(1,1,0) V^T ([U W V^T | +-u3], [U W^T V^T | +-u3], the
// paper's eq. 4) and the one that puts the most correspondences in front of both cameras;
// |t| = 1. Throws SolveError when no candidate has a majority of points in front.
struct RelativePose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  int in_front = 0;  // correspondences in front of both cameras for the chosen candidate
};
RelativePose decomposeEssential(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector2d>& xa,
                                const std::vector<Eigen::Vector2d>& xb);

// Linear (DLT) triangulation from any number of views: T_cam_base[i] maps base into view i,
// xn[i] its normalised image point.
Eigen::Vector3d triangulate(const std::vector<Pose>& T_cam_base,
                            const std::vector<Eigen::Vector2d>& xn);

}  // namespace spancal
