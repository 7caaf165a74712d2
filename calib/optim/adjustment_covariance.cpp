#include "calib/optim/adjustment_covariance.hpp"

#include <ceres/manifold.h>

#include <array>
#include <cmath>

#include "calib/optim/prior_costs.hpp"

namespace spancal {
namespace {

JointBlockSpec poseSpec(const AdjustedPose& p, int request) {
  Pose6 v;
  for (size_t i = 0; i < 6; ++i) v[i] = p.pose6[i];
  return {JointBlockSpec::Kind::CameraPose, p.camera, 0, v, request};
}

ErrorBudget budgetOf(const std::string& camera, const std::array<Matrix6d, 4>& by,
                     const Matrix6d& total) {
  const CameraSigma s_noise = cameraSigma(by[0]), s_intr = cameraSigma(by[1]),
                    s_rod = cameraSigma(by[2]), s_target = cameraSigma(by[3]),
                    s_total = cameraSigma(total);
  ErrorBudget b;
  b.camera = camera;
  b.noise_arcsec = s_noise.rotation_arcsec, b.noise_mm = s_noise.translation_mm;
  b.intrinsics_arcsec = s_intr.rotation_arcsec, b.intrinsics_mm = s_intr.translation_mm;
  b.rod_arcsec = s_rod.rotation_arcsec, b.rod_mm = s_rod.translation_mm;
  b.target_arcsec = s_target.rotation_arcsec, b.target_mm = s_target.translation_mm;
  b.total_arcsec = s_total.rotation_arcsec, b.total_mm = s_total.translation_mm;
  return b;
}

}  // namespace

void addIntrinsicsPrior(ceres::Problem& problem, double* lin, double* dist,
                        const CameraIntrinsics& given, const IntrinsicsCovariance& C, bool refine,
                        AdjustmentPriors& priors) {
  if (!refine) {
    priors.held.push_back({{lin, C.topLeftCorner<5, 5>()}, InputSource::Intrinsics});
    priors.held.push_back({{dist, C.bottomRightCorner<5, 5>()}, InputSource::Intrinsics});
    return;
  }
  std::array<double, 10> x0{};
  const auto l0 = given.linearArray(), d0 = given.dist.asArray();
  for (size_t i = 0; i < 5; ++i) x0[i] = l0[i], x0[5 + i] = d0[i];
  for (int half = 0; half < 2; ++half) {
    double* b = half == 0 ? lin : dist;
    std::vector<int> fixed;
    for (int i = 0; i < 5; ++i)
      if (!(C(5 * half + i, 5 * half + i) > 0)) fixed.push_back(i);
    if (fixed.size() == 5) continue;  // stays constant
    problem.SetParameterBlockVariable(b);
    if (!fixed.empty()) problem.SetManifold(b, new ceres::SubsetManifold(5, fixed));
  }
  priors.intrinsics.push_back(
      problem.AddResidualBlock(IntrinsicsPrior::Create(x0, C), nullptr, lin, dist));
}

int freeIntrinsics(ceres::Problem& problem, double* lin, double* dist) {
  for (double* b : {lin, dist}) {
    problem.SetParameterBlockVariable(b);
    problem.SetManifold(b, new ceres::SubsetManifold(5, {4}));  // skew; k3
  }
  return 8;
}

void addScalarPrior(ceres::Problem& problem, double* block, double given, double sigma, bool refine,
                    InputSource source, AdjustmentPriors& priors) {
  if (!refine) {
    priors.held.push_back({{block, Eigen::MatrixXd::Constant(1, 1, sigma * sigma)}, source});
    return;
  }
  problem.SetParameterBlockVariable(block);
  auto& to = source == InputSource::Intrinsics ? priors.intrinsics
             : source == InputSource::Rod      ? priors.rod
                                               : priors.target;
  to.push_back(problem.AddResidualBlock(ScalarPrior::Create(given, sigma), nullptr, block));
}

CameraIntrinsics adjustedIntrinsics(const CameraIntrinsics& given, const double* lin,
                                    const double* dist) {
  CameraIntrinsics K = given;
  K.fx = lin[0], K.fy = lin[1], K.cx = lin[2], K.cy = lin[3], K.skew = lin[4];
  K.dist = Distortion::fromArray(dist);
  return K;
}

std::array<double, 10> intrinsicsShiftSigma(const CameraIntrinsics& given, const double* lin,
                                            const double* dist, const IntrinsicsCovariance& C) {
  std::array<double, 10> sh{};
  const auto l0 = given.linearArray(), d0 = given.dist.asArray();
  for (size_t i = 0; i < 10; ++i) {
    const double var = C(static_cast<int>(i), static_cast<int>(i));
    const double now = i < 5 ? lin[i] : dist[i - 5], was = i < 5 ? l0[i] : d0[i - 5];
    sh[i] = var > 0 ? (now - was) / std::sqrt(var) : 0;
  }
  return sh;
}

AdjustmentCovariance unweightedAdjustmentCovariance(ceres::Problem& problem,
                                                    const std::vector<AdjustedPose>& poses,
                                                    double scale, const std::string& who) {
  CovarianceRequest req;
  std::vector<JointBlockSpec> specs;
  for (const auto& p : poses) {
    specs.push_back(poseSpec(p, static_cast<int>(req.blocks.size())));
    req.blocks.push_back(p.pose6);
  }
  const CovarianceResult cr = normalEquationCovariance(problem, req, who);
  AdjustmentCovariance out;
  out.joint = jointCovarianceOf(cr, specs, scale);
  for (size_t i = 0; i < poses.size(); ++i) {
    AdjustedCameraCovariance c;
    c.camera = poses[i].camera;
    c.covariance = pose6CovarianceToPerturbation(specs[i].pose6, cr.block(i, i)) * scale;
    c.covariance_given_intrinsics = c.covariance;  // exact intrinsics
    const CameraSigma s = cameraSigma(c.covariance);
    c.budget.camera = c.camera;
    c.budget.total_arcsec = c.budget.noise_arcsec = s.rotation_arcsec;
    c.budget.total_mm = c.budget.noise_mm = s.translation_mm;
    out.cameras.push_back(c);
  }
  return out;
}

AdjustmentCovariance weightedAdjustmentCovariance(ceres::Problem& problem,
                                                  const std::vector<AdjustedPose>& poses,
                                                  const AdjustedInputs& inputs,
                                                  const std::vector<ceres::ResidualBlockId>& image,
                                                  const AdjustmentPriors& priors,
                                                  const std::string& who) {
  // Requested: the poses, then every camera's intrinsics (lin, dist), then the estimated
  // offsets and scale (joint covariance only).
  CovarianceRequest req;
  std::vector<JointBlockSpec> specs;
  for (const auto& p : poses) {
    specs.push_back(poseSpec(p, static_cast<int>(req.blocks.size())));
    req.blocks.push_back(p.pose6);
  }
  const size_t n_pose = req.blocks.size();
  auto estimated = [&](const double* b) {
    return problem.HasParameterBlock(b) && !problem.IsParameterBlockConstant(b);
  };
  for (const auto& k : inputs.intrinsics) {
    if (estimated(k.lin) || estimated(k.dist))
      specs.push_back(
          {JointBlockSpec::Kind::Intrinsics, k.camera, 0, {}, static_cast<int>(req.blocks.size())});
    req.blocks.push_back(k.lin);
    req.blocks.push_back(k.dist);
  }
  const size_t n_intrinsics_end = req.blocks.size();
  for (const auto& [g, b] : inputs.group_offsets)
    if (estimated(b)) {
      specs.push_back(
          {JointBlockSpec::Kind::Offset, "", g, {}, static_cast<int>(req.blocks.size())});
      req.blocks.push_back(b);
    }
  if (inputs.scale && estimated(inputs.scale)) {
    specs.push_back({JointBlockSpec::Kind::Scale, "", 0, {}, static_cast<int>(req.blocks.size())});
    req.blocks.push_back(inputs.scale);
  }
  // Sources in ErrorBudget order: image residuals, intrinsics, rod, target; then the held.
  req.sources.push_back({image, 1.0});
  req.sources.push_back({priors.intrinsics, 1.0});
  req.sources.push_back({priors.rod, 1.0});
  req.sources.push_back({priors.target, 1.0});
  constexpr size_t n_sources = 4;
  for (const auto& h : priors.held) req.considered.push_back(h.block);
  const CovarianceResult cr = normalEquationCovariance(problem, req, who);

  AdjustmentCovariance out;
  out.joint = jointCovarianceOf(cr, specs);
  // Held intrinsics' consider terms out: the joint covariance given the intrinsics' values.
  Eigen::MatrixXd held = cr.covariance;
  for (size_t k = 0; k < priors.held.size(); ++k)
    if (priors.held[k].source == InputSource::Intrinsics) held -= cr.by_source[n_sources + k];
  // The intrinsics' rows (not the offsets' and scale's after them): what "given the
  // intrinsics" conditions on.
  const Eigen::Index end = n_intrinsics_end < cr.offset.size()
                               ? cr.offset[n_intrinsics_end]
                               : static_cast<Eigen::Index>(held.rows());
  const Eigen::Index u0 = n_pose < cr.offset.size() ? cr.offset[n_pose] : end;
  const Eigen::Index nu = end - u0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const Pose6& p = specs[i].pose6;
    const Eigen::Index r = cr.offset[i];
    auto part = [&](const Eigen::MatrixXd& M) {
      return pose6CovarianceToPerturbation(p, M.block(r, r, 6, 6));
    };
    AdjustedCameraCovariance c;
    c.camera = poses[i].camera;
    c.covariance = part(cr.covariance);
    c.covariance_given_intrinsics = pose6CovarianceToPerturbation(
        p, conditionalCovariance(held.block(r, r, 6, 6), held.block(r, u0, 6, nu),
                                 held.block(u0, u0, nu, nu)));
    std::array<Matrix6d, 4> by{Matrix6d::Zero(), Matrix6d::Zero(), Matrix6d::Zero(),
                               Matrix6d::Zero()};
    for (size_t k = 0; k < n_sources; ++k) by[k] = part(cr.by_source[k]);
    for (size_t k = 0; k < priors.held.size(); ++k)
      by[static_cast<size_t>(priors.held[k].source) + 1] += part(cr.by_source[n_sources + k]);
    c.budget = budgetOf(c.camera, by, c.covariance);
    out.cameras.push_back(c);
  }
  for (size_t k = 0; k < inputs.intrinsics.size(); ++k) {
    IntrinsicsCovariance K;
    const size_t l = n_pose + 2 * k, d = l + 1;
    K.topLeftCorner<5, 5>() = cr.block(l, l);
    K.topRightCorner<5, 5>() = cr.block(l, d);
    K.bottomLeftCorner<5, 5>() = cr.block(d, l);
    K.bottomRightCorner<5, 5>() = cr.block(d, d);
    out.intrinsics.push_back(K);
  }
  return out;
}

}  // namespace spancal
