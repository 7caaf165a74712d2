#include "calib/rod/rod_solver.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <memory>
#include <set>

#include "calib/core/error.hpp"
#include "calib/geometry/point_set_alignment.hpp"
#include "calib/intrinsics/intrinsics_calibration.hpp"
#include "calib/optim/camera_chain.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/optim/reprojection_costs.hpp"
#include "calib/optim/solver_options.hpp"
#include "calib/optim/weighted_passes.hpp"
#include "calib/rod/rod_joint_problem.hpp"

namespace spancal {

using namespace rod_detail;

namespace {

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

// The input with the intrinsics the adjustment starts from: a camera whose intrinsics are
// estimated without a prior starts from a calibration on its free views alone (Zhang's method,
// calib/intrinsics), not from the given values, which may be nominal (focal length from the lens,
// centre at the image centre, no distortion) and too far off for the closed form's poses.
RodInput startingInput(const RodInput& in, const Prepared& pp, const RodSolveOptions& opt) {
  RodInput start = in;
  for (size_t k = 0; k < in.cameras.size(); ++k) {
    if (!pp.free_intrinsics[k]) continue;
    std::vector<CircleObservations> views;
    for (size_t fi = 0; fi < in.free_views.size(); ++fi)
      if (pp.free_cam[fi] == static_cast<int>(k)) views.push_back(in.free_views[fi].circles);
    const CameraIntrinsics& given = in.cameras[k].intrinsics;
    IntrinsicsOptions io;
    io.centre_model = opt.centre_model;
    io.min_views = kMinFreeViews;
    try {
      start.cameras[k].intrinsics =
          calibrateIntrinsics(pp.target, views, given.width, given.height, io).intrinsics;
    } catch (const std::runtime_error& e) {
      throw SolveError("camera " + in.cameras[k].name +
                       ": no start for its intrinsics from its free views: " + e.what());
    }
  }
  return start;
}

// Each free view's pose from its own circles, with the intrinsics of `in`.
std::vector<Pose> freeViewPoses(const RodInput& in, const Prepared& pp,
                                const RodSolveOptions& opt) {
  TargetPoseOptions po;
  po.centre_model = opt.centre_model;
  std::vector<Pose> out;
  for (size_t fi = 0; fi < in.free_views.size(); ++fi)
    out.push_back(estimateTargetPose(in.cameras[static_cast<size_t>(pp.free_cam[fi])].intrinsics,
                                     pp.target, in.free_views[fi].circles, po,
                                     freeViewName(in.free_views[fi]))
                      .T_cam_target);
  return out;
}

RodSolution closedForm(const RodInput& in, const Prepared& pp, const RodSolveOptions& opt);

}  // namespace

RodSolution solveRodClosedForm(const RodInput& given, const RodSolveOptions& opt) {
  const Prepared pp = prepare(given, opt);
  const RodInput start = startingInput(given, pp, opt);
  RodSolution sol = closedForm(start, pp, opt);
  // What the adjustment starts from (refineRodJoint takes the free-view cameras' intrinsics).
  sol.refined = givenInputs(start);
  return sol;
}

namespace {

RodSolution closedForm(const RodInput& in, const Prepared& pp, const RodSolveOptions& opt) {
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
  sol.parameters.T_cam_target_free = freeViewPoses(in, pp, opt);
  sol.extrinsics = describe(in, pp, sol.parameters, opt.centre_model, "R-closed-form");
  return sol;
}

}  // namespace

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

// The joint adjustment from the poses `initial` with the shared blocks (intrinsics, rod offsets,
// plate scale) starting at `state`; with an input with a stated 1σ, weighted passes from the
// residual scale `sigma_px`. `dof`: the problem's redundancy (the weighted passes need > 0).
RodSolution adjustJoint(const RodInput& in, const Prepared& pp, const RodParameters& initial,
                        RodRefinedInputs state, double sigma_px, int dof,
                        const RodSolveOptions& opt) {
  RodSolution sol;
  if (!in.uncertainty.any() && in.free_views.empty()) {  // exact inputs: poses only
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
    recordInputs(sol, in, pp, opt);
    return sol;
  }
  if (dof <= 0)
    throw SolveError("method R joint adjustment: no redundancy (dof = " + std::to_string(dof) +
                     "): the image residuals give no noise scale to weigh the priors against");
  // Weighted passes until the residual scale the images are weighted with is the fit's own.
  RodParameters par = initial;
  if (par.T_cam_target_free.size() != in.free_views.size())
    par.T_cam_target_free = freeViewPoses(refinedRodInput(in, state), pp, opt);
  std::unique_ptr<JointProblem> jp;
  AdjustmentPriors book;
  const WeightedPassesResult passes = runWeightedPasses(sigma_px, [&](double sigma) {
    jp = std::make_unique<JointProblem>(in, &state);
    buildJoint(*jp, in, pp, par, opt.centre_model, opt.huber_px, sigma);
    book = addPriors(*jp, in, pp, opt);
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
  recordInputs(sol, in, pp, opt);
  return sol;
}

}  // namespace

RodSolution refineRodJoint(const RodInput& in, const RodSolution& initial,
                           const RodSolveOptions& opt) {
  const Prepared pp = prepare(in, opt);
  // The intrinsics estimated without a prior start where `initial` has them (the closed form's
  // calibration on the free views); every other input at its given value.
  RodRefinedInputs state = givenInputs(in);
  for (size_t k = 0; k < in.cameras.size(); ++k)
    if (pp.free_intrinsics[k] && k < initial.refined.intrinsics.size())
      state.intrinsics[k] = initial.refined.intrinsics[k];
  RodSolution sol = adjustJoint(in, pp, initial.parameters, state, initial.extrinsics.sigma0_px,
                                initial.extrinsics.dof, opt);
  sol.view_poses = initial.view_poses;
  return sol;
}

RodSolution refineRodJointFrom(const RodInput& in, const RodSolution& from,
                               const RodSolveOptions& opt) {
  const Prepared pp = prepare(in, opt);
  if (from.parameters.T_base_cam.size() != in.cameras.size() ||
      from.refined.intrinsics.size() != in.cameras.size() ||
      from.refined.group_offsets_mm.size() != in.rod.group_offsets_mm.size())
    throw InputError("method R warm start: the solution is not of these cameras and rod");
  for (int p : pp.placements)
    if (!from.parameters.T_base_rod.count(p))
      throw InputError("method R warm start: the solution has no rod pose for placement " +
                       std::to_string(p + 1));
  // The redundancy describe() would give: the weighted passes refuse a problem without any.
  const int dof = redundancy(in, pp);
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
  const Prepared pp = prepare(in, options);
  JointProblem jp(in);
  RodSolution s;
  s.extrinsics = describe(in, pp, at, model, "R-cramer-rao");
  if (in.uncertainty.any() || !in.free_views.empty()) {
    buildJoint(jp, in, pp, at, model, 0, sigma_px);
    const AdjustmentPriors book = addPriors(jp, in, pp, options);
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