#pragma once
// Plane-to-image homography by the normalised direct linear transform (Hartley & Zisserman,
// Multiple View Geometry, alg. 4.2), the SVD initial value of method R's step 1 (Wu et al.
// 2018, eq. 2: s [u v 1]^T = H [X_o Y_o 1]^T). Here the image side is given in undistorted
// normalised coordinates (K and distortion removed), so H = [r1 r2 t] up to scale (eq. 1).
//
// Minimal solver only: no outlier rejection, no refinement (the pose refinement in
// calib/optim does the Levenberg-Marquardt step of the paper, with distortion).
#include <Eigen/Core>
#include <vector>

namespace spancal {

// H maps plane (X, Y, 1) to image (x, y, 1) up to scale, normalised so that ||H||_F = 1 and
// H(2,2) >= 0. Needs >= 4 correspondences, not all on one line;
// throws SolveError when fewer than 4 are given or the points are (nearly) collinear.
Eigen::Matrix3d homographyDlt(const std::vector<Eigen::Vector2d>& plane,
                              const std::vector<Eigen::Vector2d>& image);

}  // namespace spancal
