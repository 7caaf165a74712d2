#include "calib/optim/pose_refinement.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <set>

#include "calib/core/error.hpp"
#include "calib/geometry/planar_pose.hpp"
#include "calib/optim/reprojection_costs.hpp"
#include "calib/optim/solver_options.hpp"

namespace spancal {

void checkViewObservations(const CircleGridTarget& target, const CircleObservations& obs,
                           const std::string& who) {
  if (obs.size() < 4)
    throw SolveError(who + ": " + std::to_string(obs.size()) +
                     " circles observed; a target pose needs at least 4");
  std::set<int> seen;
  for (const auto& o : obs) {
    if (o.id < 0 || o.id >= target.size())
      throw SolveError(who + ": circle id " + std::to_string(o.id) + " is not on the " +
                       std::to_string(target.size()) + "-circle target");
    if (!seen.insert(o.id).second)
      throw SolveError(who + ": circle id " + std::to_string(o.id) + " is observed twice");
    if (!o.centre_px.allFinite())
      throw SolveError(who + ": circle " + std::to_string(o.id) + " has a non-finite centre");
  }
}

TargetPoseResult estimateTargetPose(const CameraIntrinsics& cam, const CircleGridTarget& target,
                                    const CircleObservations& obs, const TargetPoseOptions& opt,
                                    const std::string& who) {
  checkViewObservations(target, obs, who);
  std::vector<Eigen::Vector2d> plane, px;
  for (const auto& o : obs) {
    plane.push_back(target.circle(o.id).centre_target.head<2>());
    px.push_back(o.centre_px);
  }
  Pose initial;
  try {
    initial = planarPoseInitial(cam, plane, px);
  } catch (const SolveError& e) {
    throw SolveError(who + ": " + e.what());
  }
  return refineTargetPose(cam, target, obs, initial, opt, who);
}

TargetPoseResult refineTargetPose(const CameraIntrinsics& cam, const CircleGridTarget& target,
                                  const CircleObservations& obs, const Pose& initial,
                                  const TargetPoseOptions& opt, const std::string& who) {
  checkViewObservations(target, obs, who);
  Pose6 x = pose6FromPose(initial);
  ceres::Problem problem;
  const FixedIntrinsics K = FixedIntrinsics::of(cam);
  for (const auto& o : obs) {
    const TargetCircle& c = target.circle(o.id);
    problem.AddResidualBlock(
        makeReprojectionCost<ViewPoseCost>(
            opt.centre_model,
            circlePoint(c.centre_target.x(), c.centre_target.y(), c.diameter_mm, o.centre_px), K),
        opt.huber_px > 0 ? new ceres::HuberLoss(opt.huber_px) : nullptr, x.data());
  }
  const ceres::Solver::Options so = singleBlockAdjustment(opt.max_iterations).solverOptions();
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable() || !std::isfinite(summary.final_cost))
    throw SolveError(who + ": target pose refinement failed: " + summary.message);

  TargetPoseResult r;
  r.T_cam_target = poseFromPose6(x);
  if (r.T_cam_target.translation().z() <= 0)
    throw SolveError(who + ": the refined target pose lies behind the camera");
  r.points = static_cast<int>(obs.size());
  std::vector<double> res;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), nullptr, &res, nullptr, nullptr);
  double ss = 0;
  for (size_t k = 0; k + 1 < res.size(); k += 2) {
    const double e2 = res[k] * res[k] + res[k + 1] * res[k + 1];
    ss += e2;
    r.max_px = std::max(r.max_px, std::sqrt(e2));
  }
  r.rms_px = std::sqrt(ss / r.points);
  const int dof = 2 * r.points - 6;
  r.sigma0_px = dof > 0 ? std::sqrt(ss / dof) : 0;
  // A pose the data do not determine throws here: an error, never a zero covariance.
  if (dof > 0) r.covariance = poseCovariances(problem, {x.data()}, who)[0] * (ss / dof);
  return r;
}

}  // namespace spancal

namespace spancal {

Eigen::Vector2d predictCircleCentre(const CameraIntrinsics& cam, const TargetCircle& c,
                                    const Pose& T, CentreModel model) {
  if (model == CentreModel::ProjectedCentre) return cam.project(T * c.centre_target);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.rotation();
  const Eigen::Vector3d t = T.translation();
  const auto lin = cam.linearArray();
  const auto dist = cam.dist.asArray();
  Eigen::Vector2d px;
  discImageCentroid(lin.data(), dist.data(), R.data(), t.data(), c.centre_target.x(),
                    c.centre_target.y(), c.diameter_mm, px.data());
  return px;
}

ViewFit viewFit(const CameraIntrinsics& cam, const CircleGridTarget& target,
                const CircleObservations& obs, const Pose& T, CentreModel model) {
  ViewFit f;
  for (const auto& o : obs) {
    const double e = (predictCircleCentre(cam, target.circle(o.id), T, model) - o.centre_px).norm();
    f.ssr_px2 += e * e;
    f.max_px = std::max(f.max_px, e);
    ++f.points;
  }
  f.rms_px = f.points ? std::sqrt(f.ssr_px2 / f.points) : 0;
  return f;
}

}  // namespace spancal
