#pragma once
// Gaussian priors as cost functors (Ceres autodiff, Create() as the reprojection costs):
// whitened residuals, so a prior of 1σ adds 1 to the cost's sum of squares.
//   ScalarPrior   — (x − x0) / σ on a one-value block (a display roll, a rod offset, the
//                   plate scale);
//   IntrinsicsPrior — L (x − x0) on a camera's two intrinsics blocks with L^T L = Σ^-1 (the
//                   covariance of their own calibration). Components with σ = 0 must be held
//                   by the problem (SubsetManifold); their rows of L are zero.
#include <ceres/autodiff_cost_function.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>

namespace spancal {

struct ScalarPrior {
  double x0 = 0, sigma = 1;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = (x[0] - T(x0)) / T(sigma);
    return true;
  }
  static ceres::CostFunction* Create(double x0, double sigma) {
    return new ceres::AutoDiffCostFunction<ScalarPrior, 1, 1>(new ScalarPrior{x0, sigma});
  }
};

// Square-root information L (L^T L = Σ^-1 on the components with σ > 0, zero rows and columns
// elsewhere) of an N×N covariance.
template <int N>
Eigen::Matrix<double, N, N, Eigen::RowMajor> sqrtInformation(
    const Eigen::Matrix<double, N, N>& cov) {
  std::array<int, N> free{};
  int m = 0;
  for (int i = 0; i < N; ++i)
    if (cov(i, i) > 0) free[static_cast<size_t>(m++)] = i;
  Eigen::MatrixXd sub(m, m);
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      sub(a, b) = cov(free[static_cast<size_t>(a)], free[static_cast<size_t>(b)]);
  const Eigen::MatrixXd U = Eigen::MatrixXd(sub.inverse()).llt().matrixU();
  Eigen::Matrix<double, N, N, Eigen::RowMajor> L =
      Eigen::Matrix<double, N, N, Eigen::RowMajor>::Zero();
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      L(free[static_cast<size_t>(a)], free[static_cast<size_t>(b)]) = U(a, b);
  return L;
}

// Prior on a camera's intrinsics, blocks lin = fx fy cx cy skew and dist = k1 k2 p1 p2 k3
// (reprojection_costs.hpp), with the full 10×10 covariance of their calibration.
struct IntrinsicsPrior {
  std::array<double, 10> x0{};
  Eigen::Matrix<double, 10, 10, Eigen::RowMajor> L;

  template <typename T>
  bool operator()(const T* lin, const T* dist, T* r) const {
    T d[10];
    for (int i = 0; i < 5; ++i) {
      d[i] = lin[i] - T(x0[static_cast<size_t>(i)]);
      d[5 + i] = dist[i] - T(x0[static_cast<size_t>(5 + i)]);
    }
    for (int i = 0; i < 10; ++i) {
      r[i] = T(0);
      for (int j = 0; j < 10; ++j) r[i] += L(i, j) * d[j];
    }
    return true;
  }
  static ceres::CostFunction* Create(const std::array<double, 10>& x0,
                                     const Eigen::Matrix<double, 10, 10>& cov) {
    return new ceres::AutoDiffCostFunction<IntrinsicsPrior, 10, 5, 5>(
        new IntrinsicsPrior{x0, sqrtInformation<10>(cov)});
  }
};

}  // namespace spancal
