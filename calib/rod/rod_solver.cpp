#include "calib/rod/rod_solver.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <deque>
#include <memory>
#include <set>

#include "calib/core/error.hpp"
#include "calib/geometry/point_set_alignment.hpp"
#include "calib/optim/pose_refinement.hpp"
#include "calib/optim/reprojection_costs.hpp"
#include "calib/optim/solver_options.hpp"

namespace spancal {
namespace {

// Validated input with indices resolved.
struct Prepared {
  CircleGridTarget target;
  std::vector<RodView> views;  // groups resolved
  std::vector<int> view_cam;   // camera index per view
  int base = 0;
  std::vector<int> placements;  // sorted, distinct
};

Prepared prepare(const RodInput& in) {
  std::vector<RodView> views = validateRodInput(in);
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

std::string viewName(const RodView& v) {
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

// The joint least-squares problem: camera and rod poses, and the blocks every residual shares
// that are held constant unless refined (intrinsics per camera, offset per rod group, plate
// scale). Blocks live in containers sized before any residual is added (stable addresses).
struct JointProblem {
  explicit JointProblem(const RodInput& in)
      : lin(in.cameras.size()), dist(in.cameras.size()), offset(in.rod.group_offsets_mm) {
    for (size_t k = 0; k < in.cameras.size(); ++k) {
      lin[k] = in.cameras[k].intrinsics.linearArray();
      dist[k] = in.cameras[k].intrinsics.dist.asArray();
    }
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
};

void addViewResiduals(JointProblem& jp, const RodInput& in, const Prepared& pp, size_t vi,
                      CentreModel model, ceres::LossFunction* loss) {
  const RodView& v = pp.views[vi];
  const size_t c = static_cast<size_t>(pp.view_cam[vi]);
  const size_t g = static_cast<size_t>(v.group);
  double* rod = jp.rod.at(v.placement).data();
  for (const auto& o : v.circles) {
    const TargetCircle& tc = pp.target.circle(o.id);
    const CirclePoint cp =
        circlePoint(tc.centre_target.x(), tc.centre_target.y(), tc.diameter_mm, o.centre_px);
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
void buildJoint(JointProblem& jp, const RodInput& in, const Prepared& pp, const RodParameters& init,
                CentreModel model, double huber_px) {
  for (size_t k = 0; k < in.cameras.size(); ++k)
    jp.cam.push_back(pose6FromPose(init.T_base_cam[k]));
  for (int p : pp.placements) jp.rod[p] = pose6FromPose(init.T_base_rod.at(p));
  if (huber_px > 0) jp.loss = std::make_unique<ceres::HuberLoss>(huber_px);
  for (size_t vi = 0; vi < pp.views.size(); ++vi)
    addViewResiduals(jp, in, pp, vi, model, jp.loss.get());
  holdSharedBlocks(jp);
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
  std::vector<double> cam_ss(in.cameras.size(), 0);
  std::vector<int> cam_n(in.cameras.size(), 0);
  double ss = 0;
  int n = 0;
  for (size_t vi = 0; vi < pp.views.size(); ++vi) {
    const RodView& v = pp.views[vi];
    const size_t c = static_cast<size_t>(pp.view_cam[vi]);
    const Pose T =
        par.T_base_cam[c].inverse() * par.T_base_rod.at(v.placement) * rodOffset(in, v.group);
    const ViewFit f = viewFit(in.cameras[c].intrinsics, pp.target, v.circles, T, model);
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
    const RodView& v = pp.views[vi];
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

void fillCovariance(ExtrinsicsSolution& s, JointProblem& jp, int base, double scale) {
  std::vector<double*> blocks;
  std::vector<size_t> which;
  for (size_t c = 0; c < jp.cam.size(); ++c)
    if (static_cast<int>(c) != base) {
      blocks.push_back(jp.cam[c].data());
      which.push_back(c);
    }
  const auto covs = poseCovariances(jp.problem, blocks, "method R joint adjustment");
  for (size_t k = 0; k < which.size(); ++k) {
    CameraExtrinsics& e = s.cameras[which[k]];
    e.covariance = covs[k] * scale;
    e.sigma_rotation_arcsec = sigmaRotationArcsec(e.covariance);
    e.sigma_translation_mm = sigmaTranslationMm(e.covariance);
  }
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
  std::vector<int> parent(nc, -2);
  std::vector<Pose> T_base_cam(nc, Pose::Identity());
  std::vector<int> order;
  parent[static_cast<size_t>(pp.base)] = -1;
  std::deque<int> queue = {pp.base};
  while (!queue.empty()) {
    const int a = queue.front();
    queue.pop_front();
    order.push_back(a);
    for (size_t b = 0; b < nc; ++b) {
      if (parent[b] != -2) continue;
      bool linked = false;
      for (int p : cam_placements[b])
        linked = linked || cam_placements[static_cast<size_t>(a)].count(p);
      if (!linked) continue;
      parent[b] = a;
      T_base_cam[b] = T_base_cam[static_cast<size_t>(a)] *
                      alignCameras(in, pp, sol.view_poses, a, static_cast<int>(b));
      queue.push_back(static_cast<int>(b));
    }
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
  buildJoint(jp, in, pp, par, opt.centre_model, 0);
  for (size_t c = 0; c < nc; ++c)
    if (static_cast<int>(c) != pp.base && jp.problem.HasParameterBlock(jp.cam[c].data()))
      jp.problem.SetParameterBlockConstant(jp.cam[c].data());
  solveJoint(jp, opt.max_iterations, "closed form (rod poses)");
  sol.parameters = parametersOf(jp, pp.base);
  sol.extrinsics = describe(in, pp, sol.parameters, opt.centre_model, "R-closed-form");
  return sol;
}

RodSolution refineRodJoint(const RodInput& in, const RodSolution& initial,
                           const RodSolveOptions& opt) {
  const Prepared pp = prepare(in);
  JointProblem jp(in);
  buildJoint(jp, in, pp, initial.parameters, opt.centre_model, opt.huber_px);
  solveJoint(jp, opt.max_iterations, "joint adjustment");
  RodSolution sol;
  sol.view_poses = initial.view_poses;
  sol.parameters = parametersOf(jp, pp.base);
  sol.extrinsics = describe(in, pp, sol.parameters, opt.centre_model, "R-joint");
  if (opt.covariance) {
    if (sol.extrinsics.dof <= 0)
      throw SolveError("method R joint adjustment: no redundancy (dof = " +
                       std::to_string(sol.extrinsics.dof) + "), covariance undefined");
    fillCovariance(sol.extrinsics, jp, pp.base,
                   sol.extrinsics.sigma0_px * sol.extrinsics.sigma0_px);
  }
  return sol;
}

RodSolution solveRodJoint(const RodInput& in, const RodSolveOptions& opt) {
  return refineRodJoint(in, solveRodClosedForm(in, opt), opt);
}

std::vector<Matrix6d> rodCramerRaoBound(const RodInput& in, const RodParameters& at,
                                        double sigma_px, CentreModel model) {
  const Prepared pp = prepare(in);
  JointProblem jp(in);
  buildJoint(jp, in, pp, at, model, 0);
  ExtrinsicsSolution s = describe(in, pp, at, model, "R-cramer-rao");
  fillCovariance(s, jp, pp.base, sigma_px * sigma_px);
  std::vector<Matrix6d> out;
  for (const auto& c : s.cameras) out.push_back(c.covariance);
  return out;
}

Pose fitRodPose(const RodInput& in, const std::vector<RodView>& views,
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

std::string RodSolver::method() const {
  return stage_ == Stage::Joint ? "R-joint" : "R-closed-form";
}

ExtrinsicsSolution RodSolver::solve() const {
  return stage_ == Stage::Joint ? solveRodJoint(input_, options_).extrinsics
                                : solveRodClosedForm(input_, options_).extrinsics;
}

}  // namespace spancal
