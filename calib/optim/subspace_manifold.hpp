#pragma once
// A parameter block moved only within a linear subspace: x + V δ, V (n × r) with orthonormal
// columns. Which directions of a block are estimated is then the problem's configuration, as
// SubsetManifold does for coordinates: the rig check of method L (calib/check/line_check.hpp)
// steps a camera's change only along the directions its placements determine, the others
// (a rotation about a bar seen once) held where they are.
#include <ceres/manifold.h>

#include <Eigen/Core>

namespace spancal {

class SubspaceManifold final : public ceres::Manifold {
 public:
  // `basis`: n × r, orthonormal columns, 1 ≤ r ≤ n.
  explicit SubspaceManifold(const Eigen::MatrixXd& basis) : V_(basis) {}

  int AmbientSize() const override { return static_cast<int>(V_.rows()); }
  int TangentSize() const override { return static_cast<int>(V_.cols()); }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    Eigen::Map<Eigen::VectorXd>(x_plus_delta, V_.rows()) =
        Eigen::Map<const Eigen::VectorXd>(x, V_.rows()) +
        V_ * Eigen::Map<const Eigen::VectorXd>(delta, V_.cols());
    return true;
  }
  bool PlusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<RowMajor>(jacobian, V_.rows(), V_.cols()) = V_;
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    Eigen::Map<Eigen::VectorXd>(y_minus_x, V_.cols()) =
        V_.transpose() * (Eigen::Map<const Eigen::VectorXd>(y, V_.rows()) -
                          Eigen::Map<const Eigen::VectorXd>(x, V_.rows()));
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<RowMajor>(jacobian, V_.cols(), V_.rows()) = V_.transpose();
    return true;
  }

 private:
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::MatrixXd V_;
};

}  // namespace spancal
