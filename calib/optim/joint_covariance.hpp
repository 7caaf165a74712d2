#pragma once
// The joint covariance of everything a calibration estimated (issue 19 item 1): every non-base
// camera's T_base_cam, every refined camera model, the refined rod group offsets and the plate's
// or bar's scale, with the cross blocks between them — what a measurement system needs for the
// 1σ of anything computed from more than one camera (relativePoseCovariance below), which the
// per-camera 6×6 blocks cannot give.
//
// Rows (docs/conventions.md "The joint covariance"): one JointParameter each, grouped in blocks
// named "<camera>/T_base_cam" (6: δθx δθy δθz rad, δtx δty δtz mm, the perturbation of
// calib/core/extrinsics.hpp: R = exp([δθ]×) R̂, t = t̂ + δt, in the base frame),
// "<camera>/intrinsics" (10: fx fy cx cy skew px, k1 k2 p1 p2 k3 unitless, additive; a
// component held exact has zero rows), "rod/offset_g<g>" (1: mm, additive; g as in
// group_offsets_mm) and "target/scale" (1: unitless, multiplies the plate's or bar's nominal
// size). The base camera has no block (T_base_base = I exactly). The target's placements (rod or
// bar poses) are estimated too but not kept: nuisance parameters no consumer uses, six per
// placement (up to 500), that would make the matrix O(placements²); every kept block is marginal
// over them, which is exact for a Gaussian.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "calib/core/extrinsics.hpp"
#include "calib/core/pose.hpp"

namespace spancal {

struct CovarianceResult;

struct JointParameter {
  std::string block;      // "cam2/T_base_cam", "cam2/intrinsics", "rod/offset_g1", "target/scale"
  std::string component;  // "dtheta_x" … "dt_z", "fx" … "k3", "offset_mm", "scale"
  std::string unit;       // "rad", "mm", "px", "1"
};

struct JointCovariance {
  std::vector<JointParameter> parameters;  // one per row (and column) of `matrix`
  Eigen::MatrixXd matrix;                  // symmetric, positive semi-definite

  bool empty() const { return parameters.empty(); }
  // First row of `block` (its rows are contiguous); -1 when it is not estimated.
  int find(const std::string& block) const;
  int blockSize(const std::string& block) const;
  // Cross block of two named blocks (zero-sized for a missing one).
  Eigen::MatrixXd block(const std::string& a, const std::string& b) const;
};

// The rows of a block of this name, in order (components and units as above); empty for a
// name that is none of these. The camera of a camera's block is not checked here.
std::vector<JointParameter> jointBlockRows(const std::string& block);

// Names of the blocks (one spelling everywhere).
std::string poseBlockName(const std::string& camera);        // "<camera>/T_base_cam"
std::string intrinsicsBlockName(const std::string& camera);  // "<camera>/intrinsics"
std::string rodOffsetBlockName(int group);                   // "rod/offset_g<group>"
inline constexpr const char* kTargetScaleBlock = "target/scale";

// What a solver requested of normalEquationCovariance, block by block in its order: a pose6
// block (one requested block, its value for the angle-axis Jacobian), a camera's intrinsics (two
// requested blocks: lin, dist) or a scalar (one requested block of size 1).
struct JointBlockSpec {
  enum class Kind { CameraPose, Intrinsics, Offset, Scale };
  Kind kind = Kind::CameraPose;
  std::string name;       // camera name (Pose, Intrinsics); ignored for the others
  int group = 0;          // Offset
  Pose6 pose6{};          // Pose: the block's value
  int first_request = 0;  // index of its (first) block in the CovarianceRequest
};

// The covariance over the specs' blocks (each pose block turned into the perturbation
// convention, the cross blocks with it), times `scale` (σ0² for an unweighted problem, 1 for a
// weighted one), symmetrised.
JointCovariance jointCovarianceOf(const CovarianceResult& result,
                                  const std::vector<JointBlockSpec>& specs, double scale = 1);

// First-order covariance of T_a_b = T_base_a⁻¹ T_base_b in the convention of extrinsics.hpp in
// frame a (R_ab = exp([δθ]×) R̂_ab, t_ab = t̂_ab + δt, δθ and δt in a's coordinates), from the
// joint covariance of the two cameras' T_base_cam (C_aa, C_ab = Cov(δ_a, δ_b), C_bb; a base
// camera's blocks are zero). The cross block is what per-camera covariances lack: two cameras
// calibrated through the same placements are correlated.
Eigen::Matrix<double, 6, 6> relativePoseCovariance(const Pose& T_base_a, const Pose& T_base_b,
                                                   const Eigen::Matrix<double, 6, 6>& C_aa,
                                                   const Eigen::Matrix<double, 6, 6>& C_ab,
                                                   const Eigen::Matrix<double, 6, 6>& C_bb);

// The transform T_a_b between two cameras of a solution and its 1σ from the solution's joint
// covariance (relativePoseCovariance).
struct RelativePoseSigma {
  Pose T_a_b = Pose::Identity();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // [δθ, δt], a
  Eigen::Vector3d sigma_rotation_arcsec = Eigen::Vector3d::Zero();  // per axis of frame a
  Eigen::Vector3d sigma_translation_mm = Eigen::Vector3d::Zero();
  CameraSigma sigma;  // the norm (docs/conventions.md "A camera's 1σ")
};
// Throws InputError naming the camera when it is not in `solution`, or when `joint` has no block
// for a non-base camera (re-solve with the joint scheme).
RelativePoseSigma relativePoseSigma(const ExtrinsicsSolution& solution,
                                    const JointCovariance& joint, const std::string& camera_a,
                                    const std::string& camera_b);

}  // namespace spancal
