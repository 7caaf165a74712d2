#include "calib/rod/rod_solver.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <memory>
#include <set>

#include "calib/core/error.hpp"
#include "calib/geometry/point_set_alignment.hpp"
#include "calib/optim/adjustment_covariance.hpp"
#include "calib/optim/camera_chain.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/optim/reprojection_costs.hpp"
#include "calib/optim/solver_options.hpp"
#include "calib/optim/weighted_passes.hpp"

namespace spancal {
namespace {

// Validated input with indices resolved.
struct Prepared {
  CircleGridTarget target;
  std::vector<TargetView> views;  // groups resolved
  std::vector<int> view_cam;      // camera index per view
  int base = 0;
  std::vector<int> placements;  // sorted, distinct
};

Prepared prepare(const RodInput& in) {
  std::vector<TargetView> views = validateRodInput(in);
  Prepared p{CircleGridTarget(in.target), std::move(views), {}, 0, {}};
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
  return p;
}

std::string viewName(const TargetView& v) {
  return "camera " + v.camera + ", placement " + std::to_string(v.placement);
}

Pose rodOffset(const RodInput& in, int group) {
  return Pose(Eigen::Translation3d(in.rod.offset(group)));
}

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

// The joint least-squares problem: camera and rod poses, and the blocks every residual shares
// that are held constant unless refined (intrinsics per camera, offset per rod group, plate
// scale). Blocks live in containers sized before any residual is added (stable addresses).
struct JointProblem {
  explicit JointProblem(const RodInput& in, const RodRefinedInputs* start = nullptr)
      : lin(in.cameras.size()), dist(in.cameras.size()), offset(in.rod.group_offsets_mm) {
    for (size_t k = 0; k < in.cameras.size(); ++k) {
      const CameraIntrinsics& K = start ? start->intrinsics[k] : in.cameras[k].intrinsics;
      lin[k] = K.linearArray();
      dist[k] = K.dist.asArray();
    }
    if (start) offset = start->group_offsets_mm, scale = start->plate_scale;
  }
  std::unique_ptr<ceres::LossFunction> loss;     // shared by all residual blocks; outlives problem
  std::vector<Pose6> cam;                        // per camera (the base's is unused)
  std::map<int, Pose6> rod;                      // per placement
  std::vector<std::array<double, 5>> lin, dist;  // per camera
  std::vector<double> offset;                    // per rod group, mm
  double scale = 1;                              // plate scale
  ceres::Problem problem{problemOptions()};
  std::vector<ceres::ResidualBlockId> image_residuals;
  int residuals = 0;
  // The shared blocks stay constant in this problem: its residuals take them as constants
  // (RodPosesCost), and they are no parameter blocks of it.
  bool poses_only = false;
};

void addViewResiduals(JointProblem& jp, const RodInput& in, const Prepared& pp, size_t vi,
                      CentreModel model, ceres::LossFunction* loss) {
  const TargetView& v = pp.views[vi];
  const size_t c = static_cast<size_t>(pp.view_cam[vi]);
  const size_t g = static_cast<size_t>(v.group);
  double* rod = jp.rod.at(v.placement).data();
  for (const auto& o : v.circles) {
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

// Holds the shared blocks (intrinsics, rod offsets, plate scale) constant.
void holdSharedBlocks(JointProblem& jp) {
  auto hold = [&](double* b) {
    if (jp.problem.HasParameterBlock(b)) jp.problem.SetParameterBlockConstant(b);
  };
  for (size_t k = 0; k < jp.lin.size(); ++k) hold(jp.lin[k].data()), hold(jp.dist[k].data());
  for (double& o : jp.offset) hold(&o);
  hold(&jp.scale);
}

// Adds every view; the problem shares one loss function it does not own.
// sigma_px > 0: the image residuals weighted by 1 / sigma_px² (with priors beside them).
void buildJoint(JointProblem& jp, const RodInput& in, const Prepared& pp, const RodParameters& init,
                CentreModel model, double huber_px, double sigma_px = 0) {
  for (size_t k = 0; k < in.cameras.size(); ++k)
    jp.cam.push_back(pose6FromPose(init.T_base_cam[k]));
  for (int p : pp.placements) jp.rod[p] = pose6FromPose(init.T_base_rod.at(p));
  if (huber_px > 0) jp.loss = std::make_unique<ceres::HuberLoss>(huber_px);
  if (sigma_px > 0)
    jp.loss = std::make_unique<ceres::ScaledLoss>(jp.loss.release(), 1 / (sigma_px * sigma_px),
                                                  ceres::TAKE_OWNERSHIP);
  for (size_t vi = 0; vi < pp.views.size(); ++vi)
    addViewResiduals(jp, in, pp, vi, model, jp.loss.get());
  holdSharedBlocks(jp);
}

// Frees the refined inputs with their priors (the problem holds every shared block constant
// after buildJoint); records the held ones with a 1σ for the covariance.
AdjustmentPriors addPriors(JointProblem& jp, const RodInput& in, const RodSolveOptions& opt) {
  const RodUncertainty& u = in.uncertainty;
  AdjustmentPriors book;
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
  return r;
}

// Residuals per view and camera from the parameters, into an ExtrinsicsSolution.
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
    ss += f.ssr_px2;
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
  s.dof = 2 * n - 6 * (static_cast<int>(in.cameras.size()) - 1) -
          6 * static_cast<int>(pp.placements.size());
  s.sigma0_px = s.dof > 0 ? std::sqrt(ss / s.dof) : 0;
  return s;
}

std::vector<RodViewPose> viewPoses(const RodInput& in, const Prepared& pp,
                                   const RodSolveOptions& opt) {
  TargetPoseOptions po;
  po.centre_model = opt.centre_model;
  std::vector<RodViewPose> out;
  for (size_t vi = 0; vi < pp.views.size(); ++vi) {
    const TargetView& v = pp.views[vi];
    const auto r = estimateTargetPose(in.cameras[static_cast<size_t>(pp.view_cam[vi])].intrinsics,
                                      pp.target, v.circles, po, viewName(v));
    out.push_back({v.placement, v.camera, v.group, r.T_cam_target, r.points, r.rms_px});
  }
  return out;
}

// Paper eqs. (5)-(6) between camera a (known in base) and camera b, pooled over their shared
// placements: the target points of both views, in each camera's frame via its own pose.
Pose alignCameras(const RodInput& in, const Prepared& pp, const std::vector<RodViewPose>& vp, int a,
                  int b) {
  std::map<int, std::array<int, 2>> shared;  // placement -> view index of a, b
  for (size_t vi = 0; vi < pp.views.size(); ++vi) {
    const int c = pp.view_cam[vi];
    if (c != a && c != b) continue;
    auto it = shared.try_emplace(pp.views[vi].placement, std::array<int, 2>{-1, -1}).first;
    it->second[c == a ? 0 : 1] = static_cast<int>(vi);
  }
  std::vector<Eigen::Vector3d> pa, pb;
  for (const auto& [p, idx] : shared) {
    if (idx[0] < 0 || idx[1] < 0) continue;
    const size_t ia = static_cast<size_t>(idx[0]), ib = static_cast<size_t>(idx[1]);
    const Pose T_a_rod = vp[ia].T_cam_target * rodOffset(in, vp[ia].group).inverse();
    const Pose T_b_rod = vp[ib].T_cam_target * rodOffset(in, vp[ib].group).inverse();
    for (size_t w : {ia, ib})
      for (const auto& o : pp.views[w].circles) {
        const Eigen::Vector3d X = pp.target.circle(o.id).centre_target + in.rod.offset(vp[w].group);
        pa.push_back(T_a_rod * X);
        pb.push_back(T_b_rod * X);
      }
  }
  try {
    return alignPointSets(pa, pb).T_a_b;
  } catch (const SolveError& e) {
    throw SolveError("method R closed form, cameras " + in.cameras[static_cast<size_t>(a)].name +
                     " and " + in.cameras[static_cast<size_t>(b)].name + ": " + e.what());
  }
}

// The non-base cameras' pose blocks, in camera order.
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

// Exact inputs: the poses' covariance (JᵀJ)⁻¹ times `scale` (σ0², or σ² for the bound).
void fillCovariance(RodSolution& sol, JointProblem& jp, int base, double scale) {
  recordCovariance(
      sol,
      unweightedAdjustmentCovariance(jp.problem, adjustedPoses(jp, sol.extrinsics, base), scale,
                                     "method R joint adjustment"),
      base);
}

}  // namespace

RodSolution solveRodClosedForm(const RodInput& in, const RodSolveOptions& opt) {
  const Prepared pp = prepare(in);
  RodSolution sol;
  sol.view_poses = viewPoses(in, pp, opt);

  // Breadth-first tree of cameras linked by shared placements, rooted at the base.
  const size_t nc = in.cameras.size();
  std::vector<std::set<int>> cam_placements(nc);
  for (size_t vi = 0; vi < pp.views.size(); ++vi)
    cam_placements[static_cast<size_t>(pp.view_cam[vi])].insert(pp.views[vi].placement);
  std::vector<Pose> T_base_cam(nc, Pose::Identity());
  std::vector<int> order;
  for (const CameraLink& l : chainCameras(cam_placements, pp.base)) {
    order.push_back(l.camera);
    if (l.parent < 0) continue;
    T_base_cam[static_cast<size_t>(l.camera)] =
        T_base_cam[static_cast<size_t>(l.parent)] *
        alignCameras(in, pp, sol.view_poses, l.parent, l.camera);
  }

  // Rod pose of each placement from the view of the camera nearest the base in the tree.
  std::vector<int> rank(nc, 0);
  for (size_t k = 0; k < order.size(); ++k)
    rank[static_cast<size_t>(order[k])] = static_cast<int>(k);
  RodParameters par;
  par.T_base_cam = T_base_cam;
  std::map<int, int> best;  // placement -> view
  for (size_t vi = 0; vi < pp.views.size(); ++vi) {
    const int p = pp.views[vi].placement;
    auto it = best.find(p);
    if (it == best.end() ||
        rank[static_cast<size_t>(pp.view_cam[vi])] <
            rank[static_cast<size_t>(pp.view_cam[static_cast<size_t>(it->second)])])
      best[p] = static_cast<int>(vi);
  }
  for (const auto& [p, vi] : best) {
    const RodViewPose& v = sol.view_poses[static_cast<size_t>(vi)];
    par.T_base_rod[p] = T_base_cam[static_cast<size_t>(pp.view_cam[static_cast<size_t>(vi)])] *
                        v.T_cam_target * rodOffset(in, v.group).inverse();
  }

  // Residuals with the extrinsics fixed: fit each rod pose to all its views.
  JointProblem jp(in);
  jp.poses_only = true;
  buildJoint(jp, in, pp, par, opt.centre_model, 0);
  for (size_t c = 0; c < nc; ++c)
    if (static_cast<int>(c) != pp.base && jp.problem.HasParameterBlock(jp.cam[c].data()))
      jp.problem.SetParameterBlockConstant(jp.cam[c].data());
  solveJoint(jp, opt.max_iterations, "closed form (rod poses)");
  sol.parameters = parametersOf(jp, pp.base);
  sol.extrinsics = describe(in, pp, sol.parameters, opt.centre_model, "R-closed-form");
  return sol;
}

RodInput refinedRodInput(const RodInput& in, const RodRefinedInputs& r) {
  RodInput out = in;
  for (size_t k = 0; k < out.cameras.size() && k < r.intrinsics.size(); ++k)
    out.cameras[k].intrinsics = r.intrinsics[k];
  if (r.group_offsets_mm.size() == out.rod.group_offsets_mm.size())
    out.rod.group_offsets_mm = r.group_offsets_mm;
  CircleGridTargetConfig& t = out.target;
  for (double* v : {&t.pitch_x_mm, &t.pitch_y_mm, &t.large_diameter_mm, &t.normal_diameter_mm,
                    &t.small_diameter_mm, &t.plate_margin_mm})
    *v *= r.plate_scale;
  return out;
}

namespace {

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
void recordInputs(RodSolution& sol, const RodInput& in, const RodSolveOptions& opt) {
  for (size_t c = 0; c < sol.extrinsics.cameras.size(); ++c) {
    CameraExtrinsics& e = sol.extrinsics.cameras[c];
    e.intrinsics = sol.refined.intrinsics[c];
    e.intrinsics_shift_sigma = sol.refined.intrinsics_shift_sigma[c];
    e.intrinsics_refined = opt.refine_intrinsics && c < in.uncertainty.intrinsics.size() &&
                           in.uncertainty.intrinsics[c].diagonal().maxCoeff() > 0;
  }
}

}  // namespace

namespace {

// The joint adjustment from the poses `initial` with the shared blocks (intrinsics, rod offsets,
// plate scale) starting at `state`; with an input with a stated 1σ, weighted passes from the
// residual scale `sigma_px`. `dof`: the problem's redundancy (the weighted passes need > 0).
RodSolution adjustJoint(const RodInput& in, const Prepared& pp, const RodParameters& initial,
                        RodRefinedInputs state, double sigma_px, int dof,
                        const RodSolveOptions& opt) {
  RodSolution sol;
  if (!in.uncertainty.any()) {  // exact inputs: the adjustment of poses only
    JointProblem jp(in);
    jp.poses_only = true;
    buildJoint(jp, in, pp, initial, opt.centre_model, opt.huber_px);
    solveJoint(jp, opt.max_iterations, "joint adjustment");
    sol.parameters = parametersOf(jp, pp.base);
    sol.refined = givenInputs(in);
    sol.extrinsics = describe(in, pp, sol.parameters, opt.centre_model, "R-joint");
    if (opt.covariance) {
      if (sol.extrinsics.dof <= 0)
        throw SolveError("method R joint adjustment: no redundancy (dof = " +
                         std::to_string(sol.extrinsics.dof) + "), covariance undefined");
      fillCovariance(sol, jp, pp.base, sol.extrinsics.sigma0_px * sol.extrinsics.sigma0_px);
    }
    recordInputs(sol, in, opt);
    return sol;
  }
  if (dof <= 0)
    throw SolveError("method R joint adjustment: no redundancy (dof = " + std::to_string(dof) +
                     "): the image residuals give no noise scale to weigh the priors against");
  // Weighted passes until the residual scale the images are weighted with is the fit's own.
  RodParameters par = initial;
  std::unique_ptr<JointProblem> jp;
  AdjustmentPriors book;
  const WeightedPassesResult passes = runWeightedPasses(sigma_px, [&](double sigma) {
    jp = std::make_unique<JointProblem>(in, &state);
    buildJoint(*jp, in, pp, par, opt.centre_model, opt.huber_px, sigma);
    book = addPriors(*jp, in, opt);
    solveJoint(*jp, opt.max_iterations, "joint adjustment");
    par = parametersOf(*jp, pp.base);
    state = readRefined(*jp, in);
    sol.extrinsics = describe(refinedRodInput(in, state), pp, par, opt.centre_model, "R-joint");
    return sol.extrinsics.sigma0_px;
  });
  state.passes = passes.passes;
  state.residual_sigma_px = passes.sigma_px;
  sol.parameters = par;
  sol.refined = state;
  if (opt.covariance) fillWeightedCovariance(sol, *jp, book, pp.base);
  recordInputs(sol, in, opt);
  return sol;
}

}  // namespace

RodSolution refineRodJoint(const RodInput& in, const RodSolution& initial,
                           const RodSolveOptions& opt) {
  const Prepared pp = prepare(in);
  RodSolution sol = adjustJoint(in, pp, initial.parameters, givenInputs(in),
                                initial.extrinsics.sigma0_px, initial.extrinsics.dof, opt);
  sol.view_poses = initial.view_poses;
  return sol;
}

RodSolution refineRodJointFrom(const RodInput& in, const RodSolution& from,
                               const RodSolveOptions& opt) {
  const Prepared pp = prepare(in);
  if (from.parameters.T_base_cam.size() != in.cameras.size() ||
      from.refined.intrinsics.size() != in.cameras.size() ||
      from.refined.group_offsets_mm.size() != in.rod.group_offsets_mm.size())
    throw InputError("method R warm start: the solution is not of these cameras and rod");
  for (int p : pp.placements)
    if (!from.parameters.T_base_rod.count(p))
      throw InputError("method R warm start: the solution has no rod pose for placement " +
                       std::to_string(p + 1));
  // The redundancy describe() would give: the weighted passes refuse a problem without any.
  int points = 0;
  for (const auto& v : pp.views) points += static_cast<int>(v.circles.size());
  const int dof = 2 * points - 6 * (static_cast<int>(in.cameras.size()) - 1) -
                  6 * static_cast<int>(pp.placements.size());
  // Weighted with the residual scale `from`'s last pass used: on the same views this is that
  // pass again (the same minimum), and the subset's own scale is within a few % of it, so one
  // pass usually settles σ_d where the closed form's start takes two or three.
  const double sigma = from.refined.residual_sigma_px > 0 ? from.refined.residual_sigma_px
                                                          : from.extrinsics.sigma0_px;
  RodSolution sol = adjustJoint(in, pp, from.parameters, from.refined, sigma, dof, opt);
  for (const auto& v : pp.views)
    for (const auto& vp : from.view_poses)
      if (vp.placement == v.placement && vp.camera == v.camera) sol.view_poses.push_back(vp);
  return sol;
}

RodSolution solveRodJoint(const RodInput& in, const RodSolveOptions& opt) {
  return refineRodJoint(in, solveRodClosedForm(in, opt), opt);
}

std::vector<Matrix6d> rodCramerRaoBound(const RodInput& in, const RodParameters& at,
                                        double sigma_px, CentreModel model,
                                        const RodSolveOptions& options) {
  const Prepared pp = prepare(in);
  JointProblem jp(in);
  RodSolution s;
  s.extrinsics = describe(in, pp, at, model, "R-cramer-rao");
  if (in.uncertainty.any()) {
    buildJoint(jp, in, pp, at, model, 0, sigma_px);
    const AdjustmentPriors book = addPriors(jp, in, options);
    fillWeightedCovariance(s, jp, book, pp.base);
  } else {
    jp.poses_only = true;
    buildJoint(jp, in, pp, at, model, 0);
    fillCovariance(s, jp, pp.base, sigma_px * sigma_px);
  }
  std::vector<Matrix6d> out;
  for (const auto& c : s.extrinsics.cameras) out.push_back(c.covariance);
  return out;
}

Pose fitRodPose(const RodInput& in, const std::vector<TargetView>& views,
                const std::vector<Pose>& T_base_cam, const Pose& initial, CentreModel model) {
  if (views.empty()) throw SolveError("method R rod pose: no views to fit");
  const int placement = views.front().placement;
  const CircleGridTarget target(in.target);
  JointProblem jp(in);
  Pose6& rod = jp.rod[placement];
  rod = pose6FromPose(initial);
  for (const auto& T : T_base_cam) jp.cam.push_back(pose6FromPose(T));
  for (const auto& v : views) {
    if (v.placement != placement)
      throw SolveError("method R rod pose: views of placements " + std::to_string(placement) +
                       " and " + std::to_string(v.placement) + " mixed");
    size_t c = 0;
    while (c < in.cameras.size() && in.cameras[c].name != v.camera) ++c;
    if (c == in.cameras.size()) throw InputError(viewName(v) + ": unknown camera");
    const int group = v.group >= 0 ? v.group : in.rod.camera_group.at(v.camera);
    checkViewObservations(target, v.circles, viewName(v));
    for (const auto& o : v.circles) {
      const TargetCircle& tc = target.circle(o.id);
      // Every camera through the camera chain (the base's pose is the identity here).
      jp.problem.AddResidualBlock(
          makeReprojectionCost<RodCameraCost>(
              model,
              circlePoint(tc.centre_target.x(), tc.centre_target.y(), tc.diameter_mm, o.centre_px),
              in.rod.direction_target),
          nullptr, jp.cam[c].data(), rod.data(), jp.lin[c].data(), jp.dist[c].data(),
          &jp.offset[static_cast<size_t>(group)], &jp.scale);
      jp.problem.SetParameterBlockConstant(jp.cam[c].data());
    }
  }
  holdSharedBlocks(jp);
  ceres::Solver::Summary summary;
  ceres::Solve(singleBlockAdjustment().solverOptions(), &jp.problem, &summary);
  if (!summary.IsSolutionUsable())
    throw SolveError("method R rod pose, placement " + std::to_string(placement) + ": " +
                     summary.message);
  return poseFromPose6(rod);
}

}  // namespace spancal
