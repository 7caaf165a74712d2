#include "calib/check/rig_check.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "calib/check/check_common.hpp"
#include "calib/check/check_inputs.hpp"
#include "calib/check/chi_square.hpp"
#include "calib/core/error.hpp"
#include "calib/optim/pose_refinement.hpp"

namespace spancal {
namespace {

using namespace check_detail;

// Each camera's leverage in the free fit (check_common.hpp: rowLeverage): the Jacobian of every
// view's image residuals (equally weighted, as solveRodJoint weighs them; the check's input has
// no priors) in the non-base cameras' poses and the rod poses, by central differences.
std::map<std::string, double> freeFitLeverage(const RodCheckFit& fit, CentreModel model) {
  const RodInput& in = fit.input;
  const CircleGridTarget target(in.target);
  std::map<std::string, Eigen::Index> cam_col;
  Eigen::Index cols = 0;
  for (const auto& c : in.cameras)
    if (c.name != fit.base_camera) cam_col[c.name] = cols, cols += 6;
  std::map<int, Eigen::Index> rod_col;
  for (const auto& v : in.views)
    if (!rod_col.count(v.placement)) rod_col[v.placement] = cols, cols += 6;
  Eigen::Index rows = 0;
  for (const auto& v : in.views) rows += 2 * static_cast<Eigen::Index>(v.circles.size());
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(rows, cols);
  static const double h[6] = {1e-6, 1e-6, 1e-6, 1e-4, 1e-4, 1e-4};  // rad, mm
  Eigen::Index row = 0;
  for (const auto& v : in.views) {
    size_t c = 0;
    while (in.cameras[c].name != v.camera) ++c;
    const Pose cam = fit.free.parameters.T_base_cam[c];
    const Pose rod = fit.free.parameters.T_base_rod.at(v.placement);
    const Pose offset(Eigen::Translation3d(in.rod.offset(v.group)));
    const auto predict = [&](const Pose& Tc, const Pose& Tr) {
      Eigen::VectorXd p(2 * static_cast<Eigen::Index>(v.circles.size()));
      for (size_t i = 0; i < v.circles.size(); ++i)
        p.segment<2>(2 * static_cast<Eigen::Index>(i)) =
            predictCircleCentre(in.cameras[c].intrinsics, target.circle(v.circles[i].id),
                                Tc.inverse() * Tr * offset, model);
      return p;
    };
    const Eigen::Index n = 2 * static_cast<Eigen::Index>(v.circles.size());
    for (int i = 0; i < 6; ++i) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d(i) = h[i];
      if (const auto it = cam_col.find(v.camera); it != cam_col.end())
        J.block(row, it->second + i, n, 1) =
            (predict(changedPose(cam, d), rod) - predict(changedPose(cam, -d), rod)) / (2 * h[i]);
      J.block(row, rod_col[v.placement] + i, n, 1) =
          (predict(cam, changedPose(rod, d)) - predict(cam, changedPose(rod, -d))) / (2 * h[i]);
    }
    row += n;
  }
  const Eigen::VectorXd lev = rowLeverage(J);
  std::map<std::string, double> out;
  row = 0;
  for (const auto& v : in.views) {
    const Eigen::Index n = 2 * static_cast<Eigen::Index>(v.circles.size());
    out[v.camera] += lev.segment(row, n).sum();
    row += n;
  }
  return out;
}

}  // namespace

std::string checkVerdictName(CheckVerdict v) {
  switch (v) {
    case CheckVerdict::Holds:
      return "holds";
    case CheckVerdict::Moved:
      return "moved";
    case CheckVerdict::DoesNotFit:
      return "does-not-fit";
    case CheckVerdict::CannotTell:
      return "cannot-tell";
  }
  return "cannot-tell";
}

