#include "calib/check/check_common.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "calib/check/chi_square.hpp"
#include "calib/core/residual_scale.hpp"
#include "calib/optim/camera_chain.hpp"

namespace spancal::check_detail {

std::string fmt(const char* f, double a, double b, double c) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

Eigen::Matrix<double, 6, 1> changeOf(const Pose& committed, const Pose& now) {
  const Eigen::AngleAxisd aa(now.rotation() * committed.rotation().transpose());
  Eigen::Matrix<double, 6, 1> d;
  d << aa.axis() * aa.angle(), now.translation() - committed.translation();
  return d;
}

Pose changedPose(const Pose& T, const Eigen::Matrix<double, 6, 1>& d) {
  Pose out = T;
  const Eigen::Vector3d w = d.head<3>();
  if (w.norm() > 0)
    out.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * T.linear();
  out.translation() = T.translation() + d.tail<3>();
  return out;
}

std::set<std::string> linkedToBase(const std::vector<TargetView>& views, const std::string& base) {
  std::vector<std::string> names;
  std::map<std::string, std::set<int>> seen;
  for (const auto& v : views) seen[v.camera].insert(v.placement);
  if (!seen.count(base)) return {};
  std::vector<std::set<int>> placements;
  int b = 0;
  for (const auto& [name, p] : seen) {
    if (name == base) b = static_cast<int>(names.size());
    names.push_back(name);
    placements.push_back(p);
  }
  std::set<std::string> reached;
  for (const CameraLink& l : chainCameras(placements, b))
    reached.insert(names[static_cast<size_t>(l.camera)]);
  return reached;
}

Eigen::VectorXd rowLeverage(const Eigen::MatrixXd& J) {
  Eigen::VectorXd d = J.colwise().norm().transpose();
  for (Eigen::Index i = 0; i < d.size(); ++i) d(i) = d(i) > 0 ? 1 / d(i) : 0;
  const Eigen::MatrixXd Js = J * d.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Js.transpose() * Js);
  const Eigen::VectorXd& l = es.eigenvalues();
  const double lmax = l.size() ? l.maxCoeff() : 0;
  Eigen::VectorXd h = Eigen::VectorXd::Zero(J.rows());
  for (Eigen::Index k = 0; k < l.size(); ++k)
    if (lmax > 0 && l(k) > 1e-6 * lmax)  // row i's share of direction k: (js_i·v_k)² / λ_k
      h += (Js * es.eigenvectors().col(k)).array().square().matrix() / l(k);
  return h;
}

double sigmaAlong(const Eigen::Matrix3d& cov, const Eigen::Vector3d& v) {
  const double n = v.norm();
  if (n == 0) return std::sqrt(cov.trace() / 3);
  const Eigen::Vector3d u = v / n;
  return std::sqrt(u.dot(cov * u));
}

void sizeChange(CameraCheck& cc) {
  cc.rotation_arcsec = cc.change.head<3>().norm() * kRadToArcsec;
  cc.translation_mm = cc.change.tail<3>().norm();
  cc.sigma_rotation_arcsec =
      sigmaAlong(cc.change_covariance.topLeftCorner<3, 3>(), cc.change.head<3>()) * kRadToArcsec;
  cc.sigma_translation_mm =
      sigmaAlong(cc.change_covariance.bottomRightCorner<3, 3>(), cc.change.tail<3>());
}

bool fitTest(CameraCheck& cc, const std::map<std::string, FitReference>& reference,
             const std::string& camera, double alpha) {
  const auto r = reference.find(camera);
  if (r == reference.end() || cc.fit_dof <= 0) {
    cc.fit_reference = "not tested: the committed file carries no residual scale";
    return false;
  }
  cc.fit_tested = true;
  cc.fit_reference_sigma_px = r->second.sigma_px;
  cc.fit_reference_dof = r->second.dof;
  cc.fit_reference = r->second.source;
  cc.fit_ratio = std::pow(cc.fit_sigma_px / r->second.sigma_px, 2);
  cc.fit_limit = fisherQuantile(1 - alpha, cc.fit_dof, r->second.dof);
  return cc.fit_ratio > cc.fit_limit;
}

