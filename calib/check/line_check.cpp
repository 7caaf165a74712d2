#include "calib/check/line_check.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "calib/check/check_common.hpp"
#include "calib/check/check_inputs.hpp"
#include "calib/check/chi_square.hpp"
#include "calib/core/error.hpp"
#include "calib/line/line_bundle.hpp"
#include "calib/line/line_linear.hpp"

namespace spancal {
namespace {

using namespace check_detail;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// A direction whose information is below this fraction of the largest is not determined.
constexpr double kRankTolerance = 1e-6;

Pose applyChange(const Pose& T, const Vec6& d) {
  Pose out = T;
  const Eigen::Vector3d w = d.head<3>();
  if (w.norm() > 0)
    out.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * T.linear();
  out.translation() = T.translation() + d.tail<3>();
  return out;
}

Vec6 barVector(const BarPlacement& b) {
  Vec6 v;
  v << b.first, b.alpha, b.beta, b.roll;
  return v;
}

BarPlacement barOf(int placement, const Vec6& v) {
  BarPlacement b;
  b.placement = placement;
  b.first = v.head<3>();
  b.alpha = v(3);
  b.beta = v(4);
  b.roll = v(5);
  return b;
}

// Symmetric positive semi-definite A: its eigen-decomposition and the determined directions.
struct Spectrum {
  Eigen::MatrixXd vectors;  // columns: the determined directions
  Eigen::VectorXd values;
};
Spectrum determined(const Eigen::MatrixXd& A) {
  Spectrum s;
  if (A.rows() == 0) return s;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  const Eigen::VectorXd& l = es.eigenvalues();
  const double lmax = l.maxCoeff();
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < l.size(); ++i)
    if (lmax > 0 && l(i) > kRankTolerance * lmax && l(i) > 1e-12) keep.push_back(i);
  s.vectors.resize(A.rows(), static_cast<Eigen::Index>(keep.size()));
  s.values.resize(static_cast<Eigen::Index>(keep.size()));
  for (size_t k = 0; k < keep.size(); ++k) {
    s.vectors.col(static_cast<Eigen::Index>(k)) = es.eigenvectors().col(keep[k]);
    s.values(static_cast<Eigen::Index>(k)) = l(keep[k]);
  }
  return s;
}
Eigen::MatrixXd pinv(const Eigen::MatrixXd& A) {
  const Spectrum s = determined(A);
  if (s.values.size() == 0) return Eigen::MatrixXd::Zero(A.rows(), A.cols());
  return s.vectors * s.values.cwiseInverse().asDiagonal() * s.vectors.transpose();
}
// The same with the parameters scaled to unit diagonal first: a bar's position (mm), angles
// (rad) and roll (its information 10⁻¹⁰ of the angles') are all kept where determined.
Eigen::MatrixXd pinvScaled(const Eigen::MatrixXd& A) {
  Eigen::VectorXd d = A.diagonal();
  for (Eigen::Index i = 0; i < d.size(); ++i) d(i) = d(i) > 0 ? 1 / std::sqrt(d(i)) : 0;
  return d.asDiagonal() * pinv(d.asDiagonal() * A * d.asDiagonal()) * d.asDiagonal();
}

// The free fit: unknowns z (6 per free camera, whitened by the committed covariance) and the
// bars (6 per placement).
struct FreeFit {
  const BarTarget* target = nullptr;
  std::string base;
  std::map<std::string, const CameraIntrinsics*> K;
  std::map<std::string, Pose> committed;  // every camera used (the base at its committed pose)
  std::vector<std::string> free;          // non-base cameras, order of z
  std::map<std::string, int> free_index;
  std::map<std::string, Mat6> L;         // committed covariance = L Lᵀ
  std::map<std::string, double> weight;  // 1 / σ of the camera's residuals
  std::vector<TargetView> views;
  std::map<int, int> bar_index;  // placement -> index of its bar

  Eigen::VectorXd z;
  std::vector<Vec6> bars;

  Eigen::Index nz() const { return 6 * static_cast<Eigen::Index>(free.size()); }
  Eigen::Index nx() const { return nz() + 6 * static_cast<Eigen::Index>(bars.size()); }