RodCheckFit fitRodCheck(const RodInput& check, const std::vector<double>& view_sigma_px,
                        const std::string& base, const RigCheckOptions& opt) {
  if (view_sigma_px.size() != check.views.size())
    throw InputError("rig check: one detector σ per view is needed (" +
                     std::to_string(view_sigma_px.size()) + " for " +
                     std::to_string(check.views.size()) + " views)");
  if (!(opt.false_alarm_rate > 0 && opt.false_alarm_rate < 1))
    throw InputError("rig check: the false-alarm rate must lie in (0, 1)");
  if (!check.base_camera.empty() && check.base_camera != base)
    throw InputError("rig check: the check's base camera " + check.base_camera +
                     " is not the committed calibration's (" + base + ")");
  RodCheckFit fit;
  fit.base_camera = base;
  fit.input.target = check.target;
  fit.input.rod = check.rod;
  fit.input.base_camera = base;
  for (const auto& v : check.views) {
    fit.points[v.camera] += static_cast<int>(v.circles.size());
    fit.views[v.camera] += 1;
  }
  for (const auto& c : check.cameras)
    if (!fit.points.count(c.name)) fit.unusable[c.name] = "not seen in the check session";

  // Views worth using: a camera with enough circles; groups resolved.
  std::vector<TargetView> usable;
  std::vector<double> usable_sigma;
  for (size_t i = 0; i < check.views.size(); ++i) {
    TargetView v = check.views[i];
    const std::string who =
        "rig check: camera " + v.camera + ", placement " + std::to_string(v.placement);
    if (!(view_sigma_px[i] > 0) || !std::isfinite(view_sigma_px[i]))
      throw InputError(who + ": the detector σ must be finite and > 0");
    if (v.group < 0) {
      const auto g = check.rod.camera_group.find(v.camera);
      if (g == check.rod.camera_group.end()) throw InputError(who + ": no rod group for this view");
      v.group = g->second;
    }
    const int n = fit.points[v.camera];
    if (n < opt.min_points) {
      fit.unusable[v.camera] = "too few circles seen (" + std::to_string(n) + " < " +
                               std::to_string(opt.min_points) + ")";
      continue;
    }
    usable.push_back(v);
    usable_sigma.push_back(view_sigma_px[i]);
  }
  const std::set<std::string> linked = linkedToBase(usable, base);
  for (const auto& c : check.cameras) {
    if (fit.unusable.count(c.name)) continue;
    if (linked.count(c.name))
      fit.input.cameras.push_back(c);
    else
      fit.unusable[c.name] = linked.empty() ? "the base camera " + base + " did not see the target"
                                            : "no placement links it to the base camera " + base;
  }
  std::set<int> placements;
  for (size_t i = 0; i < usable.size(); ++i)
    if (linked.count(usable[i].camera)) {
      fit.input.views.push_back(usable[i]);
      fit.sigma_px.push_back(usable_sigma[i]);
      placements.insert(usable[i].placement);
    }
  fit.placements = static_cast<int>(placements.size());
  std::erase_if(fit.input.rod.camera_group, [&](const auto& g) { return !linked.count(g.first); });
  if (fit.input.cameras.size() < 2) return fit;

  RodSolveOptions so;
  so.centre_model = opt.centre_model;
  fit.free = solveRodJoint(fit.input, so);
  fit.solved = true;
  return fit;
}

