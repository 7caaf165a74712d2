#pragma once
// Method R's least-squares problem, as the closed form's rod-pose fit, the joint adjustment and
// the Cramér-Rao bound build it (rod_solver.hpp): the blocks, the residuals of every placement
// view and free view, the priors, and what is read back from the solved problem. Internal to
// calib/rod: the solver's header is the interface.
//
// Blocks: T_base_cam per camera (the base's unused), T_base_rod per placement, T_cam_target per
// free view (issue 24), and the blocks every residual shares, constant unless refined: the
// intrinsics per camera (lin = fx fy cx cy skew, dist = k1 k2 p1 p2 k3), the offset per rod
// group, the plate scale. A free view's residuals use the given plate at scale 1: the plate's
// scale and the distance of a freely held plate are one direction in the images, so the scale
// comes from the rod alone and the free view's pose absorbs it.
#include <ceres/ceres.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "calib/optim/adjustment_covariance.hpp"
#include "calib/rod/rod_solver.hpp"

namespace spancal::rod_detail {

// Validated input with indices resolved.
struct Prepared {
  CircleGridTarget target;
  std::vector<TargetView> views;  // groups resolved
  std::vector<int> view_cam;      // camera index per view
  int base = 0;
  std::vector<int> placements;  // sorted, distinct
  std::vector<int> free_cam;    // camera index per free view
  // Per camera: its intrinsics estimated without a prior (estimatesIntrinsicsFreely), and the
  // options let them be refined.
  std::vector<char> free_intrinsics;
  int free_intrinsic_parameters = 0;  // what those take from the redundancy
  // detectorWeight()'s reference (calib/optim/detector_weight.hpp); 0: equal weights.
  double sigma_ref_px = 0;
};

Prepared prepare(const RodInput& in, const RodSolveOptions& opt);

std::string viewName(const TargetView& v);
std::string freeViewName(const FreeView& f);
Pose rodOffset(const RodInput& in, int group);

// The problem. Blocks live in containers sized before any residual is added (stable addresses).
struct JointProblem {
  explicit JointProblem(const RodInput& in, const RodRefinedInputs* start = nullptr);
  std::unique_ptr<ceres::LossFunction> loss;  // shared by all residual blocks; outlives problem
  // Per-circle detector weights around `loss` (calib/optim/detector_weight.hpp; owned here).
  std::vector<std::unique_ptr<ceres::LossFunction>> circle_losses;
  std::vector<Pose6> cam;                        // per camera (the base's is unused)
  std::map<int, Pose6> rod;                      // per placement
  std::vector<Pose6> free;                       // per free view: T_cam_target
  std::vector<std::array<double, 5>> lin, dist;  // per camera
  std::vector<double> offset;                    // per rod group, mm
  double scale = 1;                              // plate scale
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> image_residuals;  // of the placement views
  std::vector<ceres::ResidualBlockId> free_residuals;   // of the free views
  int residuals = 0;
  // The shared blocks stay constant in this problem: its residuals take them as constants,
  // and they are no parameter blocks of it. Free views are left out (they tell the intrinsics
  // only).
  bool poses_only = false;
};

// Adds every view (and, unless poses_only, every free view); the problem shares one loss
// function it does not own. sigma_px > 0: the image residuals weighted by 1 / sigma_px² (with
// priors beside them). Every shared block is held constant after it.
void buildJoint(JointProblem& jp, const RodInput& in, const Prepared& pp, const RodParameters& init,
                CentreModel model, double huber_px, double sigma_px = 0);
// Holds the shared blocks (intrinsics, rod offsets, plate scale) constant.
void holdSharedBlocks(JointProblem& jp);
// Frees the refined inputs with their priors, and the intrinsics estimated without one; records
// the held ones with a 1σ for the covariance. The free views' residuals count as the
// intrinsics' source in the error budget (they inform nothing else).
AdjustmentPriors addPriors(JointProblem& jp, const RodInput& in, const Prepared& pp,
                           const RodSolveOptions& opt);

RodRefinedInputs givenInputs(const RodInput& in);
// The shared blocks' values as refined, with the shift of each in prior σ.
RodRefinedInputs readRefined(const JointProblem& jp, const RodInput& in);
void solveJoint(JointProblem& jp, int max_iterations, const std::string& what);
RodParameters parametersOf(const JointProblem& jp, int base);

// The problem's redundancy: 2 per observed circle (placement and free views) less the poses and
// the intrinsics estimated without a prior.
int redundancy(const RodInput& in, const Prepared& pp);
// Residuals per placement view and camera from the parameters, into an ExtrinsicsSolution; σ0
// over every image residual (free views too) with redundancy()'s dof.
ExtrinsicsSolution describe(const RodInput& in, const Prepared& pp, const RodParameters& par,
                            CentreModel model, const std::string& method);

// Exact inputs: the poses' covariance (JᵀJ)⁻¹ times `scale` (σ0², or σ² for the bound).
void fillCovariance(RodSolution& sol, JointProblem& jp, int base, double scale);
// Covariance of a weighted problem: H⁻¹ marginal over every refined input, plus the consider
// terms of the held ones, split by source into the error budget.
void fillWeightedCovariance(RodSolution& sol, JointProblem& jp, const AdjustmentPriors& book,
                            int base);
// The refined intrinsics and their shifts into the solution's cameras.
void recordInputs(RodSolution& sol, const RodInput& in, const Prepared& pp,
                  const RodSolveOptions& opt);

}  // namespace spancal::rod_detail
