#include "calib/line/line_solver.hpp"

#include <cmath>
#include <map>
#include <set>

#include "calib/core/error.hpp"
#include "calib/optim/camera_chain.hpp"
#include "calib/optim/covariance.hpp"

namespace spancal {

namespace {

void validate(const LineSolveInput& in, const BarTarget& target) {
  std::set<std::string> names;
  for (const auto& c : in.cameras) {
    if (!names.insert(c.name).second)
      throw InputError("method L: camera " + c.name + " listed twice");
    c.intrinsics.validate("method L, camera " + c.name);
  }
  if (in.cameras.size() < 2)
    throw InputError("method L: needs at least 2 cameras, got " +
                     std::to_string(in.cameras.size()));
  std::set<std::pair<int, std::string>> seen;
  for (const auto& v : in.views) {
    const std::string who = "camera " + v.camera + ", placement " + std::to_string(v.placement);
    if (!names.count(v.camera)) throw InputError("method L: " + who + ": unknown camera");
    if (!seen.insert({v.placement, v.camera}).second)
      throw InputError("method L: " + who + ": two views");
    std::set<int> ids;
    for (const auto& p : v.circles) {
      if (p.id < 0 || p.id >= target.size())
        throw InputError("method L: " + who + ": point " + std::to_string(p.id + 1) +
                         " is not on the bar (1.." + std::to_string(target.size()) + ")");
      if (!ids.insert(p.id).second)
        throw InputError("method L: " + who + ": point " + std::to_string(p.id + 1) + " twice");
      if (!p.centre_px.allFinite()) throw InputError("method L: " + who + ": non-finite centre");
    }
  }
}

std::map<int, std::set<std::string>> camerasByPlacement(const std::vector<TargetView>& views) {
  std::map<int, std::set<std::string>> m;
  for (const auto& v : views) m[v.placement].insert(v.camera);
  return m;
}

ExtrinsicsSolution toSolution(const std::string& method, const std::string& base,
                              const std::vector<NamedCamera>& cameras,
                              const std::map<std::string, Pose>& T,
                              const std::map<std::string, Eigen::Matrix<double, 6, 6>>& cov,
                              const std::vector<ViewResidual>& views, double sigma0, int dof) {
  ExtrinsicsSolution s;
  s.method = method;
  s.base_camera = base;
  s.views = views;
  s.sigma0_px = sigma0;
  s.dof = dof;
  for (const auto& c : cameras) {
    CameraExtrinsics e;
    e.camera = c.name;
    e.T_base_cam = T.at(c.name);
    if (const auto it = cov.find(c.name); it != cov.end()) {
      e.covariance = it->second;
      e.sigma_rotation_arcsec = sigmaRotationArcsec(e.covariance);
      e.sigma_translation_mm = sigmaTranslationMm(e.covariance);
    }
    double ss = 0;
    for (const auto& v : views)
      if (v.camera == c.name) e.points += v.points, ss += v.rms_px * v.rms_px * v.points;
    e.rms_px = e.points > 0 ? std::sqrt(ss / e.points) : 0;
    s.cameras.push_back(e);
  }
  return s;
}

// Each camera's covariance given the intrinsics (extrinsics.hpp), where the adjustment made it.
void recordConditional(ExtrinsicsSolution& s,
                       const std::map<std::string, Eigen::Matrix<double, 6, 6>>& given) {
  for (auto& e : s.cameras)
    if (const auto it = given.find(e.camera); it != given.end())
      e.covariance_given_intrinsics = it->second, e.has_covariance_given_intrinsics = true;
}

// The inputs as the adjustment left them, and the budget, into the solution's cameras.
void recordInputs(LineSolveReport& rep) {
  for (auto& e : rep.adjusted.cameras) {
    const auto& r = rep.refined;
    if (const auto it = r.intrinsics.find(e.camera); it != r.intrinsics.end())
      e.intrinsics = it->second;
    if (const auto it = r.intrinsics_shift_sigma.find(e.camera);
        it != r.intrinsics_shift_sigma.end())
      e.intrinsics_shift_sigma = it->second;
    if (const auto it = r.intrinsics_covariance.find(e.camera); it != r.intrinsics_covariance.end())
      e.intrinsics_covariance = it->second;
    if (const auto it = r.intrinsics_refined.find(e.camera); it != r.intrinsics_refined.end())
      e.intrinsics_refined = it->second;
    for (const auto& b : rep.budget)
      if (b.camera == e.camera) e.has_budget = true, e.budget = b;
  }
}

// The views' completions (the bar's points each view did not see, from the cross-ratio), and
// the views with points (an empty view is "not seen").
struct Completed {
  std::map<std::string, std::vector<CompletedView>> by_camera;
  std::vector<TargetView> used;
  std::vector<std::set<int>> placements;  // per camera of the input, the placements it saw
  size_t shared(size_t a, size_t b) const {
    size_t n = 0;
    for (int p : placements[a]) n += placements[b].count(p);
    return n;
  }
};

Completed completeViews(const BarTarget& target, const LineSolveInput& input,
                        const LineSolveOptions& options) {
  std::map<std::string, size_t> index;
  for (size_t k = 0; k < input.cameras.size(); ++k) index[input.cameras[k].name] = k;
  Completed c;
  c.placements.resize(input.cameras.size());
  for (const auto& v : input.views) {
    if (v.circles.empty()) continue;
    const size_t k = index.at(v.camera);
    c.by_camera[v.camera].push_back(
        completeView(target, input.cameras[k].intrinsics, v, options.linear.completion));
    c.placements[k].insert(v.placement);
    c.used.push_back(v);
  }
  return c;
}

// The linear solution's poses: each camera against its parent in the shortest chains from the
// base through pairs sharing at least 2 placements (calib/optim/camera_chain.hpp; eq. 7 needs 2
// non-parallel), and the bar of each placement a camera shares with the base.
struct LinearChain {
  std::map<std::string, Pose> T_base_cam;
  std::map<std::string, std::vector<BarPlacement>> base_pair_placements;
};

LinearChain chainLinear(const BarTarget& target, const LineSolveInput& input, size_t base,
                        const Completed& completed, const LineSolveOptions& options) {
  const std::string& base_name = input.cameras[base].name;
  LinearChain out;
  out.T_base_cam[base_name] = Pose::Identity();
  for (const CameraLink& l : chainCameras(completed.placements, static_cast<int>(base), 2)) {
    if (l.parent < 0) continue;
    const std::string& via = input.cameras[static_cast<size_t>(l.parent)].name;
    const std::string& name = input.cameras[static_cast<size_t>(l.camera)].name;
    const PairLinearResult r = solvePairLinear(target, completed.by_camera.at(via),
                                               completed.by_camera.at(name), options.linear);
    out.T_base_cam[name] = out.T_base_cam.at(via) * r.T_a_b;
    if (via == base_name) out.base_pair_placements[name] = r.placements;
  }
  std::string missing;
  for (const auto& c : input.cameras)
    if (!out.T_base_cam.count(c.name)) missing += (missing.empty() ? "" : ", ") + c.name;
  if (!missing.empty())
    throw SolveError("method L: camera(s) " + missing +
                     " share fewer than 2 placements with the base camera " + base_name +
                     " or any camera linked to it (method L needs at least 2 non-parallel "
                     "placements per pair); place the bar where they see it together");
  return out;
}

// The bar of every placement two or more cameras saw, from the linear poses.
std::vector<BarPlacement> initialPlacements(const BarTarget& target, const Completed& completed,
                                            const std::map<std::string, Pose>& T_lin) {
  std::vector<BarPlacement> init;
  for (const auto& [pl, cams] : camerasByPlacement(completed.used)) {
    if (cams.size() < 2) continue;
    std::vector<CompletedView> vs;
    for (const auto& name : cams)
      for (const auto& v : completed.by_camera.at(name))
        if (v.placement == pl) vs.push_back(v);
    init.push_back(placementFromViews(target, vs, T_lin));
  }
  return init;
}

// The linear solution as a solution record: residuals under the model it was made with
// (projected centres), its dof and sigma0.
ExtrinsicsSolution linearSolution(const BarTarget& target, const LineSolveInput& input,
                                  const std::string& base, const Completed& completed,
                                  const std::map<std::string, Pose>& T_lin,
                                  const std::vector<BarPlacement>& init) {
  std::vector<ViewResidual> views;
  double ssr = 0;
  int obs = 0;
  std::map<int, const BarPlacement*> bp;
  for (const auto& p : init) bp[p.placement] = &p;
  std::map<std::string, const CameraIntrinsics*> intr;
  for (const auto& c : input.cameras) intr[c.name] = &c.intrinsics;
  for (const auto& v : completed.used) {
    if (!bp.count(v.placement)) continue;
    const auto r = lineViewResiduals(target, *intr.at(v.camera), T_lin.at(v.camera),
                                     *bp.at(v.placement), v, false);
    ViewResidual vr{v.placement, v.camera, static_cast<int>(r.size()), 0, 0};
    for (const auto& e : r) vr.rms_px += e.squaredNorm(), vr.max_px = std::max(vr.max_px, e.norm());
    ssr += vr.rms_px;
    obs += vr.points;
    vr.rms_px = std::sqrt(vr.rms_px / std::max(1, vr.points));
    views.push_back(vr);
  }
  const int dof = 2 * obs - 6 * (static_cast<int>(input.cameras.size()) - 1) -
                  5 * static_cast<int>(init.size());
  return toSolution("L-linear", base, input.cameras, T_lin, {}, views,
                    dof > 0 ? std::sqrt(ssr / dof) : 0, dof);
}

// The bundle adjustment; with the disc-centroid model, the point model first (a
// well-conditioned start), then each display roll started (and its prior centred) facing the
// cameras that saw it.
LineBundleResult adjustFrom(const BarTarget& target, const LineSolveInput& input,
                            const std::string& base, const std::vector<NamedCamera>& cams,
                            const std::vector<TargetView>& vs,
                            const std::map<std::string, Pose>& T0,
                            const std::vector<BarPlacement>& P0, const LineSolveOptions& options) {
  if (!options.bundle.disc_centroid_model)
    return adjustLine(target, cams, base, vs, T0, P0, options.bundle, input.uncertainty);
  LineBundleOptions point = options.bundle;
  point.disc_centroid_model = false;
  point.covariance = false;
  const LineBundleResult first = adjustLine(target, cams, base, vs, T0, P0, point);
  std::vector<BarPlacement> P1 = first.placements;
  const auto seen = camerasByPlacement(vs);
  for (auto& p : P1) {
    const Eigen::Vector3d mid = p.point(0.5 * target.length());
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (const auto& name : seen.at(p.placement))
      n += (first.T_base_cam.at(name).translation() - mid).normalized();
    p.setPlaneNormal(n);
  }
  return adjustLine(target, cams, base, vs, first.T_base_cam, P1, options.bundle,
                    input.uncertainty);
}

// Pair-wise to base: each camera adjusted with the base camera on their common placements; the
// base camera's views appear once per pair, sigma0 pools the pairs' own residuals.
void solvePairwise(const BarTarget& target, const LineSolveInput& input, size_t base,
                   const Completed& completed, const LinearChain& linear,
                   const std::vector<BarPlacement>& init, const LineSolveOptions& options,
                   LineSolveReport& rep) {
  const NamedCamera& base_camera = input.cameras[base];
  std::map<std::string, Pose> T{{base_camera.name, Pose::Identity()}};
  std::map<std::string, Eigen::Matrix<double, 6, 6>> cov, cov_given;
  std::vector<ViewResidual> views;
  double ssr = 0;
  int dof = 0;
  std::map<int, BarPlacement> placements;
  for (size_t k = 0; k < input.cameras.size(); ++k) {
    if (k == base) continue;
    const NamedCamera& c = input.cameras[k];
    const size_t shared = completed.shared(base, k);
    if (shared < 2)
      throw SolveError("method L, pair-wise scheme: camera " + c.name + " shares " +
                       std::to_string(shared) + " placement(s) with the base camera " +
                       base_camera.name + "; at least 2 are needed (or use the joint scheme)");
    std::vector<TargetView> pv;
    for (const auto& v : completed.used)
      if ((v.camera == base_camera.name || v.camera == c.name) &&
          completed.placements[base].count(v.placement) &&
          completed.placements[k].count(v.placement))
        pv.push_back(v);
    const auto pair_init = linear.base_pair_placements.find(c.name);
    const LineBundleResult b = adjustFrom(
        target, input, base_camera.name, {base_camera, c}, pv,
        {{c.name, linear.T_base_cam.at(c.name)}},
        pair_init != linear.base_pair_placements.end() ? pair_init->second : init, options);
    T[c.name] = b.T_base_cam.at(c.name);
    if (b.covariance.count(c.name)) cov[c.name] = b.covariance.at(c.name);
    if (b.covariance_given_intrinsics.count(c.name))
      cov_given[c.name] = b.covariance_given_intrinsics.at(c.name);
    for (const auto& v : b.views) {
      views.push_back(v);
      ssr += v.rms_px * v.rms_px * v.points;
    }
    dof += b.dof;
    for (const auto& p : b.placements) placements[p.placement] = p;
    for (const auto& e : b.budget) rep.budget.push_back(e);
    rep.refined.intrinsics[c.name] = b.refined.intrinsics.at(c.name);
    if (const auto it = b.refined.intrinsics_shift_sigma.find(c.name);
        it != b.refined.intrinsics_shift_sigma.end())
      rep.refined.intrinsics_shift_sigma[c.name] = it->second;
  }
  rep.adjusted = toSolution("L-pairwise", base_camera.name, input.cameras, T, cov, views,
                            dof > 0 ? std::sqrt(ssr / dof) : 0, dof);
  recordConditional(rep.adjusted, cov_given);
  for (const auto& [pl, p] : placements) rep.placements.push_back(p);
}

}  // namespace

std::map<std::string, Pose> posesOf(const ExtrinsicsSolution& solution) {
  std::map<std::string, Pose> m;
  for (const auto& c : solution.cameras) m[c.camera] = c.T_base_cam;
  return m;
}

LineSolveReport solveLineDetailed(const LineSolveInput& input, const LineSolveOptions& options) {
  const BarTarget target(input.target);
  validate(input, target);
  const std::string base_name =
      options.base_camera.empty() ? input.cameras.front().name : options.base_camera;
  size_t base = input.cameras.size();
  for (size_t k = 0; k < input.cameras.size(); ++k)
    if (input.cameras[k].name == base_name) base = k;
  if (base == input.cameras.size())
    throw InputError("method L: base camera " + base_name + " is not in the session");

  const Completed completed = completeViews(target, input, options);
  const LinearChain linear = chainLinear(target, input, base, completed, options);
  const std::vector<BarPlacement> init = initialPlacements(target, completed, linear.T_base_cam);
  LineSolveReport rep;
  rep.linear = linearSolution(target, input, base_name, completed, linear.T_base_cam, init);
  if (options.scheme == LineScheme::Joint) {
    const LineBundleResult b = adjustFrom(target, input, base_name, input.cameras, completed.used,
                                          linear.T_base_cam, init, options);
    rep.adjusted = toSolution("L-bundle", base_name, input.cameras, b.T_base_cam, b.covariance,
                              b.views, b.sigma0_px, b.dof);
    recordConditional(rep.adjusted, b.covariance_given_intrinsics);
    rep.placements = b.placements;
    rep.refined = b.refined;
    rep.budget = b.budget;
    rep.joint_covariance = b.joint_covariance;
  } else {
    solvePairwise(target, input, base, completed, linear, init, options, rep);
  }
  recordInputs(rep);
  return rep;
}

ExtrinsicsSolution solveLine(const LineSolveInput& input, const LineSolveOptions& options) {
  return solveLineDetailed(input, options).adjusted;
}

}  // namespace spancal