RigCheck judgeRodCheck(const RodCheckFit& fit, const ExtrinsicsSolution& committed,
                       const RigCheckOptions& opt) {
  const std::string& base = fit.base_camera;
  if (committed.base_camera != base)
    throw InputError("rig check: the check's base camera " + base +
                     " is not the committed calibration's (" + committed.base_camera + ")");
  std::map<std::string, size_t> committed_index;
  for (size_t k = 0; k < committed.cameras.size(); ++k)
    committed_index[committed.cameras[k].camera] = k;
  if (!committed_index.count(base))
    throw InputError("rig check: the committed calibration lacks its base camera " + base);
  for (const auto& [name, n] : fit.points)
    if (!committed_index.count(name))
      throw InputError("rig check: camera " + name + " is not in the committed calibration");

  RigCheck out;
  out.placements = fit.placements;
  out.cameras.resize(committed.cameras.size());
  for (size_t k = 0; k < committed.cameras.size(); ++k) {
    auto& cc = out.cameras[k];
    cc.camera = committed.cameras[k].camera;
    cc.reference = cc.camera == base;
    const auto p = fit.points.find(cc.camera);
    cc.points = p == fit.points.end() ? 0 : p->second;
    const auto v = fit.views.find(cc.camera);
    cc.views = v == fit.views.end() ? 0 : v->second;
    const auto u = fit.unusable.find(cc.camera);
    cc.reason = u != fit.unusable.end() ? u->second : fit.solved ? "" : "not in the check session";
  }
  if (!fit.solved) {
    out.verdict = CheckVerdict::CannotTell;
    out.summary =
        "cannot tell: the target was seen by too few cameras linked to the base camera " + base;
    for (auto& cc : out.cameras) {
      if (cc.reason.empty()) cc.reason = "nothing to compare it with";
      cc.message = cc.camera + ": cannot tell (" + cc.reason + ")";
    }
    return out;
  }

  // Residuals of the free fit and of the committed extrinsics with the rod poses fitted.
  const RodInput& in = fit.input;
  const CircleGridTarget target(in.target);
  std::map<std::string, size_t> in_index;
  for (size_t k = 0; k < in.cameras.size(); ++k) in_index[in.cameras[k].name] = k;
  std::vector<Pose> T_committed;
  for (const auto& c : in.cameras)
    T_committed.push_back(committed.cameras[committed_index[c.name]].T_base_cam);
  const std::map<std::string, FitReference> reference = fitReferences(committed);
  std::map<int, std::vector<size_t>> by_placement;
  for (size_t i = 0; i < in.views.size(); ++i) by_placement[in.views[i].placement].push_back(i);
  std::map<std::string, double> free_ssr, fixed_ssr, det_ss, npts;
  for (const auto& [p, idx] : by_placement) {
    std::vector<TargetView> views;
    for (size_t i : idx) views.push_back(in.views[i]);
    const Pose T_rod_free = fit.free.parameters.T_base_rod.at(p);
    const Pose T_rod_fixed = fitRodPose(in, views, T_committed, T_rod_free, opt.centre_model);
    for (size_t i : idx) {
      const TargetView& v = in.views[i];
      const size_t c = in_index[v.camera];
      const Pose offset(Eigen::Translation3d(in.rod.offset(v.group)));
      const auto& K = in.cameras[c].intrinsics;
      const ViewFit ff = viewFit(K, target, v.circles,
                                 fit.free.parameters.T_base_cam[c].inverse() * T_rod_free * offset,
                                 opt.centre_model);
      const ViewFit fx = viewFit(K, target, v.circles,
                                 T_committed[c].inverse() * T_rod_fixed * offset, opt.centre_model);
      free_ssr[v.camera] += ff.ssr_px2;
      fixed_ssr[v.camera] += fx.ssr_px2;
      det_ss[v.camera] += fit.sigma_px[i] * fit.sigma_px[i] * ff.points;
      npts[v.camera] += ff.points;
    }
  }

  // Tests made: a fit test per camera judged that has a reference, a change test per non-base
  // camera judged.
  out.tests = static_cast<int>(in.cameras.size() - 1);
  for (const auto& c : in.cameras) out.tests += reference.count(c.name) ? 1 : 0;
  const double alpha = opt.false_alarm_rate / out.tests;
  // Each camera's dof: its residuals less their leverage in the free fit (its own pose and the
  // rod poses are not shared in proportion to the points).
  std::map<std::string, double> leverage = freeFitLeverage(fit, opt.centre_model);
  const double d_limit = std::sqrt(chiSquareQuantile(1 - alpha, 6));
  std::vector<std::string> marginal_only;

  for (size_t k = 0; k < in.cameras.size(); ++k) {
    const std::string& name = in.cameras[k].name;
    auto& cc = out.cameras[committed_index[name]];
    cc.free_rms_px = std::sqrt(free_ssr[name] / npts[name]);
    cc.fixed_rms_px = std::sqrt(fixed_ssr[name] / npts[name]);
    cc.detector_sigma_px = std::sqrt(det_ss[name] / npts[name]);
    cc.fit_dof = 2 * npts[name] - leverage[name];
    cc.fit_sigma_px = cc.fit_dof > 0 ? std::sqrt(free_ssr[name] / cc.fit_dof) : 0;
    const bool misfit = fitTest(cc, reference, name, alpha);
    if (!cc.reference) {
      const auto& mine = committed.cameras[committed_index[name]];
      const auto& now = fit.free.extrinsics.cameras[k];
      const Eigen::Matrix<double, 6, 6>& ref = committedChangeCovariance(mine, marginal_only);
      if (mine.covariance.isZero(0) || ref.isZero(0))  // a file without covariances
        throw InputError("rig check: the committed calibration carries no covariance for camera " +
                         name + "; it cannot be checked against its 1σ");
      cc.change_determined = true;
      cc.change_dof = 6;
      cc.change = changeOf(mine.T_base_cam, now.T_base_cam);
      cc.change_covariance = now.covariance + ref;
      sizeChange(cc);
      const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(cc.change_covariance);
      if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0))
        throw InputError("rig check: camera " + name +
                         ": the committed and check covariances are not positive definite");
      cc.change_weight = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
      cc.mahalanobis = std::sqrt(cc.change.dot(ldlt.solve(cc.change)));
      cc.mahalanobis_limit = d_limit;
    }
    judgeCamera(cc, misfit);
  }
  if (!marginal_only.empty()) out.notes.push_back(marginalCovarianceNote(marginal_only));
  concludeCheck(out);
  return out;
}

RigCheck checkRodRig(const RodInput& check, const std::vector<double>& view_sigma_px,
                     const ExtrinsicsSolution& committed, const RigCheckOptions& opt) {
  return judgeRodCheck(fitRodCheck(check, view_sigma_px, committed.base_camera, opt), committed,
                       opt);
}

}  // namespace spancal
