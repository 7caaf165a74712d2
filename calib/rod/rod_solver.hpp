#pragma once
// Method R solvers (Wu et al. 2018, "calibration of camera arrays without a common field of
// view by a target translated along a rod").
//
// Closed form — the paper's path, eqs. (1)-(6):
//   1. per view: homography + LM pose T_cam_target (eqs. 1-4; calib/optim/pose_refinement.hpp);
//   2. the known translation along the rod puts the target points of one group into the
//      frame of the target at another group (eq. 5), hence into the other camera;
//   3. 3-D point-set alignment between the two cameras' point sets (eq. 6,
//      calib/geometry/point_set_alignment.hpp), pooled over the placements the two share.
//   With 3+ cameras each camera is aligned to its parent in the shortest chains of cameras
//   linked by shared placements, rooted at the base (directly to the base when they share a
//   placement; otherwise through the camera of the level above sharing the most placements;
//   calib/optim/camera_chain.hpp).
//   The closed form carries no covariance (zero): it is not a least-squares estimate of the
//   image data. Its residuals are those of the image data with the extrinsics held fixed and
//   the rod pose of each placement fitted.
//
// Joint adjustment — beyond the paper: one Levenberg-Marquardt over ALL cameras and ALL
// placements (unknowns T_base_cam for every non-base camera and T_base_rod per placement),
// minimising the image residual of every observed circle, with the bias-corrected centroid
// model by default and an optional Huber loss. Started from the closed form; LM never
// increases the cost, so the joint fit is never worse than the closed form on the image data.
// Covariance: (J^T J)^-1 σ0², σ0² = SSR / dof, in the convention of calib/core/extrinsics.hpp.
//
// Inputs with their uncertainty (issue 12; RodInput::uncertainty): the joint adjustment also
// frees, with a Gaussian prior each (calib/optim/prior_costs.hpp), the intrinsics of every
// camera whose covariance is given (components with σ = 0, e.g. skew and k3, stay fixed), the
// offset of every rod group with a 1σ and the plate scale. The image residuals are weighted by
// 1/σ_d², σ_d the residual scale of the fit itself (iterated: σ_d from the previous pass until it
// changes by < 2 %), so the covariance H^-1 is marginal over every refined input; an input with
// a 1σ that is held fixed (RodSolveOptions) enters it as a "consider" term
// (calib/optim/covariance.hpp). The error budget splits it by source.
#include <array>
#include <map>
#include <string>
#include <vector>

#include "calib/core/extrinsics.hpp"
#include "calib/optim/covariance.hpp"
#include "calib/optim/joint_covariance.hpp"
#include "calib/rod/rod_problem.hpp"

namespace spancal {

struct RodSolveOptions {
  CentreModel centre_model = CentreModel::AreaCentroid;  // also used for the per-view poses
  double huber_px = 0;  // > 0: Huber loss with this scale in the joint fit; 0: least squares
  int max_iterations = 200;
  bool covariance = true;  // joint fit only
  // Inputs with a stated 1σ are refined unless held here; held, their 1σ still enters the
  // covariance.
  bool refine_intrinsics = true;
  bool refine_rod_offsets = true;
  bool refine_plate_scale = true;
  // Threads for independent solves (leave-one-out's placements, rod_checks.hpp): 0 the
  // hardware's concurrency. Every solve itself stays on one thread, so the results do not
  // depend on it (calib/core/parallel.hpp).
  int threads = 0;
};

// The inputs after the joint refinement, and how far each moved in units of its prior σ
// ((refined − given) / σ; 0 where exact or held).
struct RodRefinedInputs {
  std::vector<CameraIntrinsics> intrinsics;                    // per camera
  std::vector<std::array<double, 10>> intrinsics_shift_sigma;  // fx fy cx cy skew k1 k2 p1 p2 k3
  std::vector<double> group_offsets_mm, offset_shift_sigma;    // per group
  double plate_scale = 1, plate_scale_shift_sigma = 0;
  double residual_sigma_px = 0;  // σ_d the image residuals were weighted with (0: unweighted)
  int passes = 0;                // adjustments run to settle σ_d
};

// Step-1 pose of one view, independent of every other view (the paper's eqs. 7, 8).
struct RodViewPose {
  int placement = 0;
  std::string camera;
  int group = 0;
  Pose T_cam_target = Pose::Identity();
  int points = 0;
  double rms_px = 0;
};

struct RodSolution {
  ExtrinsicsSolution extrinsics;
  RodParameters parameters;             // T_base_cam (input camera order), T_base_rod
  std::vector<RodViewPose> view_poses;  // per view, input order
  RodRefinedInputs refined;             // the inputs as the joint adjustment left them
  std::vector<ErrorBudget> budget;      // per non-base camera (joint fit with covariance)
  // Joint fit with covariance: every non-base camera's T_base_cam, the refined intrinsics, rod
  // offsets and plate scale, with their cross blocks (joint_covariance.hpp); its diagonal
  // blocks are extrinsics.cameras[].covariance and .intrinsics_covariance.
  JointCovariance joint_covariance;
};

// The input with the refined intrinsics, rod offsets and plate scale of `refined` (what the
// residuals, the leave-one-out prediction and the report use).
RodInput refinedRodInput(const RodInput& input, const RodRefinedInputs& refined);

// Throws SolveError / InputError (rod_problem.hpp: validateRodInput) naming camera/placement.
RodSolution solveRodClosedForm(const RodInput& input, const RodSolveOptions& options = {});
// Closed form, then the joint adjustment.
RodSolution solveRodJoint(const RodInput& input, const RodSolveOptions& options = {});
// Joint adjustment from given initial parameters (the view poses are carried over).
RodSolution refineRodJoint(const RodInput& input, const RodSolution& initial,
                           const RodSolveOptions& options = {});
// Joint adjustment of `input`, whose views are a subset of those `from` was solved on (the same
// cameras and rod), warm-started from `from`: its extrinsics, the rod poses of the placements
// `input` keeps, its refined intrinsics, rod offsets and plate scale, and the residual scale its
// images were weighted with (the first pass's weight). No closed form. Leave-one-out re-adjusts
// this way: one placement less moves the minimum little, so the adjustment starts next to it. The
// priors stay those of input.uncertainty about the given inputs; the view poses are `from`'s of the
// kept views.
RodSolution refineRodJointFrom(const RodInput& input, const RodSolution& from,
                               const RodSolveOptions& options = {});

// Cramér-Rao bound: covariance of every camera's T_base_cam (convention of extrinsics.hpp,
// base camera zero) at the parameters `at` for i.i.d. N(0, sigma_px²) noise on every observed
// circle of input.views (only which circles are observed matters, not their values). With a
// stated input uncertainty it is the bound of the joint problem with those priors (the
// intrinsics, offsets and scale at their given values, refined as `options` says).
std::vector<Matrix6d> rodCramerRaoBound(const RodInput& input, const RodParameters& at,
                                        double sigma_px,
                                        CentreModel model = CentreModel::AreaCentroid,
                                        const RodSolveOptions& options = {});

// Rod pose of one placement fitted to the given views (all of that placement) with the
// extrinsics T_base_cam (input camera order) held fixed, from `initial`. Used to predict a
// view from the others (leave-one-out, rod_checks.hpp).
Pose fitRodPose(const RodInput& input, const std::vector<TargetView>& views,
                const std::vector<Pose>& T_base_cam, const Pose& initial,
                CentreModel model = CentreModel::AreaCentroid);

}  // namespace spancal
