// normalEquationCovariance (calib/optim/covariance.hpp) against the closed form of a linear
// least-squares problem: parameters 10 orders of magnitude apart, the split by source, the
// consider term of a held block, and the refusal of a real null space.
#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <random>

#include "calib/core/error.hpp"
#include "calib/optim/covariance.hpp"

namespace spancal {
namespace {

// (A^T A)^-1 through a QR of A (stable for badly scaled columns, unlike forming A^T A).
Eigen::MatrixXd inverseNormal(const Eigen::MatrixXd& A) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd R = qr.matrixQR().topRows(A.cols()).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd Ri = R.inverse();
  return Ri * Ri.transpose();
}

// r = a·x + b·y − z with a, b fixed per residual; x and y are 2-vectors (one block each).
struct Linear {
  Eigen::Vector4d a;
  double z = 0;
  template <typename T>
  bool operator()(const T* x, const T* y, T* r) const {
    r[0] = a(0) * x[0] + a(1) * x[1] + a(2) * y[0] + a(3) * y[1] - z;
    return true;
  }
};

struct Problem {
  ceres::Problem problem;
  double x[2] = {0, 0}, y[2] = {0, 0};
  Eigen::MatrixXd A;  // rows a
  std::vector<ceres::ResidualBlockId> first, second;
  explicit Problem(bool degenerate) {
    std::mt19937 rng(3);
    std::normal_distribution<double> N;
    const int n = 30;
    A.resize(n, 4);
    // Column scales 1e5 .. 1e-5: the parameters of a long camera chain in mm and rad.
    const Eigen::Vector4d scale(1e5, 1.0, 1e-3, 1e-5);
    for (int i = 0; i < n; ++i) {
      Eigen::Vector4d a(N(rng), N(rng), N(rng), N(rng));
      a = a.cwiseProduct(scale);
      if (degenerate) a(3) = a(2) * 1e-2;  // y[1] always with y[0]: a null direction
      A.row(i) = a.transpose();
      auto* f = new ceres::AutoDiffCostFunction<Linear, 1, 2, 2>(new Linear{a, N(rng)});
      (i < n / 2 ? first : second).push_back(problem.AddResidualBlock(f, nullptr, x, y));
    }
  }
};

TEST(NormalEquationCovariance, MatchesTheClosedFormAcrossTenOrdersOfMagnitude) {
  Problem p(false);
  CovarianceRequest req;
  req.blocks = {p.x, p.y};
  req.sources = {{p.first, 1.0}, {p.second, 1.0}};
  const CovarianceResult c = normalEquationCovariance(p.problem, req, "test");
  const Eigen::MatrixXd expect = inverseNormal(p.A);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      EXPECT_NEAR(c.covariance(i, j), expect(i, j), 1e-8 * std::sqrt(expect(i, i) * expect(j, j)));
  // The shares of the two halves of the residuals add up to the whole.
  ASSERT_EQ(c.by_source.size(), 2u);
  EXPECT_LT((c.by_source[0] + c.by_source[1] - c.covariance).norm(), 1e-9 * c.covariance.norm());
  EXPECT_EQ(c.block(1, 1).rows(), 2);
}

TEST(NormalEquationCovariance, ConsiderTermOfAHeldBlock) {
  Problem p(false);
  p.problem.SetParameterBlockConstant(p.y);
  CovarianceRequest req;
  req.blocks = {p.x};
  const Eigen::Matrix2d Sy = Eigen::Vector2d(4e4, 9e8).asDiagonal();  // y's own covariance
  req.considered = {{p.y, Sy}};
  const CovarianceResult c = normalEquationCovariance(p.problem, req, "test");
  const Eigen::MatrixXd Ax = p.A.leftCols(2), Ay = p.A.rightCols(2);
  const Eigen::MatrixXd Hxx_inv = inverseNormal(Ax);
  const Eigen::MatrixXd S = Ax.householderQr().solve(Ay);  // dx/dy of the estimate (sign aside)
  const Eigen::MatrixXd expect = Hxx_inv + S * Sy * S.transpose();
  EXPECT_LT((c.covariance - expect).norm(), 1e-8 * expect.norm());
  ASSERT_EQ(c.by_source.size(), 1u);
  EXPECT_LT((c.by_source[0] - S * Sy * S.transpose()).norm(), 1e-8 * expect.norm());
  EXPECT_TRUE(p.problem.IsParameterBlockConstant(p.y));  // left as it was
}

TEST(NormalEquationCovariance, RefusesANullSpace) {
  Problem p(true);
  CovarianceRequest req;
  req.blocks = {p.x};
  EXPECT_THROW(normalEquationCovariance(p.problem, req, "test"), SolveError);
}

}  // namespace
}  // namespace spancal