  Pose pose(const std::string& cam, const Eigen::VectorXd& zz) const {
    const auto it = free_index.find(cam);
    if (it == free_index.end()) return committed.at(cam);
    return applyChange(committed.at(cam), L.at(cam) * zz.segment<6>(6 * it->second));
  }
  // Residuals of one view, px (unweighted).
  Eigen::VectorXd residual(const TargetView& v, const Eigen::VectorXd& zz, const Vec6& bar) const {
    const auto r =
        lineViewResiduals(*target, *K.at(v.camera), pose(v.camera, zz), barOf(v.placement, bar), v);
    Eigen::VectorXd out(2 * static_cast<Eigen::Index>(r.size()));
    for (size_t i = 0; i < r.size(); ++i) out.segment<2>(2 * static_cast<Eigen::Index>(i)) = r[i];
    return out;
  }

  // Weighted residuals and their Jacobian (central differences; each view touches its camera's
  // z and its bar only).
  void linearise(Eigen::VectorXd& r, Eigen::MatrixXd& J) const {
    Eigen::Index m = 0;
    for (const auto& v : views) m += 2 * static_cast<Eigen::Index>(v.circles.size());
    r.setZero(m);
    J.setZero(m, nx());
    Eigen::Index row = 0;
    static const double h_bar[6] = {1e-4, 1e-4, 1e-4, 1e-7, 1e-7, 1e-4};
    for (const auto& v : views) {
      const double w = weight.at(v.camera);
      const int b = bar_index.at(v.placement);
      const Vec6& bar = bars[static_cast<size_t>(b)];
      const Eigen::VectorXd r0 = residual(v, z, bar);
      const Eigen::Index n = r0.size();
      r.segment(row, n) = w * r0;
      if (const auto it = free_index.find(v.camera); it != free_index.end())
        for (int i = 0; i < 6; ++i) {
          const double h = 1e-3;  // whitened: 1e-3 of the committed 1σ
          Eigen::VectorXd zp = z, zm = z;
          zp(6 * it->second + i) += h;
          zm(6 * it->second + i) -= h;
          J.block(row, 6 * it->second + i, n, 1) =
              w * (residual(v, zp, bar) - residual(v, zm, bar)) / (2 * h);
        }
      for (int i = 0; i < 6; ++i) {
        Vec6 bp = bar, bm = bar;
        bp(i) += h_bar[i];
        bm(i) -= h_bar[i];
        J.block(row, nz() + 6 * b + i, n, 1) =
            w * (residual(v, z, bp) - residual(v, z, bm)) / (2 * h_bar[i]);
      }
      row += n;
    }
  }

  // The camera part of the normal equations with the bars eliminated (Schur complement):
  // A (information about z) and b (gradient).
  void reduced(const Eigen::VectorXd& r, const Eigen::MatrixXd& J, Eigen::MatrixXd& A,
               Eigen::VectorXd& b, Eigen::MatrixXd* Hbb_inv = nullptr,
               Eigen::MatrixXd* Hbz = nullptr, Eigen::VectorXd* gb = nullptr) const {
    const Eigen::MatrixXd H = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    const Eigen::Index a = nz(), nb = nx() - nz();
    Eigen::MatrixXd inv = Eigen::MatrixXd::Zero(nb, nb);
    for (Eigen::Index k = 0; k < nb; k += 6)  // the bars do not couple with each other
      inv.block(k, k, 6, 6) = pinvScaled(H.block(a + k, a + k, 6, 6));
    const Eigen::MatrixXd Hzb = H.block(0, a, a, nb);
    A = H.topLeftCorner(a, a) - Hzb * inv * Hzb.transpose();
    A = 0.5 * (A + A.transpose());
    b = g.head(a) - Hzb * inv * g.tail(nb);
    if (Hbb_inv) *Hbb_inv = inv;
    if (Hbz) *Hbz = Hzb.transpose();
    if (gb) *gb = g.tail(nb);
  }

  double cost(const Eigen::VectorXd& zz, const std::vector<Vec6>& bb) const {
    double c = 0;
    for (const auto& v : views)
      c += std::pow(weight.at(v.camera), 2) *
           residual(v, zz, bb[static_cast<size_t>(bar_index.at(v.placement))]).squaredNorm();
    return c;
  }