std::map<std::string, FitReference> fitReferences(const ExtrinsicsSolution& committed) {
  std::map<std::string, FitReference> out;
  ExtrinsicsSolution rebuilt = committed;
  setCameraResidualScales(rebuilt);
  for (size_t k = 0; k < committed.cameras.size(); ++k) {
    const auto& c = committed.cameras[k];
    const auto& r = rebuilt.cameras[k];
    if (c.residual_dof > 0 && c.residual_sigma_px > 0)
      out[c.camera] = {c.residual_sigma_px, c.residual_dof, "committed per-camera residual scale"};
    else if (r.residual_dof > 0 && r.residual_sigma_px > 0)
      out[c.camera] = {r.residual_sigma_px, r.residual_dof,
                       "per-camera residual scale rebuilt from the committed per-view residuals "
                       "(file older than the residual_sigma_px field)"};
    else if (committed.sigma0_px > 0 && committed.dof > 0)
      out[c.camera] = {committed.sigma0_px, static_cast<double>(committed.dof),
                       "pooled σ0 of the committed calibration (the file has no per-camera or "
                       "per-view residuals)"};
  }
  return out;
}

void judgeCamera(CameraCheck& cc, bool misfit) {
  const std::string& name = cc.camera;
  std::string change =
      fmt("%.3f mm / %.1f″ (%.1fσ)", cc.translation_mm, cc.rotation_arcsec, cc.mahalanobis);
  if (cc.change_determined && cc.change_dof < 6)  // some directions weak: say how weak
    change += fmt(" in the %.0f of 6 directions the check determines, 1σ %.3f mm / %.1f″",
                  cc.change_dof, cc.sigma_translation_mm, cc.sigma_rotation_arcsec);
  if (!cc.reference && cc.change_determined && cc.mahalanobis > cc.mahalanobis_limit) {
    cc.verdict = CheckVerdict::Moved;
    cc.message = name + " moved " + change + ": recalibrate";
  } else if (misfit) {
    cc.verdict = CheckVerdict::DoesNotFit;
    cc.reason = fmt("its residual scale %.4f px is %.2f× the calibration's (limit %.2f×)",
                    cc.fit_sigma_px, std::sqrt(cc.fit_ratio), std::sqrt(cc.fit_limit));
    cc.message = name + " does not fit: " + cc.reason +
                 "; check focus and lens, then recalibrate intrinsics and extrinsics";
  } else if (!cc.reference && !cc.change_determined) {
    cc.verdict = CheckVerdict::CannotTell;
    if (cc.reason.empty()) cc.reason = "the check's placements do not determine its pose";
    cc.message = name + ": cannot tell (" + cc.reason + ")";
  } else {
    cc.verdict = CheckVerdict::Holds;
    cc.message =
        cc.reference ? name + " is the reference (base camera)" : name + " holds: " + change;
  }
}

void concludeCheck(RigCheck& out) {
  for (auto& cc : out.cameras)
    if (cc.message.empty()) {
      if (cc.reason.empty()) cc.reason = "not in the check session";
      cc.message = cc.camera + ": cannot tell (" + cc.reason + ")";
    }
  std::string flagged;
  int untold = 0;
  bool any_moved = false, any_misfit = false;
  double worst_sigma = 0;
  for (const auto& cc : out.cameras) {
    if (cc.verdict == CheckVerdict::Moved || cc.verdict == CheckVerdict::DoesNotFit)
      flagged += (flagged.empty() ? "" : "; ") + cc.message;
    any_moved = any_moved || cc.verdict == CheckVerdict::Moved;
    any_misfit = any_misfit || cc.verdict == CheckVerdict::DoesNotFit;
    untold += cc.verdict == CheckVerdict::CannotTell;
    if (cc.change_determined) worst_sigma = std::max(worst_sigma, cc.mahalanobis);
  }
  if (any_moved || any_misfit) {
    out.verdict = any_moved ? CheckVerdict::Moved : CheckVerdict::DoesNotFit;
    out.summary = flagged;
  } else if (untold > 0) {
    out.verdict = CheckVerdict::CannotTell;
    out.summary = fmt("checked cameras within %.1fσ; ", worst_sigma) + std::to_string(untold) +
                  " camera(s) could not be checked";
  } else {
    out.verdict = CheckVerdict::Holds;
    out.summary = fmt("all cameras within %.1fσ: calibration holds", worst_sigma);
  }
}

}  // namespace spancal::check_detail
