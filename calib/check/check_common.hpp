#pragma once
// What the two methods' rig checks (rig_check.hpp, line_check.hpp) share: the fit test's
// reference per camera, the change of a pose in the covariance convention, and the operator's
// verdict and summary from the per-camera answers. Internal to calib/check.
#include <map>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "calib/check/rig_check.hpp"
#include "calib/core/extrinsics.hpp"
#include "calib/core/pose.hpp"
#include "calib/optim/observation.hpp"

namespace spancal::check_detail {

std::string fmt(const char* f, double a, double b = 0, double c = 0);

// δ = (dθ, dt) of `now` against `committed` (calib/core/extrinsics.hpp's convention).
Eigen::Matrix<double, 6, 1> changeOf(const Pose& committed, const Pose& now);

// `T` changed by δ = (dθ, dt) in that convention: R = exp([dθ]×) R_T, t = t_T + dt.
Pose changedPose(const Pose& T, const Eigen::Matrix<double, 6, 1>& d);

// The cameras a check's free fit can place: those reachable from the base camera through
// placements seen together (calib/optim/camera_chain.hpp), the base included; empty when the
// base saw none of `views`.
std::set<std::string> linkedToBase(const std::vector<TargetView>& views, const std::string& base);

// 1σ of a 3×3 covariance along v (RMS over the axes when v = 0).
double sigmaAlong(const Eigen::Matrix3d& cov, const Eigen::Vector3d& v);

// The fit test's reference per camera: its own residual scale in the committed calibration and
// the dof it was estimated from. Files written before the per-camera field: reconstructed from
// the file's per-view residuals; without those, the pooled σ0; without that, no fit test.
struct FitReference {
  double sigma_px = 0, dof = 0;
  std::string source;
};
std::map<std::string, FitReference> fitReferences(const ExtrinsicsSolution& committed);

// cc's rotation and translation of cc.change, and their 1σ along it from cc.change_covariance.
void sizeChange(CameraCheck& cc);

// Leverage of each residual row of a least-squares fit with Jacobian J (rows whitened as the fit
// weighs them): the diagonal of the hat matrix J (JᵀJ)⁺ Jᵀ. A camera's residuals have, in
// expectation, (their count − the sum of their leverages) degrees of freedom; the leverages sum
// to the rank of J. Columns are scaled to unit norm first; directions whose scaled information
// is below 1e-6 of the largest count as undetermined (no leverage).
Eigen::VectorXd rowLeverage(const Eigen::MatrixXd& J);

// The fit test of one camera (docs/check.md): its residual scale now, cc.fit_sigma_px from
// cc.fit_dof, against its reference by an F test at level `alpha`. Fills cc's fit_* fields and
// returns whether the camera misfits (false when it has no reference or no dof: not tested).
bool fitTest(CameraCheck& cc, const std::map<std::string, FitReference>& reference,
             const std::string& camera, double alpha);

// Sets cc.verdict and cc.message from its tests (the change test made when change_determined;
// `misfit`: the fit test failed) and returns whether it moved.
void judgeCamera(CameraCheck& cc, bool misfit);

// The check's verdict and summary from its cameras (a camera without a message: cannot tell).
void concludeCheck(RigCheck& out);

}  // namespace spancal::check_detail
