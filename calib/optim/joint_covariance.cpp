#include "calib/optim/joint_covariance.hpp"

#include "calib/core/error.hpp"
#include "calib/optim/covariance.hpp"

namespace spancal {

namespace {

Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

const char* kPoseComponents[6] = {"dtheta_x", "dtheta_y", "dtheta_z", "dt_x", "dt_y", "dt_z"};
const char* kIntrinsicComponents[10] = {"fx", "fy", "cx", "cy", "skew",
                                        "k1", "k2", "p1", "p2", "k3"};

}  // namespace

int JointCovariance::find(const std::string& b) const {
  for (size_t i = 0; i < parameters.size(); ++i)
    if (parameters[i].block == b) return static_cast<int>(i);
  return -1;
}

int JointCovariance::blockSize(const std::string& b) const {
  int n = 0;
  for (const auto& p : parameters) n += p.block == b;
  return n;
}

Eigen::MatrixXd JointCovariance::block(const std::string& a, const std::string& b) const {
  const int ia = find(a), ib = find(b);
  if (ia < 0 || ib < 0)
    return Eigen::MatrixXd(ia < 0 ? 0 : blockSize(a), ib < 0 ? 0 : blockSize(b));
  return matrix.block(ia, ib, blockSize(a), blockSize(b));
}

std::string poseBlockName(const std::string& camera) { return camera + "/T_base_cam"; }
std::string intrinsicsBlockName(const std::string& camera) { return camera + "/intrinsics"; }
std::string rodOffsetBlockName(int group) { return "rod/offset_g" + std::to_string(group); }

JointCovariance jointCovarianceOf(const CovarianceResult& cr,
                                  const std::vector<JointBlockSpec>& specs, double scale) {
  JointCovariance out;
  // Rows of each spec in cr.covariance, and the Jacobian into the record's parametrisation.
  std::vector<int> rows;
  for (const auto& s : specs) {
    const size_t r0 = static_cast<size_t>(s.first_request);
    const int n = s.kind == JointBlockSpec::Kind::Intrinsics   ? 10
                  : s.kind == JointBlockSpec::Kind::CameraPose ? 6
                                                               : 1;
    const int parts = s.kind == JointBlockSpec::Kind::Intrinsics ? 2 : 1;
    int have = 0;
    for (int k = 0; k < parts; ++k) {
      if (r0 + static_cast<size_t>(k) >= cr.offset.size())
        throw SolveError("joint covariance: block " + s.name + " was not requested");
      for (int i = 0; i < cr.size[r0 + static_cast<size_t>(k)]; ++i)
        rows.push_back(cr.offset[r0 + static_cast<size_t>(k)] + i);
      have += cr.size[r0 + static_cast<size_t>(k)];
    }
    if (have != n) throw SolveError("joint covariance: block " + s.name + " has the wrong size");
    for (int i = 0; i < n; ++i) {
      switch (s.kind) {
        case JointBlockSpec::Kind::CameraPose:
          out.parameters.push_back(
              {poseBlockName(s.name), kPoseComponents[i], i < 3 ? "rad" : "mm"});
          break;
        case JointBlockSpec::Kind::Intrinsics:
          out.parameters.push_back(
              {intrinsicsBlockName(s.name), kIntrinsicComponents[i], i < 5 ? "px" : "1"});
          break;
        case JointBlockSpec::Kind::Offset:
          out.parameters.push_back({rodOffsetBlockName(s.group), "offset_mm", "mm"});
          break;
        case JointBlockSpec::Kind::Scale:
          out.parameters.push_back({kTargetScaleBlock, "scale", "1"});
          break;
      }
    }
  }
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd C(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index k = 0; k < n; ++k)
      C(i, k) = cr.covariance(rows[static_cast<size_t>(i)], rows[static_cast<size_t>(k)]);
  // Angle-axis -> perturbation (covariance.hpp): diag(J_l(r), I) on each pose block.
  Eigen::MatrixXd J = Eigen::MatrixXd::Identity(n, n);
  Eigen::Index r = 0;
  for (const auto& s : specs) {
    if (s.kind == JointBlockSpec::Kind::CameraPose)
      J.block<3, 3>(r, r) = so3LeftJacobian(Eigen::Vector3d(s.pose6[0], s.pose6[1], s.pose6[2]));
    r += s.kind == JointBlockSpec::Kind::Intrinsics   ? 10
         : s.kind == JointBlockSpec::Kind::CameraPose ? 6
                                                      : 1;
  }
  const Eigen::MatrixXd M = scale * (J * C * J.transpose());
  out.matrix = 0.5 * (M + M.transpose());
  return out;
}

Eigen::Matrix<double, 6, 6> relativePoseCovariance(const Pose& T_base_a, const Pose& T_base_b,
                                                   const Eigen::Matrix<double, 6, 6>& C_aa,
                                                   const Eigen::Matrix<double, 6, 6>& C_ab,
                                                   const Eigen::Matrix<double, 6, 6>& C_bb) {
  // T_a_b = T_base_a⁻¹ T_base_b. With R_a = exp([a]×) R̂_a, t_a = t̂_a + δt_a (and b's):
  // δθ_ab = R̂_aᵀ (b − a), δt_ab = R̂_aᵀ (δt_b − δt_a) + R̂_aᵀ [t̂_b − t̂_a]× a (first order).
  const Eigen::Matrix3d Rt = T_base_a.rotation().transpose();
  const Eigen::Vector3d d = T_base_b.translation() - T_base_a.translation();
  Eigen::Matrix<double, 6, 6> Ja = Eigen::Matrix<double, 6, 6>::Zero(), Jb = Ja;
  Ja.topLeftCorner<3, 3>() = -Rt;
  Ja.bottomLeftCorner<3, 3>() = Rt * hat(d);
  Ja.bottomRightCorner<3, 3>() = -Rt;
  Jb.topLeftCorner<3, 3>() = Rt;
  Jb.bottomRightCorner<3, 3>() = Rt;
  const Eigen::Matrix<double, 6, 6> C = Ja * C_aa * Ja.transpose() + Ja * C_ab * Jb.transpose() +
                                        Jb * C_ab.transpose() * Ja.transpose() +
                                        Jb * C_bb * Jb.transpose();
  return 0.5 * (C + C.transpose());
}

}  // namespace spancal
