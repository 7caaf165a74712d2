// The adjustments' covariance into result records (calib/optim/adjustment_covariance.hpp)
// against the closed form of a linear problem with the blocks of a joint adjustment: one
// camera pose (at zero rotation, where the perturbation convention is the pose6 block itself),
// a camera's intrinsics (lin, dist; skew and k3 held exact by their zero variance) and a
// target scale, image residuals weighted by 1/σ² in their loss and whitened priors.
#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <random>

#include "calib/optim/adjustment_covariance.hpp"

namespace spancal {
namespace {

constexpr int kN = 17;  // pose 6, lin 5, dist 5, scale 1

// r = a · [pose, lin, dist, scale] − z.
struct Linear {
  Eigen::Matrix<double, kN, 1> a;
  double z = 0;
  template <typename T>
  bool operator()(const T* pose, const T* lin, const T* dist, const T* scale, T* r) const {
    r[0] = T(-z) + a(16) * scale[0];
    for (int i = 0; i < 6; ++i) r[0] += a(i) * pose[i];
    for (int i = 0; i < 5; ++i) r[0] += a(6 + i) * lin[i] + a(11 + i) * dist[i];
    return true;
  }
};

struct Case {
  ceres::Problem problem;
  std::unique_ptr<ceres::LossFunction> loss;
  double pose[6] = {}, lin[5] = {}, dist[5] = {}, scale = 1;
  Eigen::MatrixXd A;  // image rows
  std::vector<ceres::ResidualBlockId> image;
  IntrinsicsCovariance C_intr = IntrinsicsCovariance::Zero();
  double sigma_scale = 2e-3, sigma_px = 0.5;
  CameraIntrinsics given;
  AdjustmentPriors priors;

  Case() : problem(options()) {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> N;
    loss = std::make_unique<ceres::ScaledLoss>(nullptr, 1 / (sigma_px * sigma_px),
                                               ceres::TAKE_OWNERSHIP);
    A.resize(60, kN);
    for (int k = 0; k < 60; ++k) {
      Linear f;
      for (int i = 0; i < kN; ++i) f.a(i) = N(rng);
      f.z = N(rng);
      A.row(k) = f.a.transpose();
      image.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<Linear, 1, 6, 5, 5, 1>(new Linear(f)), loss.get(), pose,
          lin, dist, &scale));
    }
    const double s[10] = {0.3, 0.4, 0.5, 0.6, 0, 0.01, 0.02, 0.03, 0.04, 0};
    for (int i = 0; i < 10; ++i) C_intr(i, i) = s[i] * s[i];
    given.fx = given.fy = given.cx = given.cy = 0;
    given.skew = 0;
    problem.SetParameterBlockConstant(lin);
    problem.SetParameterBlockConstant(dist);
    problem.SetParameterBlockConstant(&scale);
  }
  static ceres::Problem::Options options() {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    return o;
  }
  AdjustedInputs inputs() { return {{{"cam", lin, dist}}, {}, &scale}; }
  // Free parameters of the problem (ambient index) when the intrinsics are refined: all but
  // skew (10) and k3 (15).
  static std::vector<int> refinedColumns() {
    return {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14, 16};
  }
  // The information of the image residuals and priors over all 17 ambient parameters.
  Eigen::MatrixXd imageInformation() const { return A.transpose() * A / (sigma_px * sigma_px); }
  Eigen::MatrixXd priorInformation(bool intrinsics) const {
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kN, kN);
    for (int i = 0; i < 10; ++i)
      if (intrinsics && C_intr(i, i) > 0) H(6 + i, 6 + i) = 1 / C_intr(i, i);
    H(16, 16) = 1 / (sigma_scale * sigma_scale);
    return H;
  }
};

Eigen::MatrixXd sub(const Eigen::MatrixXd& M, const std::vector<int>& r,
                    const std::vector<int>& c) {
  Eigen::MatrixXd out(r.size(), c.size());
  for (size_t i = 0; i < r.size(); ++i)
    for (size_t j = 0; j < c.size(); ++j) out(i, j) = M(r[i], c[j]);
  return out;
}

double relativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / b.norm();
}

