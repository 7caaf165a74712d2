#include "calib/rod/rod_joint_problem.hpp"

#include <cmath>
#include <set>

#include "calib/core/error.hpp"
#include "calib/optim/detector_weight.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/optim/reprojection_costs.hpp"
#include "calib/optim/solver_options.hpp"

namespace spancal::rod_detail {

Prepared prepare(const RodInput& in, const RodSolveOptions& opt) {
  std::vector<TargetView> views = validateRodInput(in);
  Prepared p{CircleGridTarget(in.target), std::move(views), {}, 0, {}, {}, {}, 0};
  const std::string base = baseCameraName(in);
  std::set<int> pl;
  for (size_t k = 0; k < in.cameras.size(); ++k)
    if (in.cameras[k].name == base) p.base = static_cast<int>(k);
  for (const auto& v : p.views) {
    for (size_t k = 0; k < in.cameras.size(); ++k)
      if (in.cameras[k].name == v.camera) p.view_cam.push_back(static_cast<int>(k));
    pl.insert(v.placement);
  }
  p.placements.assign(pl.begin(), pl.end());
  for (const FreeView& f : in.free_views)
    for (size_t k = 0; k < in.cameras.size(); ++k)
      if (in.cameras[k].name == f.camera) p.free_cam.push_back(static_cast<int>(k));
  for (size_t k = 0; k < in.cameras.size(); ++k) {
    p.free_intrinsics.push_back(opt.refine_intrinsics && estimatesIntrinsicsFreely(in, k));
    if (p.free_intrinsics.back()) p.free_intrinsic_parameters += 8;  // freeIntrinsics()
  }
  std::vector<const CircleObservations*> all;
  for (const auto& v : p.views) all.push_back(&v.circles);
  for (const auto& f : in.free_views) all.push_back(&f.circles);
  p.sigma_ref_px = medianDetectorSigma(all);
  return p;
}

std::string viewName(const TargetView& v) {
  return "camera " + v.camera + ", placement " + std::to_string(v.placement);
}

std::string freeViewName(const FreeView& f) {
  return "camera " + f.camera + ", free view " + std::to_string(f.index + 1);
}

Pose rodOffset(const RodInput& in, int group) {
  return Pose(Eigen::Translation3d(in.rod.offset(group)));
}

namespace {

ceres::Problem::Options problemOptions() {
  ceres::Problem::Options o;
  o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

// The rod chains with the shared blocks (intrinsics, the group's offset, the plate scale) held
// as constants rather than constant parameter blocks: autodiff then carries dual parts for the
// poses only (12, 6 instead of 24, 18), which halves the cost of the disc-centroid model's rim
// samples (most of every method-R adjustment, issue 23). The same model and chain as
// RodCameraCost / RodBaseCost, so the same residuals; used wherever those blocks stay constant
// (the closed form's rod poses, the adjustment with exact inputs).
struct FixedShared {
  FixedIntrinsics K;
  double offset = 0, scale = 1;
};

template <class Model>
struct RodPosesCost {
  RodCameraCost<Model> chain;
  FixedShared f;
  template <typename T>
  bool operator()(const T* base_cam6, const T* base_rod6, T* residual) const {
    T l[5], d[5];
    f.K.get(l, d);
    const T offset(f.offset), scale(f.scale);
    return chain(base_cam6, base_rod6, l, d, &offset, &scale, residual);
  }
  static ceres::CostFunction* Create(const Model& model, const Eigen::Vector3d& direction,
                                     const FixedShared& f) {
    return new ceres::AutoDiffCostFunction<RodPosesCost, 2, 6, 6>(
        new RodPosesCost{{model, {direction.x(), direction.y(), direction.z()}}, f});
  }
};

template <class Model>
struct RodBasePoseCost {
  RodBaseCost<Model> chain;
  FixedShared f;
  template <typename T>
  bool operator()(const T* base_rod6, T* residual) const {
    T l[5], d[5];
    f.K.get(l, d);
    const T offset(f.offset), scale(f.scale);
    return chain(base_rod6, l, d, &offset, &scale, residual);
  }
  static ceres::CostFunction* Create(const Model& model, const Eigen::Vector3d& direction,
                                     const FixedShared& f) {
    return new ceres::AutoDiffCostFunction<RodBasePoseCost, 2, 6>(
        new RodBasePoseCost{{model, {direction.x(), direction.y(), direction.z()}}, f});
  }
};

}  // namespace

JointProblem::JointProblem(const RodInput& in, const RodRefinedInputs* start)
    : lin(in.cameras.size()),
      dist(in.cameras.size()),
      offset(in.rod.group_offsets_mm),
      problem(problemOptions()) {
  for (size_t k = 0; k < in.cameras.size(); ++k) {
    const CameraIntrinsics& K = start ? start->intrinsics[k] : in.cameras[k].intrinsics;
    lin[k] = K.linearArray();
    dist[k] = K.dist.asArray();
  }
  if (start) offset = start->group_offsets_mm, scale = start->plate_scale;
}

namespace {

// The loss of one circle's residual: `shared` (the problem's robust loss and residual scale),
// times the circle's detector weight when that is not 1.
ceres::LossFunction* circleLoss(JointProblem& jp, const Prepared& pp, const CircleObservation& o,
                                ceres::LossFunction* shared) {
  const double w = detectorWeight(o, pp.sigma_ref_px);
  if (w == 1.0) return shared;
  jp.circle_losses.push_back(
      std::make_unique<ceres::ScaledLoss>(shared, w, ceres::DO_NOT_TAKE_OWNERSHIP));
  return jp.circle_losses.back().get();
}

void addViewResiduals(JointProblem& jp, const RodInput& in, const Prepared& pp, size_t vi,
                      CentreModel model, ceres::LossFunction* shared) {
  const TargetView& v = pp.views[vi];
  const size_t c = static_cast<size_t>(pp.view_cam[vi]);
  const size_t g = static_cast<size_t>(v.group);
  double* rod = jp.rod.at(v.placement).data();
  for (const auto& o : v.circles) {
    ceres::LossFunction* loss = circleLoss(jp, pp, o, shared);
    const TargetCircle& tc = pp.target.circle(o.id);
    const CirclePoint cp =
        circlePoint(tc.centre_target.x(), tc.centre_target.y(), tc.diameter_mm, o.centre_px);
    if (jp.poses_only) {
      const FixedShared f{{jp.lin[c], jp.dist[c]}, jp.offset[g], jp.scale};
      jp.image_residuals.push_back(
          static_cast<int>(c) == pp.base
              ? jp.problem.AddResidualBlock(
                    makeReprojectionCost<RodBasePoseCost>(model, cp, in.rod.direction_target, f),
                    loss, rod)
              : jp.problem.AddResidualBlock(
                    makeReprojectionCost<RodPosesCost>(model, cp, in.rod.direction_target, f), loss,
                    jp.cam[c].data(), rod));
      jp.residuals += 2;
      continue;
    }
    jp.image_residuals.push_back(
        static_cast<int>(c) == pp.base
            ? jp.problem.AddResidualBlock(
                  makeReprojectionCost<RodBaseCost>(model, cp, in.rod.direction_target), loss, rod,
                  jp.lin[c].data(), jp.dist[c].data(), &jp.offset[g], &jp.scale)
            : jp.problem.AddResidualBlock(
                  makeReprojectionCost<RodCameraCost>(model, cp, in.rod.direction_target), loss,
                  jp.cam[c].data(), rod, jp.lin[c].data(), jp.dist[c].data(), &jp.offset[g],
                  &jp.scale));
    jp.residuals += 2;
  }
}

// The residuals of one free view: that camera's intrinsics and the view's own pose.
void addFreeViewResiduals(JointProblem& jp, const RodInput& in, const Prepared& pp, size_t fi,
                          CentreModel model, ceres::LossFunction* shared) {
  const size_t c = static_cast<size_t>(pp.free_cam[fi]);
  for (const auto& o : in.free_views[fi].circles) {
    ceres::LossFunction* loss = circleLoss(jp, pp, o, shared);
    const TargetCircle& tc = pp.target.circle(o.id);
    const CirclePoint cp =
        circlePoint(tc.centre_target.x(), tc.centre_target.y(), tc.diameter_mm, o.centre_px);
    jp.free_residuals.push_back(
        jp.problem.AddResidualBlock(makeReprojectionCost<IntrinsicsViewCost>(model, cp), loss,
                                    jp.lin[c].data(), jp.dist[c].data(), jp.free[fi].data()));
    jp.residuals += 2;
  }
}

}  // namespace

// Holds the shared blocks (intrinsics, rod offsets, plate scale) constant.
void holdSharedBlocks(JointProblem& jp) {
  auto hold = [&](double* b) {
    if (jp.problem.HasParameterBlock(b)) jp.problem.SetParameterBlockConstant(b);
  };
  for (size_t k = 0; k < jp.lin.size(); ++k) hold(jp.lin[k].data()), hold(jp.dist[k].data());
  for (double& o : jp.offset) hold(&o);
  hold(&jp.scale);
}

void buildJoint(JointProblem& jp, const RodInput& in, const Prepared& pp, const RodParameters& init,
                CentreModel model, double huber_px, double sigma_px) {
  for (size_t k = 0; k < in.cameras.size(); ++k)
    jp.cam.push_back(pose6FromPose(init.T_base_cam[k]));
  for (int p : pp.placements) jp.rod[p] = pose6FromPose(init.T_base_rod.at(p));
  if (huber_px > 0) jp.loss = std::make_unique<ceres::HuberLoss>(huber_px);
  if (sigma_px > 0)
    jp.loss = std::make_unique<ceres::ScaledLoss>(jp.loss.release(), 1 / (sigma_px * sigma_px),
                                                  ceres::TAKE_OWNERSHIP);
  for (size_t vi = 0; vi < pp.views.size(); ++vi)
    addViewResiduals(jp, in, pp, vi, model, jp.loss.get());
  if (!jp.poses_only) {
    if (init.T_cam_target_free.size() != in.free_views.size())
      throw SolveError("method R joint adjustment: " + std::to_string(in.free_views.size()) +
                       " free views but " + std::to_string(init.T_cam_target_free.size()) +
                       " initial poses of them");
    for (const Pose& T : init.T_cam_target_free) jp.free.push_back(pose6FromPose(T));
    for (size_t fi = 0; fi < in.free_views.size(); ++fi)
      addFreeViewResiduals(jp, in, pp, fi, model, jp.loss.get());
  }
  holdSharedBlocks(jp);
}

// Frees the refined inputs with their priors (the problem holds every shared block constant
// after buildJoint); records the held ones with a 1σ for the covariance.
AdjustmentPriors addPriors(JointProblem& jp, const RodInput& in, const Prepared& pp,
                           const RodSolveOptions& opt) {
  const RodUncertainty& u = in.uncertainty;
  AdjustmentPriors book;
  for (size_t k = 0; k < pp.free_intrinsics.size(); ++k)
    if (pp.free_intrinsics[k] && jp.problem.HasParameterBlock(jp.lin[k].data()))
      freeIntrinsics(jp.problem, jp.lin[k].data(), jp.dist[k].data());
  book.intrinsics = jp.free_residuals;
  for (size_t k = 0; k < u.intrinsics.size(); ++k) {
    const IntrinsicsCovariance& C = u.intrinsics[k];
    if (!(C.diagonal().maxCoeff() > 0) || !jp.problem.HasParameterBlock(jp.lin[k].data())) continue;
    addIntrinsicsPrior(jp.problem, jp.lin[k].data(), jp.dist[k].data(), in.cameras[k].intrinsics, C,
                       opt.refine_intrinsics, book);
  }
  for (size_t g = 1; g < u.group_offset_sigma_mm.size(); ++g) {
    const double sg = u.group_offset_sigma_mm[g];
    double* b = &jp.offset[g];
    if (!(sg > 0) || !jp.problem.HasParameterBlock(b)) continue;
    addScalarPrior(jp.problem, b, in.rod.group_offsets_mm[g], sg, opt.refine_rod_offsets,
                   InputSource::Rod, book);
  }
  if (u.plate_scale_sigma > 0 && jp.problem.HasParameterBlock(&jp.scale))
    addScalarPrior(jp.problem, &jp.scale, 1.0, u.plate_scale_sigma, opt.refine_plate_scale,
                   InputSource::Target, book);
  return book;
}

RodRefinedInputs givenInputs(const RodInput& in) {
  RodRefinedInputs r;
  for (const auto& c : in.cameras) r.intrinsics.push_back(c.intrinsics);
  r.intrinsics_shift_sigma.assign(in.cameras.size(), {});
  r.group_offsets_mm = in.rod.group_offsets_mm;
  r.offset_shift_sigma.assign(in.rod.group_offsets_mm.size(), 0);
  return r;
}

// The shared blocks' values as refined, with the shift of each in prior σ.
RodRefinedInputs readRefined(const JointProblem& jp, const RodInput& in) {
  RodRefinedInputs r = givenInputs(in);
  const RodUncertainty& u = in.uncertainty;
  for (size_t k = 0; k < in.cameras.size(); ++k) {
    const CameraIntrinsics& given = in.cameras[k].intrinsics;
    r.intrinsics[k] = adjustedIntrinsics(given, jp.lin[k].data(), jp.dist[k].data());
    if (k < u.intrinsics.size())
      r.intrinsics_shift_sigma[k] =
          intrinsicsShiftSigma(given, jp.lin[k].data(), jp.dist[k].data(), u.intrinsics[k]);
  }
  r.group_offsets_mm = jp.offset;
  for (size_t g = 0; g < u.group_offset_sigma_mm.size(); ++g)
    if (u.group_offset_sigma_mm[g] > 0)
      r.offset_shift_sigma[g] =
          (jp.offset[g] - in.rod.group_offsets_mm[g]) / u.group_offset_sigma_mm[g];
  r.plate_scale = jp.scale;
  if (u.plate_scale_sigma > 0) r.plate_scale_shift_sigma = (jp.scale - 1) / u.plate_scale_sigma;
  return r;
}

void solveJoint(JointProblem& jp, int max_iterations, const std::string& what) {
  ceres::Solver::Summary summary;
  ceres::Solve(jointAdjustment(max_iterations).solverOptions(), &jp.problem, &summary);
  if (!summary.IsSolutionUsable() || !std::isfinite(summary.final_cost))
    throw SolveError("method R " + what + ": adjustment failed: " + summary.message);
}

RodParameters parametersOf(const JointProblem& jp, int base) {
  RodParameters r;
  for (size_t k = 0; k < jp.cam.size(); ++k)
    r.T_base_cam.push_back(static_cast<int>(k) == base ? Pose::Identity()
                                                       : poseFromPose6(jp.cam[k]));
  for (const auto& [p, x] : jp.rod) r.T_base_rod[p] = poseFromPose6(x);
  for (const Pose6& x : jp.free) r.T_cam_target_free.push_back(poseFromPose6(x));
  return r;
}

namespace {

// Σ detectorWeight · e² over a view's circles (what σ0 is the scale of).
double weightedSsr(const CameraIntrinsics& K, const CircleGridTarget& target,
                   const CircleObservations& obs, const Pose& T, CentreModel model,
                   double sigma_ref_px) {
  double ss = 0;
  for (const auto& o : obs)
    ss += detectorWeight(o, sigma_ref_px) *
          (predictCircleCentre(K, target.circle(o.id), T, model) - o.centre_px).squaredNorm();
  return ss;
}

}  // namespace

int redundancy(const RodInput& in, const Prepared& pp) {
  int points = 0;
  for (const auto& v : pp.views) points += static_cast<int>(v.circles.size());
  for (const auto& f : in.free_views) points += static_cast<int>(f.circles.size());
  return 2 * points - 6 * (static_cast<int>(in.cameras.size()) - 1) -
         6 * static_cast<int>(pp.placements.size()) - 6 * static_cast<int>(in.free_views.size()) -
         pp.free_intrinsic_parameters;
}

ExtrinsicsSolution describe(const RodInput& in, const Prepared& pp, const RodParameters& par,
                            CentreModel model, const std::string& method) {
  ExtrinsicsSolution s;
  s.method = method;
  s.base_camera = in.cameras[static_cast<size_t>(pp.base)].name;
  // The target as `in` gives it: with refined inputs, at the refined plate scale (pp.target is
  // the given plate, which the adjustment scales by its scale block).
  const CircleGridTarget target(in.target);
  std::vector<double> cam_ss(in.cameras.size(), 0);
  std::vector<int> cam_n(in.cameras.size(), 0);
  double ss = 0;
  int n = 0;
  for (size_t vi = 0; vi < pp.views.size(); ++vi) {
    const TargetView& v = pp.views[vi];
    const size_t c = static_cast<size_t>(pp.view_cam[vi]);
    const Pose T =
        par.T_base_cam[c].inverse() * par.T_base_rod.at(v.placement) * rodOffset(in, v.group);
    const ViewFit f = viewFit(in.cameras[c].intrinsics, target, v.circles, T, model);
    s.views.push_back({v.placement, v.camera, f.points, f.rms_px, f.max_px});
    cam_ss[c] += f.ssr_px2;
    cam_n[c] += f.points;
    ss += weightedSsr(in.cameras[c].intrinsics, target, v.circles, T, model, pp.sigma_ref_px);
    n += f.points;
  }
  for (size_t c = 0; c < in.cameras.size(); ++c) {
    CameraExtrinsics e;
    e.camera = in.cameras[c].name;
    e.T_base_cam = par.T_base_cam[c];
    e.points = cam_n[c];
    e.rms_px = cam_n[c] ? std::sqrt(cam_ss[c] / cam_n[c]) : 0;
    s.cameras.push_back(e);
  }
  // Free views: in σ0 (their residuals are weighted with it), not in the cameras' figures.
  if (par.T_cam_target_free.size() == in.free_views.size())
    for (size_t fi = 0; fi < in.free_views.size(); ++fi) {
      const FreeView& f = in.free_views[fi];
      ss += weightedSsr(in.cameras[static_cast<size_t>(pp.free_cam[fi])].intrinsics, pp.target,
                        f.circles, par.T_cam_target_free[fi], model, pp.sigma_ref_px);
    }
  s.dof = redundancy(in, pp);
  s.sigma0_px = s.dof > 0 ? std::sqrt(ss / s.dof) : 0;
  return s;
}

namespace {

std::vector<AdjustedPose> adjustedPoses(JointProblem& jp, const ExtrinsicsSolution& s, int base) {
  std::vector<AdjustedPose> out;
  for (size_t c = 0; c < jp.cam.size(); ++c)
    if (static_cast<int>(c) != base) out.push_back({s.cameras[c].camera, jp.cam[c].data()});
  return out;
}

// The covariance, its parts and the budget into the solution's cameras (calib/optim/
// adjustment_covariance.hpp), the intrinsics' blocks when the problem had them.
void recordCovariance(RodSolution& sol, const AdjustmentCovariance& a, int base) {
  sol.joint_covariance = a.joint;
  for (size_t c = 0, i = 0; c < sol.extrinsics.cameras.size(); ++c) {
    CameraExtrinsics& e = sol.extrinsics.cameras[c];
    if (c < a.intrinsics.size()) e.intrinsics_covariance = a.intrinsics[c];
    if (static_cast<int>(c) == base) continue;
    const AdjustedCameraCovariance& k = a.cameras[i++];
    e.covariance = k.covariance;
    e.covariance_given_intrinsics = k.covariance_given_intrinsics;
    e.has_covariance_given_intrinsics = true;
    e.sigma_rotation_arcsec = sigmaRotationArcsec(e.covariance);
    e.sigma_translation_mm = sigmaTranslationMm(e.covariance);
    sol.budget.push_back(k.budget);
    e.has_budget = true;
    e.budget = k.budget;
  }
}

}  // namespace

// Exact inputs: the poses' covariance (JᵀJ)⁻¹ times `scale` (σ0², or σ² for the bound).
void fillCovariance(RodSolution& sol, JointProblem& jp, int base, double scale) {
  recordCovariance(
      sol,
      unweightedAdjustmentCovariance(jp.problem, adjustedPoses(jp, sol.extrinsics, base), scale,
                                     "method R joint adjustment"),
      base);
}

// Covariance of a weighted problem (image residuals already scaled by 1/σ_d² in their loss,
// priors whitened): H⁻¹ marginal over every refined input, plus the consider terms of the held
// ones, split by source into the error budget.
void fillWeightedCovariance(RodSolution& sol, JointProblem& jp, const AdjustmentPriors& book,
                            int base) {
  AdjustedInputs inputs;
  for (size_t c = 0; c < jp.cam.size(); ++c)
    inputs.intrinsics.push_back(
        {sol.extrinsics.cameras[c].camera, jp.lin[c].data(), jp.dist[c].data()});
  for (size_t g = 0; g < jp.offset.size(); ++g)
    inputs.group_offsets.push_back({static_cast<int>(g), &jp.offset[g]});
  inputs.scale = &jp.scale;
  recordCovariance(
      sol,
      weightedAdjustmentCovariance(jp.problem, adjustedPoses(jp, sol.extrinsics, base), inputs,
                                   jp.image_residuals, book, "method R joint adjustment"),
      base);
}

// The refined intrinsics and their shifts into the solution's cameras.
void recordInputs(RodSolution& sol, const RodInput& in, const Prepared& pp,
                  const RodSolveOptions& opt) {
  for (size_t c = 0; c < sol.extrinsics.cameras.size(); ++c) {
    CameraExtrinsics& e = sol.extrinsics.cameras[c];
    e.intrinsics = sol.refined.intrinsics[c];
    e.intrinsics_shift_sigma = sol.refined.intrinsics_shift_sigma[c];
    e.intrinsics_refined =
        pp.free_intrinsics[c] || (opt.refine_intrinsics && c < in.uncertainty.intrinsics.size() &&
                                  in.uncertainty.intrinsics[c].diagonal().maxCoeff() > 0);
  }
}

}  // namespace spancal::rod_detail
