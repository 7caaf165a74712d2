#pragma once
// Rigid alignment of two corresponding 3-D point sets, method R step 3 (Wu et al. 2018,
// eq. 6: [X_c1 Y_c1 Z_c1 1]^T = [R t] [X_c2 Y_c2 Z_c2 1]^T), solved in closed form by the SVD
// method of Arun/Horn/Umeyama (Umeyama 1991, "Least-squares estimation of transformation
// parameters between two point patterns", eqs. 34-42, without scale).
//
// This closed form IS the least-squares minimiser of the 3-D residual sum ||a_i - (R b_i + t)||²,
// so the paper's subsequent LM on that residual cannot improve it; it is not repeated here.
// (The joint adjustment in calib/rod minimises the image residual instead.)
#include <Eigen/Core>
#include <vector>

#include "calib/core/pose.hpp"

namespace spancal {

struct PointSetAlignment {
  Pose T_a_b = Pose::Identity();  // a_i ≈ T_a_b * b_i
  double rms_mm = 0;              // RMS of ||a_i - T_a_b b_i||
};

// Needs >= 3 non-collinear points; throws SolveError otherwise or on size mismatch.
PointSetAlignment alignPointSets(const std::vector<Eigen::Vector3d>& a,
                                 const std::vector<Eigen::Vector3d>& b);

}  // namespace spancal
