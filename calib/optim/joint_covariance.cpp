#include "calib/optim/joint_covariance.hpp"

#include "calib/core/error.hpp"
#include "calib/core/intrinsic_names.hpp"
#include "calib/optim/covariance.hpp"

namespace spancal {

namespace {

Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

const char* kPoseComponents[6] = {"dtheta_x", "dtheta_y", "dtheta_z", "dt_x", "dt_y", "dt_z"};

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

std::vector<JointParameter> jointBlockRows(const std::string& b) {
  const auto ends = [&](const std::string& tail) {
    return b.size() > tail.size() && b.compare(b.size() - tail.size(), tail.size(), tail) == 0;
  };
  std::vector<JointParameter> out;
  if (ends("/T_base_cam"))
    for (int i = 0; i < 6; ++i) out.push_back({b, kPoseComponents[i], i < 3 ? "rad" : "mm"});
  if (ends("/intrinsics"))
    for (int i = 0; i < 10; ++i)
      out.push_back({b, kIntrinsicNames[static_cast<std::size_t>(i)], i < 5 ? "px" : "1"});
  if (b == kTargetScaleBlock) out.push_back({b, "scale", "1"});
  const std::string g = "rod/offset_g";
  if (b.rfind(g, 0) == 0 && b.size() > g.size() && b.size() <= g.size() + 3 &&
      b.find_first_not_of("0123456789", g.size()) == std::string::npos && b[g.size()] != '0')
    out.push_back({b, "offset_mm", "mm"});  // group 0 is the rod's origin, never refined
  return out;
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
    const std::string name = s.kind == JointBlockSpec::Kind::CameraPose ? poseBlockName(s.name)
                             : s.kind == JointBlockSpec::Kind::Intrinsics
                                 ? intrinsicsBlockName(s.name)
                             : s.kind == JointBlockSpec::Kind::Offset ? rodOffsetBlockName(s.group)
                                                                      : kTargetScaleBlock;
    const std::vector<JointParameter> r = jointBlockRows(name);
    if (static_cast<int>(r.size()) != n)
      throw SolveError("joint covariance: block " + name + " is not one of joint_covariance.hpp");
    out.parameters.insert(out.parameters.end(), r.begin(), r.end());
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

RelativePoseSigma relativePoseSigma(const ExtrinsicsSolution& sol, const JointCovariance& joint,
                                    const std::string& a, const std::string& b) {
  const CameraExtrinsics *ca = nullptr, *cb = nullptr;
  for (const auto& c : sol.cameras) {
    if (c.camera == a) ca = &c;
    if (c.camera == b) cb = &c;
  }
  for (const auto& [name, c] : {std::pair{a, ca}, {b, cb}}) {
    if (!c) throw InputError("relative pose: camera '" + name + "' is not in the solution");
    if (name != sol.base_camera && joint.find(poseBlockName(name)) < 0)
      throw InputError("relative pose: camera '" + name +
                       "' has no block in the joint covariance (solved with method L's pair-wise "
                       "scheme or without covariance): solve the session again with the joint "
                       "scheme");
  }
  using M6 = Eigen::Matrix<double, 6, 6>;
  // The base camera is held at the identity: its blocks are zero.
  auto cross = [&](const std::string& x, const std::string& y) -> M6 {
    if (x == sol.base_camera || y == sol.base_camera) return M6::Zero();
    return joint.block(poseBlockName(x), poseBlockName(y));
  };
  RelativePoseSigma out;
  out.T_a_b = ca->T_base_cam.inverse() * cb->T_base_cam;
  out.covariance =
      relativePoseCovariance(ca->T_base_cam, cb->T_base_cam, cross(a, a), cross(a, b), cross(b, b));
  out.sigma_rotation_arcsec =
      out.covariance.diagonal().head<3>().cwiseMax(0).cwiseSqrt() * kRadToArcsec;
  out.sigma_translation_mm = out.covariance.diagonal().tail<3>().cwiseMax(0).cwiseSqrt();
  out.sigma = cameraSigma(out.covariance);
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
