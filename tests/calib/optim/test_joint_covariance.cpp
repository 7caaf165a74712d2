// relativePoseCovariance (calib/optim/joint_covariance.hpp) against sampling: correlated
// perturbations of two cameras' T_base_cam drawn from a joint covariance, composed exactly into
// T_a_b, give the sample covariance the first-order formula predicts; the cross block matters.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <random>

#include "calib/optim/joint_covariance.hpp"

namespace spancal {
namespace {

using M6 = Eigen::Matrix<double, 6, 6>;
using V6 = Eigen::Matrix<double, 6, 1>;

// The perturbation convention of calib/core/extrinsics.hpp applied to a pose.
Pose perturbed(const Pose& T, const V6& d) {
  Pose out = Pose::Identity();
  const Eigen::Vector3d w = d.head<3>();
  const Eigen::Matrix3d R = w.norm() > 0
                                ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix()
                                : Eigen::Matrix3d::Identity();
  out.linear() = R * T.rotation();
  out.translation() = T.translation() + d.tail<3>();
  return out;
}

V6 errorOf(const Pose& truth, const Pose& est) {
  const Eigen::AngleAxisd aa(est.rotation() * truth.rotation().transpose());
  V6 e;
  e << aa.axis() * aa.angle(), est.translation() - truth.translation();
  return e;
}

TEST(JointCovariance, RelativePoseCovarianceMatchesSampling) {
  const Pose A = Eigen::Translation3d(2000, 30, -50) *
                 Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 1, 0.1).normalized());
  const Pose B = Eigen::Translation3d(4100, -20, 80) *
                 Eigen::AngleAxisd(-0.7, Eigen::Vector3d(0.1, 1, -0.3).normalized());
  // A joint covariance with strong cross correlation: 12×12 from a random factor, rotation
  // rows at (1e-5 rad)², translation rows at (0.05 mm)².
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N(0, 1);
  Eigen::Matrix<double, 12, 12> L;
  for (int i = 0; i < 12; ++i)
    for (int k = 0; k < 12; ++k) L(i, k) = N(rng) + (i % 6 == k % 6 ? 2.0 : 0.0);
  Eigen::Matrix<double, 12, 1> s;
  s << 1e-5, 1e-5, 1e-5, 0.05, 0.05, 0.05, 1e-5, 1e-5, 1e-5, 0.05, 0.05, 0.05;
  const Eigen::Matrix<double, 12, 12> F = s.asDiagonal() * L / 4;
  const Eigen::Matrix<double, 12, 12> C = F * F.transpose();
  const M6 Caa = C.topLeftCorner<6, 6>(), Cab = C.topRightCorner<6, 6>(),
           Cbb = C.bottomRightCorner<6, 6>();
  const M6 pred = relativePoseCovariance(A, B, Caa, Cab, Cbb);
  const M6 without = relativePoseCovariance(A, B, Caa, M6::Zero(), Cbb);
  const Pose Tab = A.inverse() * B;
  M6 sample = M6::Zero();
  const int n = 20000;
  for (int t = 0; t < n; ++t) {
    Eigen::Matrix<double, 12, 1> z;
    for (int i = 0; i < 12; ++i) z(i) = N(rng);
    const Eigen::Matrix<double, 12, 1> d = F * z;
    const V6 e = errorOf(Tab, perturbed(A, d.head<6>()).inverse() * perturbed(B, d.tail<6>()));
    sample += e * e.transpose() / n;
  }
  // Each variance within 5 % (sampling error of 20000 draws is ~1 %), and the formula
  // without the cross block is far off on at least one axis.
  double worst_without = 0;
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(sample(i, i) / pred(i, i), 1.0, 0.05) << "axis " << i;
    worst_without = std::max(worst_without, std::abs(without(i, i) / sample(i, i) - 1));
  }
  EXPECT_GT(worst_without, 0.2);
  // The correlations too.
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < i; ++k)
      EXPECT_NEAR(sample(i, k) / std::sqrt(sample(i, i) * sample(k, k)),
                  pred(i, k) / std::sqrt(pred(i, i) * pred(k, k)), 0.05)
          << i << "," << k;
}

TEST(JointCovariance, FromTheBaseCameraItIsTheCamerasOwnBlock) {
  const Pose B =
      Eigen::Translation3d(1000, 5, 6) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY());
  M6 Cbb = M6::Identity() * 1e-4;
  Cbb(0, 4) = Cbb(4, 0) = 3e-5;
  const M6 C = relativePoseCovariance(Pose::Identity(), B, M6::Zero(), M6::Zero(), Cbb);
  EXPECT_LT((C - Cbb).norm(), 1e-18);
}

}  // namespace
}  // namespace spancal
