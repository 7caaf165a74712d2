#pragma once
// The free fit of method L's rig check (line_check.hpp), an adjustment on Ceres with the bar's
// own residuals (calib/line/bar_costs.hpp: eq. 7 with the display's roll, the area-centroid
// model in closed form): unknowns the whitened change z_c of every non-base camera — T_base_cam
// = exp([δθ]×) R_committed, t_committed + δt with δ_c = L_c z_c, Σ_c = L_c L_cᵀ the committed
// covariance — and each placement's bar (P_f, α, β, roll); the intrinsics and the bar's scale
// are blocks held constant (the committed camera models); each camera's residuals weighted by
// 1/σ of its committed residual scale, so that the information about z is in units of the
// committed calibration's. Internal to calib/check.
//
// The check's information about a camera's change, A_c, is the inverse of its marginal
// covariance over the bars and the other cameras (calib/optim/covariance.hpp,
// normalEquationCovariance), with a prior of information 1e-8 I on every z (one
// hundred-millionth of the committed calibration's) that keeps that covariance defined where
// the check does not determine a direction (a rotation about a bar seen once); the camera's own
// prior is taken back out. Its determined directions are the eigenvectors above 1e-6 of its
// largest eigenvalue: the fit steps each z only along those determined at its start
// (SubspaceManifold), as the Gauss–Newton it replaces did, so that a direction the data hardly
// see is not moved by noise.
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/core/pose.hpp"
#include "calib/line/line_types.hpp"
#include "calib/target/bar_target.hpp"

namespace spancal::check_detail {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// A direction whose information is below this fraction of the camera's largest is not
// determined.
inline constexpr double kRankTolerance = 1e-6;

// The determined directions of a camera's information A (symmetric, positive semi-definite):
// the eigenvectors above kRankTolerance of the largest eigenvalue (and above 1e-12), as columns.
struct Spectrum {
  Eigen::MatrixXd vectors;
  Eigen::VectorXd values;
};
Spectrum determinedDirections(const Mat6& A);

struct FreeFitCamera {
  const CameraIntrinsics* intrinsics = nullptr;
  Pose committed = Pose::Identity();  // T_base_cam
  bool free = false;                  // false: the base camera, held at `committed`
  Mat6 L = Mat6::Identity();          // committed covariance factor (free cameras)
  double weight = 1;                  // 1 / σ of the camera's residuals
};

struct FreeFitResult {
  std::map<std::string, Vec6> z;  // free cameras: the change at the fit's minimum
  // Free cameras: A_c at the minimum; empty when the covariance could not be formed (then no
  // camera's change is judged).
  std::map<std::string, Mat6> information;
  // Every camera: its image residuals' unweighted sum of squares (px²) and their leverage in
  // the fit (check_common.hpp: rowLeverage).
  std::map<std::string, double> ssr_px2, leverage;
};

// `views`: the views to fit (each camera in `cameras`), `bars`: every placement of them, the
// start (the fixed fit's). The fit starts at z = 0.
FreeFitResult fitFreeChanges(const BarTarget& target, const std::vector<TargetView>& views,
                             const std::map<std::string, FreeFitCamera>& cameras,
                             const std::vector<BarPlacement>& bars);

}  // namespace spancal::check_detail
