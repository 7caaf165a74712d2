#include "calib/optim/covariance.hpp"

#include <ceres/crs_matrix.h>
#include <ceres/manifold.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <map>

#include "calib/core/error.hpp"

namespace spancal {

namespace {

Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Adds w J^T J of a CRS Jacobian to H.
void addNormal(const ceres::CRSMatrix& J, double w, Eigen::MatrixXd& H) {
  for (int r = 0; r < J.num_rows; ++r) {
    const int b = J.rows[static_cast<size_t>(r)], e = J.rows[static_cast<size_t>(r) + 1];
    for (int i = b; i < e; ++i) {
      const double wi = w * J.values[static_cast<size_t>(i)];
      const int ci = J.cols[static_cast<size_t>(i)];
      for (int k = b; k < e; ++k)
        H(ci, J.cols[static_cast<size_t>(k)]) += wi * J.values[static_cast<size_t>(k)];
    }
  }
}

}  // namespace

CovarianceResult normalEquationCovariance(ceres::Problem& problem, const CovarianceRequest& req,
                                          const std::string& who) {
  // Estimated blocks and their columns (tangent space).
  std::vector<double*> all;
  problem.GetParameterBlocks(&all);
  ceres::Problem::EvaluateOptions eo;
  std::map<const double*, int> col;  // first tangent column of each estimated block
  int n = 0;
  for (double* b : all) {
    if (problem.IsParameterBlockConstant(b)) continue;
    eo.parameter_blocks.push_back(b);
    col[b] = n;
    n += problem.ParameterBlockTangentSize(b);
  }
  // Considered blocks: their columns after the estimated ones (made variable for the
  // evaluation only).
  int nc = 0;
  for (const auto& c : req.considered) {
    if (problem.GetManifold(c.block))
      throw SolveError(who + ": a considered parameter block must not have a manifold");
    problem.SetParameterBlockVariable(c.block);
    eo.parameter_blocks.push_back(c.block);
    nc += problem.ParameterBlockSize(c.block);
  }
  // Normal matrix over estimated + considered columns, per source.
  Eigen::MatrixXd Hall = Eigen::MatrixXd::Zero(n + nc, n + nc);
  std::vector<Eigen::MatrixXd> H_source;
  ceres::CRSMatrix J;
  if (req.sources.empty()) {
    problem.Evaluate(eo, nullptr, nullptr, nullptr, &J);
    addNormal(J, 1.0, Hall);
  } else {
    for (const auto& src : req.sources) {
      Eigen::MatrixXd Hk = Eigen::MatrixXd::Zero(n + nc, n + nc);
      if (!src.residual_blocks.empty()) {
        ceres::Problem::EvaluateOptions es = eo;
        es.residual_blocks = src.residual_blocks;
        problem.Evaluate(es, nullptr, nullptr, nullptr, &J);
        addNormal(J, src.weight, Hk);
      }
      Hall += Hk;
      H_source.push_back(Hk.topLeftCorner(n, n));
    }
  }
  for (const auto& c : req.considered) problem.SetParameterBlockConstant(c.block);
  const Eigen::MatrixXd H = Hall.topLeftCorner(n, n);
  const Eigen::MatrixXd H_ec = Hall.topRightCorner(n, nc);

  CovarianceResult out;
  int m = 0;
  for (const double* b : req.blocks) {
    out.offset.push_back(m);
    out.size.push_back(problem.ParameterBlockSize(b));
    m += out.size.back();
  }
  out.covariance = Eigen::MatrixXd::Zero(m, m);
  if (n == 0) return out;

  // Jacobi scaling to unit diagonal.
  const Eigen::VectorXd d = H.diagonal();
  for (int i = 0; i < n; ++i)
    if (!(d(i) > 0) || !std::isfinite(d(i)))
      throw SolveError(who +
                       ": the covariance cannot be computed, a parameter is not constrained by "
                       "any observation (zero column of the Jacobian)");
  const Eigen::VectorXd s = d.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd Hs = s.asDiagonal() * H * s.asDiagonal();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(Hs);
  const Eigen::VectorXd piv = ldlt.vectorD();
  if (ldlt.info() != Eigen::Success || !(piv.minCoeff() > 1e-12 * piv.cwiseAbs().maxCoeff()))
    throw SolveError(who +
                     ": the covariance cannot be computed, the data do not determine every "
                     "parameter (singular normal matrix after scaling: smallest pivot " +
                     std::to_string(piv.minCoeff() / piv.cwiseAbs().maxCoeff()) + ")");

  // Tangent columns of the requested blocks, and the tangent -> ambient map of each.
  std::vector<int> tcols;
  std::vector<RowMatrix> plus;  // ambient x tangent
  for (const double* b : req.blocks) {
    const int amb = problem.ParameterBlockSize(b);
    if (!col.count(b)) {
      plus.emplace_back(amb, 0);
      continue;
    }
    const int tan = problem.ParameterBlockTangentSize(b);
    RowMatrix P = RowMatrix::Identity(amb, tan);
    if (const ceres::Manifold* mf = problem.GetManifold(b)) mf->PlusJacobian(b, P.data());
    plus.push_back(P);
    for (int k = 0; k < tan; ++k) tcols.push_back(col[b] + k);
  }
  const int nt = static_cast<int>(tcols.size());
  Eigen::MatrixXd E = Eigen::MatrixXd::Zero(n, nt);
  for (int k = 0; k < nt; ++k)
    E(tcols[static_cast<size_t>(k)], k) = s(tcols[static_cast<size_t>(k)]);
  // X = H^-1 E' (columns of the requested parameters), C_tan = E'^T H^-1 E'.
  const Eigen::MatrixXd X = s.asDiagonal() * ldlt.solve(E);
  Eigen::MatrixXd Ct(nt, nt);
  for (int k = 0; k < nt; ++k) Ct.row(k) = X.row(tcols[static_cast<size_t>(k)]);

  // Map tangent -> ambient, block-stacked.
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(m, nt);
  for (size_t i = 0, t = 0; i < req.blocks.size(); ++i) {
    const auto cols = plus[i].cols();
    if (cols) P.block(out.offset[i], static_cast<Eigen::Index>(t), out.size[i], cols) = plus[i];
    t += static_cast<size_t>(cols);
  }
  out.covariance = P * Ct * P.transpose();
  for (const auto& Hk : H_source) {
    // Share of source k: X^T H_k X (X = H^-1 restricted to the requested columns).
    out.by_source.push_back(P * (X.transpose() * Hk * X) * P.transpose());
  }
  for (size_t k = 0, c0 = 0; k < req.considered.size(); ++k) {
    const auto& c = req.considered[k];
    const int sz = problem.ParameterBlockSize(c.block);
    if (c.covariance.rows() != sz || c.covariance.cols() != sz)
      throw SolveError(who + ": considered block covariance of the wrong size");
    // Rows of S = H_ee^-1 H_ec for the requested parameters: X^T H_ec (H_ee^-1 symmetric).
    const Eigen::MatrixXd S = X.transpose() * H_ec.middleCols(static_cast<Eigen::Index>(c0), sz);
    const Eigen::MatrixXd add = P * (S * c.covariance * S.transpose()) * P.transpose();
    out.covariance += add;
    out.by_source.push_back(add);
    c0 += static_cast<size_t>(sz);
  }
  return out;
}

Eigen::MatrixXd conditionalCovariance(const Eigen::MatrixXd& C_aa, const Eigen::MatrixXd& C_ab,
                                      const Eigen::MatrixXd& C_bb) {
  const Eigen::Index nb = C_bb.rows();
  Eigen::VectorXd s = Eigen::VectorXd::Zero(nb);
  for (Eigen::Index i = 0; i < nb; ++i)
    if (C_bb(i, i) > 0 && std::isfinite(C_bb(i, i))) s(i) = 1 / std::sqrt(C_bb(i, i));
  if (nb == 0 || s.isZero(0)) return C_aa;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(s.asDiagonal() * C_bb * s.asDiagonal());
  const Eigen::VectorXd& l = es.eigenvalues();
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(nb);
  for (Eigen::Index i = 0; i < nb; ++i)
    if (l(i) > 1e-12 * l.maxCoeff()) inv(i) = 1 / l(i);
  const Eigen::MatrixXd B = C_ab * s.asDiagonal() * es.eigenvectors();
  const Eigen::MatrixXd out = C_aa - B * inv.asDiagonal() * B.transpose();
  return 0.5 * (out + out.transpose());
}

Eigen::Matrix3d so3LeftJacobian(const Eigen::Vector3d& r) {
  const double th = r.norm();
  const Eigen::Matrix3d K = hat(r);
  if (th < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * K + K * K / 6.0;
  const double th2 = th * th;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(th)) / th2 * K +
         (th - std::sin(th)) / (th2 * th) * K * K;
}

Matrix6d pose6CovarianceToPerturbation(const Pose6& pose, const Matrix6d& cov_pose6) {
  Matrix6d J = Matrix6d::Identity();
  J.topLeftCorner<3, 3>() = so3LeftJacobian(Eigen::Vector3d(pose[0], pose[1], pose[2]));
  return J * cov_pose6 * J.transpose();
}

std::vector<Matrix6d> poseCovariances(ceres::Problem& problem, const std::vector<double*>& blocks,
                                      const std::string& who) {
  CovarianceRequest req;
  for (double* b : blocks) req.blocks.push_back(b);
  const CovarianceResult c = normalEquationCovariance(problem, req, who);
  std::vector<Matrix6d> out;
  for (size_t i = 0; i < blocks.size(); ++i) {
    Pose6 p;
    for (size_t k = 0; k < 6; ++k) p[k] = blocks[i][k];
    out.push_back(pose6CovarianceToPerturbation(p, c.block(i, i)));
  }
  return out;
}

Eigen::Vector3d sigmaRotationArcsec(const Matrix6d& cov) {
  return cov.diagonal().head<3>().cwiseMax(0).cwiseSqrt() * kRadToArcsec;
}

Eigen::Vector3d sigmaTranslationMm(const Matrix6d& cov) {
  return cov.diagonal().tail<3>().cwiseMax(0).cwiseSqrt();
}

}  // namespace spancal
