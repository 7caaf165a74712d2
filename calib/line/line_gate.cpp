#include "calib/line/line_gate.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

namespace spancal {

namespace {

// The cameras in the input's (the session's) order: the tally's indices.
struct CameraOrder {
  std::vector<std::string> names;
  std::map<std::string, size_t> index;
  std::vector<CameraIntrinsics> given;
  explicit CameraOrder(const LineSolveInput& in) {
    for (const auto& c : in.cameras)
      index[c.name] = names.size(), names.push_back(c.name), given.push_back(c.intrinsics);
  }
};

// One view as solved: its camera (tally index), the camera's intrinsics as refined and pose,
// and its placement.
struct SolvedView {
  size_t camera = 0;
  const TargetView* view = nullptr;
  CameraIntrinsics K;
  Pose T_base_cam;
  const BarPlacement* placement = nullptr;
};

std::vector<SolvedView> solvedViews(const LineSolveInput& given, const LineSolveReport& rep,
                                    const CameraOrder& cams) {
  std::map<int, const BarPlacement*> placement;
  for (const auto& p : rep.placements) placement[p.placement] = &p;
  const std::map<std::string, Pose> T = posesOf(rep.adjusted);
  std::vector<SolvedView> out;
  for (const auto& v : given.views) {
    const auto pit = placement.find(v.placement);
    const auto tit = T.find(v.camera);
    const auto iit = cams.index.find(v.camera);
    if (pit == placement.end() || tit == T.end() || iit == cams.index.end() || v.circles.empty())
      continue;
    SolvedView s{iit->second, &v, cams.given[iit->second], tit->second, pit->second};
    if (const auto kit = rep.refined.intrinsics.find(v.camera); kit != rep.refined.intrinsics.end())
      s.K = kit->second;
    out.push_back(s);
  }
  return out;
}

// The bar as refined (spacing and diameters at the refined scale).
BarTarget refinedTarget(const LineSolveInput& given, const LineSolveReport& rep) {
  BarTargetConfig tc = given.target;
  tc.spacing_mm *= rep.refined.spacing_scale;
  tc.diameter_mm *= rep.refined.spacing_scale;
  tc.marker_diameter_mm *= rep.refined.spacing_scale;
  return BarTarget(tc);
}

// The imaged size of one circle against the given one, along the bar: the roll of the display
// about the bar does not foreshorten it. The adjustment's roll comes from the centroids'
// perspective bias (~0.01 px) and is weakly determined; the areas at it were off by up to
// +5.9 % on correct sessions (docs/accuracy.md), and two cameras side by side along the bar see
// a roll change alike, so the areas cannot fix it either. The image of a disc of radius ρ has
// area A = π ρ² |a × b| and moments N = (ρ²/4)(a aᵀ + b bᵀ), a and b the images of unit steps
// along the bar and across it on the display (px/mm): a is known from the solved bar and
// camera, b depends on the roll. The blob's moments are M = N + σ²I (the blur): det N =
// (A/4π)² gives σ², and N − (ρ²/4) a aᵀ has rank one: ρ² = 4 det N / aᵀ adj(N) a.
// Returns imaged ρ / given ρ, or nullopt without moments (or with a degenerate view).
std::optional<double> alongBarScale(const BarTarget& target, const SolvedView& s,
                                    const CircleObservation& o) {
  const Eigen::Matrix2d& M = o.moments_px;
  if (!(M.trace() > 0 && o.area_px > 0)) return std::nullopt;
  const double detN = std::pow(o.area_px / (4 * M_PI), 2);
  const double disc = M.trace() * M.trace() - 4 * (M.determinant() - detN);
  if (!(disc >= 0)) return std::nullopt;
  const double blur2 = 0.5 * (M.trace() - std::sqrt(disc));
  const Eigen::Matrix2d N = M - blur2 * Eigen::Matrix2d::Identity();
  const Pose T_cam_base = s.T_base_cam.inverse();
  const Eigen::Vector3d P = T_cam_base * s.placement->point(target.position(o.id));
  const Eigen::Vector3d d = T_cam_base.linear() * s.placement->direction();
  const double r = 0.5 * target.diameter(o.id);
  const Eigen::Vector2d a = (s.K.project(P + r * d) - s.K.project(P - r * d)) / (2 * r);
  const double q = a.x() * a.x() * N(1, 1) - 2 * a.x() * a.y() * N(0, 1) + a.y() * a.y() * N(0, 0);
  if (!(detN > 0 && q > 0)) return std::nullopt;
  return std::sqrt(4 * detN / q) / r;
}

// The imaged sizes along the bar, per circle, and their area-weighted means: the normal
// circles, the markers (same display, same view: their ratio is free of any pose) and the
// scatter of the placements' means.
struct SizeFit {
  std::map<const CircleObservation*, double> scale;  // imaged / given, along the bar
  double normal = 0, marker = 0;                     // mean − 1, area-weighted
  bool have_normal = false, have_marker = false;
  // The standard error of the mean from its scatter over the placements: a limit the size error
  // must pass too (3 of them) where the images say less than max_size_error.
  double standard_error = 0;
  double limit(double limit) const { return std::max(limit, 3 * standard_error); }
};

SizeFit fitSizes(const BarTarget& target, const std::vector<SolvedView>& views,
                 double min_size_px) {
  SizeFit f;
  double sn = 0, wn = 0, sm = 0, wm = 0;
  std::map<int, std::pair<double, double>> level;  // per placement: Σ w ln k, Σ w
  for (const auto& v : views)
    for (const auto& o : v.view->circles) {
      if (!(o.area_px > M_PI / 4 * min_size_px * min_size_px)) continue;
      const auto k = alongBarScale(target, v, o);
      if (!k) continue;
      f.scale[&o] = *k;
      const double e = std::log(*k);
      (target.isMarker(o.id) ? sm : sn) += o.area_px * e;
      (target.isMarker(o.id) ? wm : wn) += o.area_px;
      auto& l = level[v.placement->placement];
      l.first += o.area_px * e, l.second += o.area_px;
    }
  if (level.size() >= 2) {
    const double mean = (sn + sm) / (wn + wm);
    double ss = 0;
    for (const auto& [p, l] : level) ss += std::pow(l.first / l.second - mean, 2);
    const double n = static_cast<double>(level.size());
    f.standard_error = std::sqrt(ss / (n * (n - 1)));
  }
  f.have_normal = wn > 0, f.have_marker = wm > 0;
  if (wn > 0) f.normal = std::exp(sn / wn) - 1;
  if (wm > 0) f.marker = std::exp(sm / wm) - 1;
  return f;
}

// The residuals and the imaged sizes (along the bar) per camera and placement.
ModelFitTally tallyLine(const BarTarget& target, const std::vector<SolvedView>& views,
                        const SizeFit& sizes, const std::vector<std::string>& names) {
  ModelFitTally tally(names);
  for (const auto& s : views) {
    const auto r = lineViewResiduals(target, s.K, s.T_base_cam, *s.placement, *s.view);
    for (size_t k = 0; k < s.view->circles.size(); ++k) {
      const CircleObservation& o = s.view->circles[k];
      // The tally takes areas: the observed one, and the one a circle of the given size along
      // the bar would have (the linear ratio k).
      const auto it = sizes.scale.find(&o);
      const double pred = it != sizes.scale.end() ? o.area_px / (it->second * it->second) : 0;
      tally.add(s.camera, s.placement->placement, r[k].squaredNorm(), o.sigma_px, o.area_px, pred);
    }
  }
  return tally;
}

// A solution's residual scale and imaged size error (along the bar).
struct Solved {
  double s0 = 0, size_error = 0, size_standard_error = 0;
  bool have_sizes = false;
};

Solved assess(const LineSolveInput& in, const LineSolveReport& rep, double min_size_px) {
  const CameraOrder cams(in);
  const BarTarget target = refinedTarget(in, rep);
  const std::vector<SolvedView> views = solvedViews(in, rep, cams);
  const SizeFit f = fitSizes(target, views, min_size_px);
  const ModelFitTally t = tallyLine(target, views, f, cams.names);
  return {rep.adjusted.sigma0_px, t.sizeError(), f.standard_error, t.haveSizes()};
}

// The imaged sizes off while the residuals fit. The bar's spacing is the only length in the
// scene (a uniform scale: the residuals cannot show it), so the sizes tell that the circles'
// diameters and the spacing disagree, not which of them is wrong. What tells more: the markers
// and the normal circles. A spacing typed wrong puts both off by the same factor; a diameter typed
// wrong only its own kind. Both off alike needs the spacing (one number) or both diameters off
// by the same factor (two numbers): the spacing is named, and the other said plainly.
GateFinding diagnoseSizes(const LineSolveInput& given, const SizeFit& f, double mean,
                          double limit) {
  const BarTargetConfig& b = given.target;

  if (f.have_normal && f.have_marker && std::abs(f.normal - f.marker) > limit) {
    const bool normal_off = std::abs(f.normal) > std::abs(f.marker);
    const double e = normal_off ? f.normal : f.marker, other = normal_off ? f.marker : f.normal;
    const double d = normal_off ? b.diameter_mm : b.marker_diameter_mm;
    return {normal_off ? "bar circle diameter" : "bar marker diameter",
            std::string(normal_off ? "the normal circles" : "the marker circles") +
                gateFmt(" are imaged %+.2f %% the size the given diameter (%.3f mm) predicts, ",
                        100 * e, d) +
                gateFmt("the other circles %+.2f %%: a diameter of %.3f mm fits", 100 * other,
                        d * (1 + e)),
            normal_off ? "diameter_mm of the bar in session.json"
                       : "marker_diameter_mm of the bar in session.json"};
  }
  const double e = f.have_normal ? f.normal : f.marker;
  std::string detail =
      gateFmt(
          "the imaged circles are %+.2f %% (±%.2f %%) the size the given spacing (%.3f mm) "
          "and diameters predict at the solved placements, along the bar",
          100 * mean, 100 * f.standard_error, b.spacing_mm) +
      gateFmt(": a spacing of %.3f mm fits them with the diameters as given",
              b.spacing_mm / (1 + e));
  if (f.have_normal && f.have_marker)
    detail += gateFmt(
                  "; the normal and the marker circles agree (%+.2f %%, %+.2f %%), so both "
                  "diameters would have to be off by the same factor: ",
                  100 * f.normal, 100 * f.marker) +
              gateFmt(
                  "the images fit as well with diameters of %.3f and %.3f mm and the spacing "
                  "as given, they cannot tell the two apart",
                  b.diameter_mm * (1 + e), b.marker_diameter_mm * (1 + e));
  else
    detail += std::string("; only the ") + (f.have_marker ? "marker" : "normal") +
              " circles are imaged large enough to measure" +
              gateFmt(
                  ", so the images fit as well with their diameter %+.2f %% and the spacing "
                  "as given: they cannot tell the two apart",
                  100 * e);
  return {"bar spacing", detail,
          "spacing_mm of the bar in session.json, then its diameter_mm and marker_diameter_mm"};
}

// Re-solves with each candidate (a camera's intrinsics freed, two cameras' intrinsics exchanged;
// when none fits, each placement left out, the worst first, and its images exchanged in pairs)
// and names the one that lets the images fit, residuals and sizes (the shared core's naming).
std::optional<GateFinding> diagnoseMisfit(const LineSolveInput& given, const LineSolveReport& rep,
                                          const ModelFitTally& tally, const CameraOrder& cams,
                                          double predicted_px, const LineGateOptions& o) {
  LineSolveOptions so = o.solver;
  so.bundle.covariance = false;
  const double s0_given = rep.adjusted.sigma0_px;
  const bool sizes = o.max_size_error > 0 && tally.haveSizes();
  std::vector<CandidateFit> fits;
  std::vector<std::string> residual_only;
  // The re-solve with `in`; the fit's sentence when its residuals and sizes fit.
  auto fitsWith = [&](const LineSolveInput& in, const std::string& what,
                      LineSolveReport* out = nullptr) -> std::optional<std::string> {
    try {
      const LineSolveReport r = solveLineDetailed(in, so);
      const Solved s = assess(in, r, o.min_size_px);
      // Under the limit and well under the given fit (a misfit found by the priors alone may be
      // under the limit already: any freed camera lowers it a little).
      if (!(s.s0 < 0.8 * s0_given && s.s0 < o.max_chi2_ratio * predicted_px)) return std::nullopt;
      if (sizes && std::abs(s.size_error) > std::max(o.max_size_error, 3 * s.size_standard_error)) {
        residual_only.push_back(what);
        return std::nullopt;
      }
      if (out) *out = r;
      return imagesFitSentence(s.s0, s0_given);
    } catch (const std::exception&) {
      return std::nullopt;  // a candidate the data cannot determine explains nothing
    }
  };
  for (size_t k = 0; k < cams.names.size(); ++k) {
    LineSolveInput in = given;
    const std::string& name = cams.names[k];
    in.uncertainty.intrinsics[name] = wideIntrinsicsPrior();
    LineSolveReport r;
    if (const auto fit = fitsWith(in, "camera " + name + "'s intrinsics", &r))
      fits.push_back(cameraFreedFit(name, *fit, cams.given[k], r.refined.intrinsics.at(name),
                                    r.refined.intrinsics_shift_sigma.at(name)));
  }
  for (const auto& [i, j] : sameSizePairs(cams.given)) {
    LineSolveInput in = given;
    const std::string &a = cams.names[i], &b = cams.names[j];
    std::swap(in.cameras[i].intrinsics, in.cameras[j].intrinsics);
    auto& u = in.uncertainty.intrinsics;
    const auto ua = u.find(a), ub = u.find(b);
    if (ua != u.end() && ub != u.end()) std::swap(ua->second, ub->second);
    if (const auto fit = fitsWith(in, "the intrinsics of " + a + " and " + b + " exchanged"))
      fits.push_back(intrinsicsSwapFit(a, b, *fit));
  }
  // One placement whose views do not fit the others: the joint fit spreads its misfit over
  // every view, so each is left out in turn (two must remain) and, where that lets the rest
  // fit, its images are exchanged in pairs.
  if (fits.empty() && tally.placements().size() >= 3)
    for (int p : placementsWorstFirst(tally)) {
      LineSolveInput in = given;
      std::erase_if(in.views, [&](const TargetView& v) { return v.placement == p; });
      const auto left_out = fitsWith(in, "placement " + std::to_string(p + 1) + " left out");
      if (!left_out) continue;
      fits.push_back(placementLeftOutFit(p, *left_out, "bar and cameras"));
      for (const auto& [i, j] : worstViewPairs(tally, p, cams.given)) {
        LineSolveInput sw = given;
        TargetView *vi = nullptr, *vj = nullptr;
        for (auto& v : sw.views)
          if (v.placement == p) {
            if (v.camera == cams.names[i]) vi = &v;
            if (v.camera == cams.names[j]) vj = &v;
          }
        if (!vi || !vj) continue;
        std::swap(vi->circles, vj->circles);
        if (const auto fit = fitsWith(sw, "the images exchanged"))
          fits.push_back(imageSwapFit(cams.names[i], cams.names[j], p, *fit));
      }
    }
  // Each input that fits the residuals but not the sizes is said once.
  std::sort(residual_only.begin(), residual_only.end());
  residual_only.erase(std::unique(residual_only.begin(), residual_only.end()), residual_only.end());
  return nameCulprit(std::move(fits), residual_only, misfitPattern(tally, o.max_chi2_ratio));
}

}  // namespace

LineGate checkLineModelFit(const LineSolveInput& given, const LineSolveReport& rep,
                           const LineGateOptions& o) {
  LineGate g;
  const LineRefinedInputs& ref = rep.refined;
  const CameraOrder cams(given);
  const BarTarget target = refinedTarget(given, rep);
  const std::vector<SolvedView> views = solvedViews(given, rep, cams);
  const SizeFit sizes = fitSizes(target, views, o.min_size_px);
  ModelFitTally tally = tallyLine(target, views, sizes, cams.names);
  const bool have_sigma = tally.summarise(rep.adjusted.dof, rep.adjusted.sigma0_px, g);

  // Refined inputs against their priors.
  bool shifted = false;
  for (const auto& [name, sh] : ref.intrinsics_shift_sigma) {
    GateFinding f;
    double worst = 0;
    if (intrinsicsShiftFinding(name, sh, o.max_shift_sigma, f, worst))
      g.findings.push_back(f), shifted = true;
  }
  if (std::abs(ref.spacing_shift_sigma) > o.max_shift_sigma)
    g.findings.push_back({"bar spacing",
                          gateFmt("spacing scale refined to %.6f (%+.1fσ)", ref.spacing_scale,
                                  ref.spacing_shift_sigma),
                          "the bar's spacing_mm and circle diameters"});
  // Imaged sizes: the same error in every camera points at the bar, not a camera.
  const double size_limit = o.max_size_error > 0 ? sizes.limit(o.max_size_error) : 0;
  addSizeFinding(g, tally.sizeError(), size_limit, "bar spacing",
                 gateFmt("the given spacing (%.3f mm) and diameters predict at the solved "
                         "placements, along the bar (±%.2f %% over the placements)",
                         given.target.spacing_mm, 100 * sizes.standard_error),
                 "spacing_mm of the bar and its circle diameters in session.json");
  // Residual scale against the detector's own σ.
  if (have_sigma)
    addResidualScaleFindings(g, o.max_chi2_ratio,
                             "its intrinsics file and the bar (a model that does not fit)");
  // A misfit (in the residuals, or intrinsics the images pull far from their priors: a focal
  // length 2 % off may leave 2× in the residuals, the rest absorbed by the distortion): which
  // single input, changed, lets the images fit? That one is named first, with where the misfit
  // sits; the sizes off while the residuals fit: the spacing or the diameters?
  std::optional<GateFinding> named;
  const bool misfit =
      have_sigma && (g.sigma0_px > o.max_chi2_ratio * g.predicted_sigma_px || shifted);
  if (o.diagnose && misfit)
    named = diagnoseMisfit(given, rep, tally, cams, g.predicted_sigma_px, o);
  else if (o.diagnose && size_limit > 0 && std::abs(g.size_error) > size_limit)
    named = diagnoseSizes(given, sizes, g.size_error, size_limit);
  if (named) g.findings.insert(g.findings.begin(), *named);
  g.pass = g.findings.empty();
  return g;
}

}  // namespace spancal
