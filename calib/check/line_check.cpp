#include "calib/check/line_check.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "calib/check/check_common.hpp"
#include "calib/check/check_inputs.hpp"
#include "calib/check/chi_square.hpp"
#include "calib/check/line_check_fit.hpp"
#include "calib/core/error.hpp"
#include "calib/line/line_bundle.hpp"
#include "calib/line/line_linear.hpp"

namespace spancal {
namespace {

using namespace check_detail;

// What the check session offers the fits.
struct CheckViews {
  std::map<std::string, size_t> committed_index;
  std::map<std::string, const CameraIntrinsics*> intrinsics;  // every camera of the session
  std::map<std::string, int> points, views;                   // every camera seen
  std::map<std::string, std::string> unusable;                // camera -> why it is not judged
  std::vector<TargetView> fit;  // usable views of placements two or more usable cameras saw
  std::set<std::string> used;   // the cameras of `fit`
  std::set<int> placements;     // the placements of `fit`
};

// The cameras and views named exist and are finite; InputError otherwise.
void readSession(const LineSolveInput& check, const ExtrinsicsSolution& committed,
                 const BarTarget& target, CheckViews& s) {
  for (size_t k = 0; k < committed.cameras.size(); ++k)
    s.committed_index[committed.cameras[k].camera] = k;
  if (!s.committed_index.count(committed.base_camera))
    throw InputError("rig check: the committed calibration lacks its base camera " +
                     committed.base_camera);
  for (const auto& c : check.cameras) {
    if (!s.committed_index.count(c.name))
      throw InputError("rig check: camera " + c.name + " is not in the committed calibration");
    s.intrinsics[c.name] = &c.intrinsics;
  }
  for (const auto& v : check.views) {
    if (!s.intrinsics.count(v.camera))
      throw InputError("rig check: a view of placement " + std::to_string(v.placement) +
                       " names camera " + v.camera + ", not in the check session");
    for (const auto& p : v.circles)
      if (p.id < 0 || p.id >= target.size() || !std::isfinite(p.centre_px.x()) ||
          !std::isfinite(p.centre_px.y()))
        throw InputError("rig check: camera " + v.camera + ", placement " +
                         std::to_string(v.placement) + ": point id " + std::to_string(p.id) +
                         " is off the bar or not finite");
    s.points[v.camera] += static_cast<int>(v.circles.size());
    s.views[v.camera] += 1;
  }
}

// Usable: views with >= 3 points of cameras with >= min_bar_points, in placements that two or
// more such cameras saw, of cameras linked to the base camera through such placements (others
// would leave the fit a free motion of theirs and their bars: nothing to compare them with).
void selectViews(const LineSolveInput& check, const std::string& base, const RigCheckOptions& opt,
                 CheckViews& s) {
  for (const auto& c : check.cameras)
    if (!s.points.count(c.name) || s.points[c.name] == 0)
      s.unusable[c.name] = "not seen in the check session";
    else if (s.points[c.name] < opt.min_bar_points)
      s.unusable[c.name] = "too few bar points seen (" + std::to_string(s.points[c.name]) + " < " +
                           std::to_string(opt.min_bar_points) + ")";
  std::map<int, std::set<std::string>> seen;
  for (const auto& v : check.views)
    if (!s.unusable.count(v.camera) && v.circles.size() >= 3) seen[v.placement].insert(v.camera);
  std::vector<TargetView> shared;
  std::set<std::string> sharing;
  for (const auto& v : check.views)
    if (!s.unusable.count(v.camera) && v.circles.size() >= 3 && seen[v.placement].size() >= 2)
      shared.push_back(v), sharing.insert(v.camera);
  for (const auto& c : check.cameras)
    if (!s.unusable.count(c.name) && !sharing.count(c.name))
      s.unusable[c.name] = "no placement it saw was seen by another camera too";
  if (sharing.size() >= 2 && !s.intrinsics.count(base))
    throw InputError("rig check: the check session lacks the base camera " + base);
  const std::set<std::string> linked = linkedToBase(shared, base);
  for (const auto& name : sharing)
    if (!linked.count(name))
      s.unusable[name] = linked.empty() ? "the base camera " + base + " did not see the bar"
                                        : "no placement links it to the base camera " + base;
  for (const auto& v : shared)
    if (linked.count(v.camera)) {
      s.fit.push_back(v);
      s.used.insert(v.camera);
      s.placements.insert(v.placement);
    }
}

// The report's cameras, in committed order, before any fit.
RigCheck outline(const ExtrinsicsSolution& committed, const CheckViews& s) {
  RigCheck out;
  out.cameras.resize(committed.cameras.size());
  out.placements = static_cast<int>(s.placements.size());
  for (size_t k = 0; k < committed.cameras.size(); ++k) {
    auto& cc = out.cameras[k];
    cc.camera = committed.cameras[k].camera;
    cc.reference = cc.camera == committed.base_camera;
    const auto p = s.points.find(cc.camera);
    cc.points = p == s.points.end() ? 0 : p->second;
    const auto v = s.views.find(cc.camera);
    cc.views = v == s.views.end() ? 0 : v->second;
    if (const auto u = s.unusable.find(cc.camera); u != s.unusable.end()) cc.reason = u->second;
  }
  return out;
}

void cannotTellAny(RigCheck& out) {
  out.verdict = CheckVerdict::CannotTell;
  out.summary = "cannot tell: the bar was seen by too few cameras at once";
  for (auto& cc : out.cameras) {
    if (cc.reason.empty()) cc.reason = "nothing to compare it with";
    cc.message = cc.camera + ": cannot tell (" + cc.reason + ")";
  }
}

// The free fit's cameras: the committed poses, and each non-base camera's change whitened by,
// and tested against, the committed covariance given the intrinsics the check holds
// (check_inputs.hpp). Throws InputError for a camera without a positive-definite one.
std::map<std::string, FreeFitCamera> fitCameras(const ExtrinsicsSolution& committed,
                                                const CheckViews& s,
                                                std::map<std::string, Mat6>& committed_cov,
                                                std::vector<std::string>& marginal_only) {
  std::map<std::string, FreeFitCamera> cams;
  for (const auto& name : s.used) {
    const CameraExtrinsics& e = committed.cameras[s.committed_index.at(name)];
    FreeFitCamera& c = cams[name];
    c.intrinsics = s.intrinsics.at(name);
    c.committed = e.T_base_cam;
    if (name == committed.base_camera) continue;
    const Mat6& C = committed_cov[name] = committedChangeCovariance(e, marginal_only);
    const Eigen::LLT<Mat6> llt(C);
    if (e.covariance.isZero(0) || C.isZero(0) || llt.info() != Eigen::Success)
      throw InputError(
          "rig check: the committed calibration carries no positive-definite "
          "covariance for camera " +
          name + "; it cannot be checked against its 1σ");
    c.free = true;
    c.L = llt.matrixL();
  }
  return cams;
}

// Fixed fit: each bar triangulated from the committed poses, then adjusted with them held
// (projected-centre model first, then the area centroids with the display facing the cameras
// that saw it, as solveLine does).
LineBundleResult fixedFit(const BarTarget& target, const CheckViews& s, const std::string& base,
                          const std::map<std::string, FreeFitCamera>& cams) {
  std::map<std::string, Pose> T_committed;
  std::vector<NamedCamera> named;
  for (const auto& [name, c] : cams) {
    T_committed[name] = c.committed;
    named.push_back({name, *c.intrinsics});
  }
  std::vector<BarPlacement> init;
  for (const int pl : s.placements) {
    std::vector<CompletedView> vs;
    for (const auto& v : s.fit)
      if (v.placement == pl)
        vs.push_back(
            completeView(target, *cams.at(v.camera).intrinsics, v, CompletionMethod::AllPointFit));
    init.push_back(placementFromViews(target, vs, T_committed));
  }
  std::map<std::string, Pose> T_nonbase = T_committed;
  T_nonbase.erase(base);
  LineBundleOptions bo;
  bo.fix_cameras = true;
  bo.covariance = false;
  bo.disc_centroid_model = false;
  LineBundleResult fixed = adjustLine(target, named, base, s.fit, T_nonbase, init, bo);
  for (auto& p : fixed.placements) {
    const Eigen::Vector3d mid = p.point(0.5 * target.length());
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (const auto& v : s.fit)
      if (v.placement == p.placement)
        n += (T_committed.at(v.camera).translation() - mid).normalized();
    p.setPlaneNormal(n);
  }
  bo.disc_centroid_model = true;
  return adjustLine(target, named, base, s.fit, T_nonbase, fixed.placements, bo);
}

// The change test of one camera from its information A_c and change z_c at the free fit's
// minimum (line_check.hpp): d² over the determined directions, the change reported and its
// covariance, the weight that reproduces d².
void judgeChange(CameraCheck& cc, const Spectrum& s, const Vec6& z, const Mat6& Lc,
                 const Mat6& committed_cov, double alpha) {
  const int rank = static_cast<int>(s.values.size());
  const Eigen::VectorXd u = s.vectors.transpose() * z;
  double d2 = 0;
  for (Eigen::Index i = 0; i < u.size(); ++i) d2 += s.values(i) / (1 + s.values(i)) * u(i) * u(i);
  // The change is known only modulo the directions the check does not determine (e.g. a
  // rotation about the bar's line). Reported: the representative with the least norm in
  // (rad, mm) — the Euclidean projection off those directions — not the whitened fit's own
  // (least in committed σ, which can carry 100″ about the bar for a 20″ move); its covariance
  // projected alike. d² does not depend on it (W is zero along them).
  Mat6 P = Mat6::Identity();
  if (rank < 6) {  // I − V Vᵀ projects on the undetermined z; L_c maps them to (rad, mm)
    const Eigen::SelfAdjointEigenSolver<Mat6> es(Mat6::Identity() -
                                                 s.vectors * s.vectors.transpose());
    const Eigen::MatrixXd N = Lc * es.eigenvectors().rightCols(6 - rank);
    const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(N).householderQ() *
                              Eigen::MatrixXd::Identity(6, 6 - rank);
    P -= Q * Q.transpose();
  }
  cc.change_determined = true;
  cc.change_dof = rank;
  cc.change = P * (Lc * (s.vectors * u));
  const Mat6 check_cov =
      Lc * (s.vectors * s.values.cwiseInverse().asDiagonal() * s.vectors.transpose()) *
      Lc.transpose();
  cc.change_covariance = P * (committed_cov + check_cov) * P.transpose();
  sizeChange(cc);
  const Mat6 Linv = Lc.inverse();
  cc.change_weight = Linv.transpose() * s.vectors *
                     s.values.cwiseQuotient((1 + s.values.array()).matrix()).asDiagonal() *
                     s.vectors.transpose() * Linv;
  cc.mahalanobis = std::sqrt(d2);
  cc.mahalanobis_limit = std::sqrt(chiSquareQuantile(1 - alpha, rank));
}

// Per camera of the fits: the residuals' scales, the fit test and the change test.
void judgeCameras(const CheckViews& s, const ExtrinsicsSolution& committed,
                  const LineBundleResult& fixed, const FreeFitResult& free,
                  const std::map<std::string, FreeFitCamera>& cams,
                  const std::map<std::string, Mat6>& committed_cov, double false_alarm_rate,
                  RigCheck& out) {
  const std::map<std::string, FitReference> reference = fitReferences(committed);
  std::map<std::string, double> fixed_ssr, npts, det_ss, det_n;
  for (const auto& vr : fixed.views) fixed_ssr[vr.camera] += vr.rms_px * vr.rms_px * vr.points;
  for (const auto& v : s.fit) {
    npts[v.camera] += static_cast<double>(v.circles.size());
    for (const auto& p : v.circles)
      if (p.sigma_px > 0) det_ss[v.camera] += p.sigma_px * p.sigma_px, det_n[v.camera] += 1;
  }
  std::map<std::string, Spectrum> change;
  for (const auto& [name, A] : free.information) change[name] = determinedDirections(A);
  out.tests = 0;
  for (const auto& [name, sp] : change) out.tests += sp.values.size() > 0 ? 1 : 0;
  for (const auto& name : s.used) out.tests += reference.count(name) ? 1 : 0;
  const double alpha = false_alarm_rate / std::max(out.tests, 1);

  for (const auto& name : s.used) {
    auto& cc = out.cameras[s.committed_index.at(name)];
    const double ssr = free.ssr_px2.at(name);
    cc.fixed_rms_px = std::sqrt(fixed_ssr[name] / npts[name]);
    cc.free_rms_px = std::sqrt(ssr / npts[name]);
    cc.detector_sigma_px = det_n[name] > 0 ? std::sqrt(det_ss[name] / det_n[name]) : 0;
    // Its dof: its residuals less their leverage in the free fit (the cameras' and the bars'
    // parameters are not shared in proportion to the points: check_common.hpp).
    cc.fit_dof = 2 * npts[name] - free.leverage.at(name);
    cc.fit_sigma_px = cc.fit_dof > 0 ? std::sqrt(ssr / cc.fit_dof) : 0;
    const bool misfit = fitTest(cc, reference, name, alpha);
    const auto ch = change.find(name);
    if (ch != change.end() && ch->second.values.size() > 0)
      judgeChange(cc, ch->second, free.z.at(name), cams.at(name).L, committed_cov.at(name), alpha);
    else if (name != committed.base_camera)
      cc.reason = "the check's placements do not determine its pose";
    judgeCamera(cc, misfit);
  }
}

}  // namespace

RigCheck checkLineRig(const LineSolveInput& check, const ExtrinsicsSolution& committed,
                      const RigCheckOptions& opt) {
  if (!(opt.false_alarm_rate > 0 && opt.false_alarm_rate < 1))
    throw InputError("rig check: the false-alarm rate must lie in (0, 1)");
  const BarTarget target(check.target);
  const std::string& base = committed.base_camera;
  CheckViews s;
  readSession(check, committed, target, s);
  selectViews(check, base, opt, s);
  RigCheck out = outline(committed, s);
  if (s.used.size() < 2) {
    cannotTellAny(out);
    return out;
  }
  std::map<std::string, Mat6> committed_cov;
  std::vector<std::string> marginal_only;
  std::map<std::string, FreeFitCamera> cams =
      fitCameras(committed, s, committed_cov, marginal_only);
  const LineBundleResult fixed = fixedFit(target, s, base, cams);
  // Residual weights: the camera's committed residual scale (so that the check's information is
  // in the committed calibration's units), else the fixed fit's own.
  const std::map<std::string, FitReference> reference = fitReferences(committed);
  for (auto& [name, c] : cams) {
    const auto r = reference.find(name);
    c.weight = 1 / (r != reference.end() ? r->second.sigma_px : std::max(fixed.sigma0_px, 1e-6));
  }
  const FreeFitResult free = fitFreeChanges(target, s.fit, cams, fixed.placements);
  judgeCameras(s, committed, fixed, free, cams, committed_cov, opt.false_alarm_rate, out);
  if (!marginal_only.empty()) out.notes.push_back(marginalCovarianceNote(marginal_only));
  concludeCheck(out);
  return out;
}

}  // namespace spancal
