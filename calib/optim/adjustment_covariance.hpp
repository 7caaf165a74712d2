#pragma once
// What a joint adjustment's result carries about its uncertainty, computed once for methods R
// and L (rod_solver.hpp, line_bundle.hpp; issue 20): from the solved problem, the covariance of
// every non-base camera's T_base_cam (placements and refined inputs marginalised,
// calib/optim/covariance.hpp), the same given the intrinsics, each camera's error budget by
// source, every refined camera model's 10×10 block and the joint covariance of them all
// (joint_covariance.hpp).
//
// Two problems, as the adjustments build them:
// - exact inputs (no stated 1σ): the poses only are estimated and the residuals are unweighted,
//   so C = (JᵀJ)⁻¹ σ0² (σ0² = SSR / dof, or σ² of the Cramér-Rao bound): `scale`. Its budget
//   is detection noise only, and given the intrinsics it is C itself (they are exact);
// - inputs with a stated 1σ (weighted_passes.hpp): the image residuals carry 1/σ_d² in their
//   loss and the priors are whitened, so C = H⁻¹ unscaled, plus the consider terms of inputs
//   held with a 1σ. The budget splits C by source: the image residuals (noise), the priors and
//   held inputs of the intrinsics, of the rod's group offsets (method R) and of the target's
//   scale (R's plate, L's bar spacing). Given the intrinsics: the Schur complement of the
//   joint covariance on the intrinsics' rows (covariance.hpp: conditionalCovariance), with the
//   held intrinsics' consider terms taken out first (held, they are their given values).
#include <ceres/problem.h>

#include <array>
#include <string>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/core/extrinsics.hpp"
#include "calib/optim/covariance.hpp"
#include "calib/optim/joint_covariance.hpp"

namespace spancal {

// A non-base camera's pose block in the problem.
struct AdjustedPose {
  std::string camera;
  double* pose6 = nullptr;  // [angle-axis, t] of T_base_cam
};

// The input blocks of a weighted adjustment: the intrinsics of every camera whose blocks are in
// the problem (estimated or held; each gets its 10×10 block); offsets and scale may be absent
// from it or constant (only estimated ones enter the joint covariance).
struct AdjustedInputs {
  struct Intrinsics {
    std::string camera;
    double* lin = nullptr;   // fx fy cx cy skew
    double* dist = nullptr;  // k1 k2 p1 p2 k3
  };
  std::vector<Intrinsics> intrinsics;
  std::vector<std::pair<int, double*>> group_offsets;  // rod group, its offset block (R)
  double* scale = nullptr;                             // plate or bar scale; null: none
};

// The error budget's sources (ErrorBudget) other than the image residuals.
enum class InputSource { Intrinsics, Rod, Target };

// Residual blocks of the priors by source, and the inputs held with a stated 1σ.
struct AdjustmentPriors {
  std::vector<ceres::ResidualBlockId> intrinsics, rod, target;
  struct Held {
    CovarianceRequest::Considered block;
    InputSource source = InputSource::Intrinsics;
  };
  std::vector<Held> held;
};

// Frees a camera's intrinsics blocks with the Gaussian prior N(given, C) (calib/optim/
// prior_costs.hpp: IntrinsicsPrior; components with C_ii = 0 stay fixed through a
// SubsetManifold), or, refine = false, leaves them constant and records them held with C. The
// blocks must be in the problem, constant.
void addIntrinsicsPrior(ceres::Problem& problem, double* lin, double* dist,
                        const CameraIntrinsics& given, const IntrinsicsCovariance& C, bool refine,
                        AdjustmentPriors& priors);
// Frees a camera's intrinsics blocks without a prior (issue 24: a camera whose free views tell
// them): fx fy cx cy and k1 k2 p1 p2; skew and k3 stay fixed, as in calibrateIntrinsics'
// defaults (calib/intrinsics). The blocks must be in the problem. Returns the number of
// parameters freed (8).
int freeIntrinsics(ceres::Problem& problem, double* lin, double* dist);
// The same for a scalar block (ScalarPrior N(given, sigma²)), of the given source.
void addScalarPrior(ceres::Problem& problem, double* block, double given, double sigma, bool refine,
                    InputSource source, AdjustmentPriors& priors);

// The refined intrinsics: `given` with the values of the blocks lin, dist as adjusted, and how
// far each component moved in units of its prior σ ((refined − given) / σ; 0 where σ = 0).
CameraIntrinsics adjustedIntrinsics(const CameraIntrinsics& given, const double* lin,
                                    const double* dist);
std::array<double, 10> intrinsicsShiftSigma(const CameraIntrinsics& given, const double* lin,
                                            const double* dist, const IntrinsicsCovariance& C);

struct AdjustedCameraCovariance {
  std::string camera;
  Matrix6d covariance = Matrix6d::Zero();  // perturbation convention (calib/core/extrinsics.hpp)
  Matrix6d covariance_given_intrinsics = Matrix6d::Zero();
  ErrorBudget budget;
};

struct AdjustmentCovariance {
  std::vector<AdjustedCameraCovariance> cameras;  // in the order of the poses given
  std::vector<IntrinsicsCovariance> intrinsics;   // in the order of AdjustedInputs::intrinsics
  JointCovariance joint;
};

// Exact inputs: the poses' covariance times `scale`. Throws SolveError naming `who`
// (normalEquationCovariance).
AdjustmentCovariance unweightedAdjustmentCovariance(ceres::Problem& problem,
                                                    const std::vector<AdjustedPose>& poses,
                                                    double scale, const std::string& who);

// Inputs with a stated 1σ: `image` the image residual blocks (weighted in their loss).
AdjustmentCovariance weightedAdjustmentCovariance(ceres::Problem& problem,
                                                  const std::vector<AdjustedPose>& poses,
                                                  const AdjustedInputs& inputs,
                                                  const std::vector<ceres::ResidualBlockId>& image,
                                                  const AdjustmentPriors& priors,
                                                  const std::string& who);

}  // namespace spancal
