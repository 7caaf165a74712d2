#include "calib/line/line_solver.hpp"

#include <cmath>
#include <map>
#include <set>

#include "calib/core/error.hpp"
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

}  // namespace

std::map<std::string, Pose> posesOf(const ExtrinsicsSolution& solution) {
  std::map<std::string, Pose> m;
  for (const auto& c : solution.cameras) m[c.camera] = c.T_base_cam;
  return m;
}

LineSolveReport solveLineDetailed(const LineSolveInput& input, const LineSolveOptions& options) {
  const BarTarget target(input.target);
  validate(input, target);
  const std::string base =
      options.base_camera.empty() ? input.cameras.front().name : options.base_camera;
  std::map<std::string, const CameraIntrinsics*> intr;
  for (const auto& c : input.cameras) intr[c.name] = &c.intrinsics;
  if (!intr.count(base))
    throw InputError("method L: base camera " + base + " is not in the session");

  // Completion of every view.
  std::map<std::string, std::vector<CompletedView>> completed;
  std::vector<TargetView> used;  // views with points (empty views are "not seen")
  for (const auto& v : input.views) {
    if (v.circles.empty()) continue;
    completed[v.camera].push_back(
        completeView(target, *intr[v.camera], v, options.linear.completion));
    used.push_back(v);
  }

  // Linear: each camera against the base, else against a camera already placed.
  std::map<std::string, Pose> T_lin{{base, Pose::Identity()}};
  std::map<std::string, std::vector<BarPlacement>> pair_placements;
  auto common = [&](const std::string& a, const std::string& b) {
    std::set<int> pa, n;
    for (const auto& v : completed[a]) pa.insert(v.placement);
    for (const auto& v : completed[b])
      if (pa.count(v.placement)) n.insert(v.placement);
    return n.size();
  };
  for (bool progress = true; progress;) {
    progress = false;
    for (const auto& c : input.cameras) {
      if (T_lin.count(c.name)) continue;
      // Prefer the base camera, then the placed camera sharing the most placements.
      std::string via;
      size_t best = 1;
      for (const auto& [name, T] : T_lin) {
        const size_t n = common(name, c.name);
        if (n > best || (name == base && n >= 2)) {
          via = name, best = n;
          if (name == base) break;
        }
      }
      if (via.empty()) continue;
      const PairLinearResult r =
          solvePairLinear(target, completed[via], completed[c.name], options.linear);
      T_lin[c.name] = T_lin[via] * r.T_a_b;
      if (via == base) pair_placements[c.name] = r.placements;
      progress = true;
    }
  }
  std::string missing;
  for (const auto& c : input.cameras)
    if (!T_lin.count(c.name)) missing += (missing.empty() ? "" : ", ") + c.name;
  if (!missing.empty())
    throw SolveError("method L: camera(s) " + missing +
                     " share fewer than 2 placements with the base camera " + base +
                     " or any camera linked to it (method L needs at least 2 non-parallel "
                     "placements per pair); place the bar where they see it together");

  // Initial placements from the linear poses.
  const auto by_pl = camerasByPlacement(used);
  std::vector<BarPlacement> init;
  for (const auto& [pl, cams] : by_pl) {
    if (cams.size() < 2) continue;
    std::vector<CompletedView> vs;
    for (const auto& name : cams)
      for (const auto& v : completed[name])
        if (v.placement == pl) vs.push_back(v);
    init.push_back(placementFromViews(target, vs, T_lin));
  }

  LineSolveReport rep;
  {
    std::vector<ViewResidual> views;
    double ssr = 0;
    int obs = 0;
    std::map<int, const BarPlacement*> bp;
    for (const auto& p : init) bp[p.placement] = &p;
    for (const auto& v : used) {
      if (!bp.count(v.placement)) continue;
      const auto r =
          lineViewResiduals(target, *intr[v.camera], T_lin[v.camera], *bp[v.placement], v,
                            false);  // the linear solution's model: projected centres
      ViewResidual vr{v.placement, v.camera, static_cast<int>(r.size()), 0, 0};
      for (const auto& e : r)
        vr.rms_px += e.squaredNorm(), vr.max_px = std::max(vr.max_px, e.norm());
      ssr += vr.rms_px;
      obs += vr.points;
      vr.rms_px = std::sqrt(vr.rms_px / std::max(1, vr.points));
      views.push_back(vr);
    }
    const int dof = 2 * obs - 6 * (static_cast<int>(input.cameras.size()) - 1) -
                    5 * static_cast<int>(init.size());
    rep.linear = toSolution("L-linear", base, input.cameras, T_lin, {}, views,
                            dof > 0 ? std::sqrt(ssr / dof) : 0, dof);
  }

  // With the disc-centroid model, the point model first (a well-conditioned start).
  auto adjust = [&](const std::vector<NamedCamera>& cams, const std::vector<TargetView>& vs,
                    const std::map<std::string, Pose>& T0, const std::vector<BarPlacement>& P0) {
    if (!options.bundle.disc_centroid_model)
      return adjustLine(target, cams, base, vs, T0, P0, options.bundle, input.uncertainty);
    LineBundleOptions point = options.bundle;
    point.disc_centroid_model = false;
    point.covariance = false;
    const LineBundleResult first = adjustLine(target, cams, base, vs, T0, P0, point);
    // Start (and centre the prior of) each display roll facing the cameras that saw it.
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
  };
  if (options.scheme == LineScheme::Joint) {
    const LineBundleResult b = adjust(input.cameras, used, T_lin, init);
    rep.adjusted = toSolution("L-bundle", base, input.cameras, b.T_base_cam, b.covariance, b.views,
                              b.sigma0_px, b.dof);
    recordConditional(rep.adjusted, b.covariance_given_intrinsics);
    rep.placements = b.placements;
    rep.refined = b.refined;
    rep.budget = b.budget;
    rep.joint_covariance = b.joint_covariance;
    recordInputs(rep);
    return rep;
  }
  // Pair-wise to base: each camera with the base camera on their common placements.
  std::map<std::string, Pose> T{{base, Pose::Identity()}};
  std::map<std::string, Eigen::Matrix<double, 6, 6>> cov, cov_given;
  std::vector<ViewResidual> views;
  double ssr = 0;
  int dof = 0;
  std::map<int, BarPlacement> placements;
  for (const auto& c : input.cameras) {
    if (c.name == base) continue;
    if (common(base, c.name) < 2)
      throw SolveError("method L, pair-wise scheme: camera " + c.name + " shares " +
                       std::to_string(common(base, c.name)) +
                       " placement(s) with the base camera " + base +
                       "; at least 2 are needed (or use the joint scheme)");
    std::vector<TargetView> pv;
    std::set<int> both;
    for (const auto& [pl, cams] : by_pl)
      if (cams.count(base) && cams.count(c.name)) both.insert(pl);
    for (const auto& v : used)
      if (both.count(v.placement) && (v.camera == base || v.camera == c.name)) pv.push_back(v);
    const std::vector<NamedCamera> pair{{base, *intr[base]}, c};
    const LineBundleResult b =
        adjust(pair, pv, {{c.name, T_lin[c.name]}},
               pair_placements.count(c.name) ? pair_placements[c.name] : init);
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
  // The base camera's views appear once per pair; sigma0 pools the pairs' own residuals.
  rep.adjusted = toSolution("L-pairwise", base, input.cameras, T, cov, views,
                            dof > 0 ? std::sqrt(ssr / dof) : 0, dof);
  recordConditional(rep.adjusted, cov_given);
  for (const auto& [pl, p] : placements) rep.placements.push_back(p);
  recordInputs(rep);
  return rep;
}

ExtrinsicsSolution solveLine(const LineSolveInput& input, const LineSolveOptions& options) {
  return solveLineDetailed(input, options).adjusted;
}

}  // namespace spancal