TEST(AdjustmentCovariance, RefinedInputsMarginalGivenTheIntrinsicsAndBudget) {
  Case c;
  addIntrinsicsPrior(c.problem, c.lin, c.dist, c.given, c.C_intr, true, c.priors);
  addScalarPrior(c.problem, &c.scale, 1.0, c.sigma_scale, true, InputSource::Target, c.priors);
  const AdjustmentCovariance a = weightedAdjustmentCovariance(
      c.problem, {{"cam", c.pose}}, c.inputs(), c.image, c.priors, "test");
  // Closed form over the free parameters (skew, k3 out).
  const std::vector<int> f = Case::refinedColumns();
  const Eigen::MatrixXd Hi = sub(c.imageInformation(), f, f);
  const Eigen::MatrixXd Hp = sub(c.priorInformation(true), f, f);
  const Eigen::MatrixXd C = (Hi + Hp).inverse();
  ASSERT_EQ(a.cameras.size(), 1u);
  const Eigen::MatrixXd Cpp = C.topLeftCorner(6, 6);
  EXPECT_LT(relativeError(a.cameras[0].covariance, Cpp), 1e-9);
  // Given the intrinsics (rows 6..13 of the free parameters): the Schur complement.
  const Eigen::MatrixXd Cpu = C.block(0, 6, 6, 8), Cuu = C.block(6, 6, 8, 8);
  EXPECT_LT(relativeError(a.cameras[0].covariance_given_intrinsics,
                          Cpp - Cpu * Cuu.inverse() * Cpu.transpose()),
            1e-8);
  // The intrinsics' block, with zero rows and columns for skew and k3.
  ASSERT_EQ(a.intrinsics.size(), 1u);
  EXPECT_EQ(a.intrinsics[0].row(4).norm(), 0);
  EXPECT_EQ(a.intrinsics[0].col(9).norm(), 0);
  const std::vector<int> ki = {0, 1, 2, 3, 5, 6, 7, 8}, kf = {6, 7, 8, 9, 10, 11, 12, 13};
  EXPECT_LT(relativeError(sub(a.intrinsics[0], ki, ki), sub(C, kf, kf)), 1e-9);
  // Budget: the shares C H_k C of the sources, whose squares add up to the total.
  const ErrorBudget& b = a.cameras[0].budget;
  const Eigen::MatrixXd noise = (C * Hi * C).topLeftCorner(6, 6);
  EXPECT_NEAR(b.noise_mm, std::sqrt(noise.bottomRightCorner<3, 3>().trace()), 1e-9 * b.noise_mm);
  EXPECT_GT(b.intrinsics_mm, 0);
  EXPECT_GT(b.target_mm, 0);
  EXPECT_EQ(b.rod_mm, 0);
  for (const auto& [total, parts] :
       {std::pair{b.total_mm, Eigen::Vector4d(b.noise_mm, b.intrinsics_mm, b.rod_mm, b.target_mm)},
        std::pair{b.total_arcsec, Eigen::Vector4d(b.noise_arcsec, b.intrinsics_arcsec, b.rod_arcsec,
                                                  b.target_arcsec)}})
    EXPECT_NEAR(total * total, parts.squaredNorm(), 1e-9 * total * total);
  // The joint covariance: the pose, the intrinsics and the scale, the pose's block as above.
  EXPECT_EQ(a.joint.blockSize(poseBlockName("cam")), 6);
  EXPECT_EQ(a.joint.blockSize(intrinsicsBlockName("cam")), 10);
  EXPECT_EQ(a.joint.blockSize(kTargetScaleBlock), 1);
  EXPECT_LT(relativeError(a.joint.block(poseBlockName("cam"), poseBlockName("cam")), Cpp), 1e-9);
}

TEST(AdjustmentCovariance, HeldIntrinsicsEnterAsConsiderTermsAndDropOutGivenThem) {
  Case c;
  addIntrinsicsPrior(c.problem, c.lin, c.dist, c.given, c.C_intr, false, c.priors);
  addScalarPrior(c.problem, &c.scale, 1.0, c.sigma_scale, true, InputSource::Target, c.priors);
  EXPECT_TRUE(c.priors.intrinsics.empty());
  ASSERT_EQ(c.priors.held.size(), 2u);
  EXPECT_TRUE(c.problem.IsParameterBlockConstant(c.lin));
  const AdjustmentCovariance a = weightedAdjustmentCovariance(
      c.problem, {{"cam", c.pose}}, c.inputs(), c.image, c.priors, "test");
  // Estimated: pose and scale; the held intrinsics' 1σ propagates through S = H_ee⁻¹ H_ec.
  const std::vector<int> e = {0, 1, 2, 3, 4, 5, 16}, h = {6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  const Eigen::MatrixXd H = c.imageInformation() + c.priorInformation(false);
  const Eigen::MatrixXd Hee_inv = sub(H, e, e).inverse();
  const Eigen::MatrixXd S = Hee_inv * sub(H, e, h);
  const Eigen::MatrixXd consider = S * c.C_intr * S.transpose();
  EXPECT_LT(relativeError(a.cameras[0].covariance, (Hee_inv + consider).topLeftCorner(6, 6)), 1e-9);
  // Given the intrinsics' values: without their consider term.
  EXPECT_LT(relativeError(a.cameras[0].covariance_given_intrinsics, Hee_inv.topLeftCorner(6, 6)),
            1e-9);
  const ErrorBudget& b = a.cameras[0].budget;
  EXPECT_NEAR(b.intrinsics_mm, std::sqrt(consider.block(3, 3, 3, 3).trace()),
              1e-9 * b.intrinsics_mm);
  EXPECT_EQ(a.joint.find(intrinsicsBlockName("cam")), -1);  // held: not estimated
}

TEST(AdjustmentCovariance, ExactInputsScaledWithANoiseOnlyBudget) {
  Case c;  // intrinsics and scale constant, no priors
  const double s2 = 0.03 * 0.03;
  const AdjustmentCovariance a =
      unweightedAdjustmentCovariance(c.problem, {{"cam", c.pose}}, s2, "test");
  const Eigen::MatrixXd Ap = c.A.leftCols(6) / c.sigma_px;  // the loss's weight is in J
  const Eigen::MatrixXd C = (Ap.transpose() * Ap).inverse() * s2;
  EXPECT_LT(relativeError(a.cameras[0].covariance, C), 1e-9);
  EXPECT_EQ(a.cameras[0].covariance_given_intrinsics, a.cameras[0].covariance);
  const ErrorBudget& b = a.cameras[0].budget;
  EXPECT_EQ(b.noise_mm, b.total_mm);
  EXPECT_EQ(b.noise_arcsec, b.total_arcsec);
  EXPECT_EQ(b.intrinsics_mm + b.rod_mm + b.target_mm, 0);
  EXPECT_NEAR(b.total_mm, std::sqrt(C.bottomRightCorner<3, 3>().trace()), 1e-9 * b.total_mm);
  EXPECT_LT(relativeError(a.joint.block(poseBlockName("cam"), poseBlockName("cam")), C), 1e-9);
  EXPECT_TRUE(a.intrinsics.empty());
}

}  // namespace
}  // namespace spancal