  // Gauss–Newton in the determined directions, the step halved until the cost falls (a moved
  // camera starts the fit tens of committed σ away).
  void solve() {
    double c0 = cost(z, bars);
    for (int iter = 0; iter < 50; ++iter) {
      Eigen::VectorXd r, b, gb;
      Eigen::MatrixXd J, A, inv, Hbz;
      linearise(r, J);
      reduced(r, J, A, b, &inv, &Hbz, &gb);
      const Eigen::VectorXd dz = -pinv(A) * b;
      const Eigen::VectorXd db = -inv * (gb + Hbz * dz);
      bool took = false;
      for (double t = 1; t > 1e-4 && !took; t *= 0.5) {
        const Eigen::VectorXd zz = z + t * dz;
        std::vector<Vec6> bb = bars;
        for (size_t k = 0; k < bb.size(); ++k)
          bb[k] += t * db.segment<6>(6 * static_cast<Eigen::Index>(k));
        const double c = cost(zz, bb);
        if (c <= c0) {
          z = zz, bars = bb, took = c0 - c > 1e-9 * c0;
          c0 = c;
          break;
        }
      }
      if (!took) break;
    }
  }
};

}  // namespace

RigCheck checkLineRig(const LineSolveInput& check, const ExtrinsicsSolution& committed,
                      const RigCheckOptions& opt) {
  if (!(opt.false_alarm_rate > 0 && opt.false_alarm_rate < 1))
    throw InputError("rig check: the false-alarm rate must lie in (0, 1)");
  const BarTarget target(check.target);
  const std::string& base = committed.base_camera;
  std::map<std::string, size_t> committed_index;
  for (size_t k = 0; k < committed.cameras.size(); ++k)
    committed_index[committed.cameras[k].camera] = k;
  if (!committed_index.count(base))
    throw InputError("rig check: the committed calibration lacks its base camera " + base);
  std::map<std::string, const CameraIntrinsics*> intr;
  for (const auto& c : check.cameras) {
    if (!committed_index.count(c.name))
      throw InputError("rig check: camera " + c.name + " is not in the committed calibration");
    intr[c.name] = &c.intrinsics;
  }
  std::map<std::string, int> points, views;
  for (const auto& v : check.views) {
    if (!intr.count(v.camera))
      throw InputError("rig check: a view of placement " + std::to_string(v.placement) +
                       " names camera " + v.camera + ", not in the check session");
    for (const auto& p : v.circles)
      if (p.id < 0 || p.id >= target.size() || !std::isfinite(p.centre_px.x()) ||
          !std::isfinite(p.centre_px.y()))
        throw InputError("rig check: camera " + v.camera + ", placement " +
                         std::to_string(v.placement) + ": point id " + std::to_string(p.id) +
                         " is off the bar or not finite");
    points[v.camera] += static_cast<int>(v.circles.size());
    views[v.camera] += 1;
  }

  // Usable: views with >= 3 points of cameras with >= min_bar_points, in placements that two
  // or more such cameras saw.
  std::map<std::string, std::string> unusable;
  for (const auto& c : check.cameras)
    if (!points.count(c.name) || points[c.name] == 0)
      unusable[c.name] = "not seen in the check session";
    else if (points[c.name] < opt.min_bar_points)
      unusable[c.name] = "too few bar points seen (" + std::to_string(points[c.name]) + " < " +
                         std::to_string(opt.min_bar_points) + ")";
  std::map<int, std::set<std::string>> seen;
  for (const auto& v : check.views)
    if (!unusable.count(v.camera) && v.circles.size() >= 3) seen[v.placement].insert(v.camera);
  FreeFit fit;
  fit.target = &target;
  fit.base = base;
  for (const auto& v : check.views)
    if (!unusable.count(v.camera) && v.circles.size() >= 3 && seen[v.placement].size() >= 2)
      fit.views.push_back(v);
  std::set<std::string> used;
  for (const auto& v : fit.views) used.insert(v.camera);
  for (const auto& c : check.cameras)
    if (!unusable.count(c.name) && !used.count(c.name))
      unusable[c.name] = "no placement it saw was seen by another camera too";

  RigCheck out;
  out.cameras.resize(committed.cameras.size());
  std::set<int> placements;
  for (const auto& v : fit.views) placements.insert(v.placement);
  out.placements = static_cast<int>(placements.size());
  for (size_t k = 0; k < committed.cameras.size(); ++k) {
    auto& cc = out.cameras[k];
    cc.camera = committed.cameras[k].camera;
    cc.reference = cc.camera == base;
    cc.points = points.count(cc.camera) ? points[cc.camera] : 0;
    cc.views = views.count(cc.camera) ? views[cc.camera] : 0;
    if (const auto u = unusable.find(cc.camera); u != unusable.end()) cc.reason = u->second;
  }
  if (used.size() < 2) {
    out.verdict = CheckVerdict::CannotTell;
    out.summary = "cannot tell: the bar was seen by too few cameras at once";
    for (auto& cc : out.cameras) {
      if (cc.reason.empty()) cc.reason = "nothing to compare it with";
      cc.message = cc.camera + ": cannot tell (" + cc.reason + ")";
    }
    return out;
  }

  // The committed poses; the cameras whose change is estimated and their covariance factors.
  const std::map<std::string, FitReference> reference = fitReferences(committed);
  std::vector<NamedCamera> cams;
  std::map<std::string, Pose> T_committed;
  for (const auto& c : check.cameras)
    if (used.count(c.name) || c.name == base) {
      cams.push_back(c);
      T_committed[c.name] = committed.cameras[committed_index[c.name]].T_base_cam;
      fit.K[c.name] = &c.intrinsics;
    }
  if (!intr.count(base))
    throw InputError("rig check: the check session lacks the base camera " + base);
  fit.committed = T_committed;
  // Each change is whitened by, and tested against, the committed covariance given the
  // intrinsics the check holds (check_inputs.hpp).
  std::vector<std::string> marginal_only;
  std::map<std::string, Mat6> committed_cov;
  for (const auto& name : used) {
    if (name == base) continue;
    const Mat6& C = committed_cov[name] =
        committedChangeCovariance(committed.cameras[committed_index[name]], marginal_only);
    const Eigen::LLT<Mat6> llt(C);
    if (committed.cameras[committed_index[name]].covariance.isZero(0) || C.isZero(0) ||
        llt.info() != Eigen::Success)
      throw InputError(
          "rig check: the committed calibration carries no positive-definite "
          "covariance for camera " +
          name + "; it cannot be checked against its 1σ");
    fit.free_index[name] = static_cast<int>(fit.free.size());
    fit.free.push_back(name);
    fit.L[name] = llt.matrixL();
  }

  // Fixed fit: each bar triangulated from the committed poses, then adjusted with them held
  // (projected-centre model first, then the area centroids with the display facing the cameras
  // that saw it, as solveLine does).
  std::vector<BarPlacement> init;
  for (const int pl : placements) {
    std::vector<CompletedView> vs;
    for (const auto& v : fit.views)
      if (v.placement == pl)
        vs.push_back(completeView(target, *intr[v.camera], v, CompletionMethod::AllPointFit));
    init.push_back(placementFromViews(target, vs, T_committed));
  }
  std::map<std::string, Pose> T_nonbase = T_committed;
  T_nonbase.erase(base);
  LineBundleOptions bo;
  bo.fix_cameras = true;
  bo.covariance = false;
  bo.disc_centroid_model = false;
  LineBundleResult fixed = adjustLine(target, cams, base, fit.views, T_nonbase, init, bo);
  for (auto& p : fixed.placements) {
    const Eigen::Vector3d mid = p.point(0.5 * target.length());
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (const auto& v : fit.views)
      if (v.placement == p.placement)
        n += (T_committed.at(v.camera).translation() - mid).normalized();
    p.setPlaneNormal(n);
  }
  bo.disc_centroid_model = true;
  fixed = adjustLine(target, cams, base, fit.views, T_nonbase, fixed.placements, bo);

  std::map<std::string, double> fixed_ssr, npts, det_ss, det_n;
  for (const auto& vr : fixed.views) fixed_ssr[vr.camera] += vr.rms_px * vr.rms_px * vr.points;
  for (const auto& v : fit.views) {
    npts[v.camera] += v.circles.size();
    for (const auto& p : v.circles)
      if (p.sigma_px > 0) det_ss[v.camera] += p.sigma_px * p.sigma_px, det_n[v.camera] += 1;
  }
  // Residual weights: the camera's committed residual scale (so that the check's information is
  // in the committed calibration's units), else the fixed fit's own.
  for (const auto& c : cams) {
    const auto r = reference.find(c.name);
    fit.weight[c.name] =
        1 / (r != reference.end() ? r->second.sigma_px : std::max(fixed.sigma0_px, 1e-6));
  }
  for (const auto& p : fixed.placements) {
    fit.bar_index[p.placement] = static_cast<int>(fit.bars.size());
    fit.bars.push_back(barVector(p));
  }
  fit.z = Eigen::VectorXd::Zero(fit.nz());
  fit.solve();

  // The check's information at the solution, and the free fit's residuals.
  Eigen::VectorXd r, b;
  Eigen::MatrixXd J, A;
  fit.linearise(r, J);
  fit.reduced(r, J, A, b);
  // Each camera's dof: its residuals less their leverage in the free fit (the cameras' and the
  // bars' parameters are not shared in proportion to the points: check_common.hpp).
  std::map<std::string, double> free_ssr, leverage;
  {
    const Eigen::VectorXd h = rowLeverage(J);
    Eigen::Index row = 0;
    for (const auto& v : fit.views) {
      const Eigen::Index n = 2 * static_cast<Eigen::Index>(v.circles.size());
      free_ssr[v.camera] += r.segment(row, n).squaredNorm() / std::pow(fit.weight[v.camera], 2);
      leverage[v.camera] += h.segment(row, n).sum();
      row += n;
    }
  }

  // Per free camera: its marginal information, the determined directions and the distance.
  struct Change {
    Spectrum s;
    Vec6 z;
  };
  std::map<std::string, Change> change;
  for (const auto& name : fit.free) {
    const Eigen::Index c = 6 * fit.free_index[name], n = A.rows();
    std::vector<Eigen::Index> other;
    for (Eigen::Index i = 0; i < n; ++i)
      if (i < c || i >= c + 6) other.push_back(i);
    Eigen::MatrixXd Aoo(other.size(), other.size()), Aco(6, other.size());
    for (size_t i = 0; i < other.size(); ++i) {
      Aco.col(static_cast<Eigen::Index>(i)) = A.block(c, other[i], 6, 1);
      for (size_t j = 0; j < other.size(); ++j)
        Aoo(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = A(other[i], other[j]);
    }
    Eigen::MatrixXd Ac = A.block(c, c, 6, 6);
    if (!other.empty()) Ac -= Aco * pinv(Aoo) * Aco.transpose();
    change[name] = {determined(0.5 * (Ac + Ac.transpose())), fit.z.segment<6>(c)};
  }

  out.tests = 0;
  for (const auto& [name, ch] : change) out.tests += ch.s.values.size() > 0 ? 1 : 0;
  for (const auto& name : used) out.tests += reference.count(name) ? 1 : 0;
  const double alpha = opt.false_alarm_rate / std::max(out.tests, 1);

  for (const auto& name : used) {
    auto& cc = out.cameras[committed_index[name]];
    cc.fixed_rms_px = std::sqrt(fixed_ssr[name] / npts[name]);
    cc.free_rms_px = std::sqrt(free_ssr[name] / npts[name]);
    cc.detector_sigma_px = det_n[name] > 0 ? std::sqrt(det_ss[name] / det_n[name]) : 0;
    const auto ch = change.find(name);
    const int rank = ch == change.end() ? 0 : static_cast<int>(ch->second.s.values.size());
    cc.fit_dof = 2 * npts[name] - leverage[name];
    cc.fit_sigma_px = cc.fit_dof > 0 ? std::sqrt(free_ssr[name] / cc.fit_dof) : 0;
    const bool misfit = fitTest(cc, reference, name, alpha);
    if (ch != change.end() && rank > 0) {
      const Spectrum& s = ch->second.s;
      const Mat6& Lc = fit.L.at(name);
      const Eigen::VectorXd u = s.vectors.transpose() * ch->second.z;
      double d2 = 0;
      for (Eigen::Index i = 0; i < u.size(); ++i)
        d2 += s.values(i) / (1 + s.values(i)) * u(i) * u(i);
      // The change is known only modulo the directions the check does not determine (e.g. a
      // rotation about the bar's line). Reported: the representative with the least norm in
      // (rad, mm) — the Euclidean projection off those directions — not the whitened fit's
      // own (least in committed σ, which can carry 100″ about the bar for a 20″ move); its
      // covariance projected alike. d² does not depend on it (W is zero along them).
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
      cc.change_covariance = P * (committed_cov.at(name) + check_cov) * P.transpose();
      sizeChange(cc);
      const Mat6 Linv = Lc.inverse();
      cc.change_weight = Linv.transpose() * s.vectors *
                         s.values.cwiseQuotient((1 + s.values.array()).matrix()).asDiagonal() *
                         s.vectors.transpose() * Linv;
      cc.mahalanobis = std::sqrt(d2);
      cc.mahalanobis_limit = std::sqrt(chiSquareQuantile(1 - alpha, rank));
    } else if (name != base) {
      cc.reason = "the check's placements do not determine its pose";
    }
    judgeCamera(cc, misfit);
  }
  if (!marginal_only.empty()) out.notes.push_back(marginalCovarianceNote(marginal_only));
  concludeCheck(out);
  return out;
}

}  // namespace spancal
