#include "calib/rod/rod_gate.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "calib/geometry/disc_projection.hpp"
#include "calib/optim/pose_refinement.hpp"

namespace spancal {

namespace {

// Area (px²) of the image of a disc (disc_projection.hpp).
double discArea(const CameraIntrinsics& cam, const Pose& T, const TargetCircle& c) {
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.rotation();
  const Eigen::Vector3d t = T.translation();
  const auto lin = cam.linearArray();
  const auto dist = cam.dist.asArray();
  return discImageArea(lin.data(), dist.data(), R.data(), t.data(), c.centre_target.x(),
                       c.centre_target.y(), c.diameter_mm);
}

CircleGridTargetConfig scaledPlate(CircleGridTargetConfig t, double s) {
  for (double* v : {&t.pitch_x_mm, &t.pitch_y_mm, &t.large_diameter_mm, &t.normal_diameter_mm,
                    &t.small_diameter_mm, &t.plate_margin_mm})
    *v *= s;
  return t;
}

// The image residuals of `sol` with the inputs `in` (as refined), and the imaged sizes against
// the discs of `sizes` (in.target, or the same pitch with other diameters).
ModelFitTally tallyRod(const RodInput& in, const RodSolution& sol,
                       const CircleGridTargetConfig& sizes) {
  const std::vector<TargetView> views = validateRodInput(in);
  const CircleGridTarget target(in.target), sized(sizes);
  std::map<std::string, size_t> index;
  std::vector<std::string> names;
  for (size_t k = 0; k < in.cameras.size(); ++k)
    index[in.cameras[k].name] = k, names.push_back(in.cameras[k].name);
  ModelFitTally t(names);
  for (const auto& v : views) {
    const size_t c = index.at(v.camera);
    const CameraIntrinsics& K = in.cameras[c].intrinsics;
    const Pose T = sol.parameters.T_base_cam[c].inverse() *
                   sol.parameters.T_base_rod.at(v.placement) *
                   Pose(Eigen::Translation3d(in.rod.offset(v.group)));
    for (const auto& ob : v.circles) {
      const double e2 =
          (predictCircleCentre(K, target.circle(ob.id), T, CentreModel::AreaCentroid) -
           ob.centre_px)
              .squaredNorm();
      t.add(c, v.placement, e2, ob.sigma_px, ob.area_px,
            ob.area_px > 0 ? discArea(K, T, sized.circle(ob.id)) : 0);
    }
  }
  // Free views: the plate at scale 1 (their poses absorb the scale; rod_joint_problem.hpp).
  const double unscale = 1 / sol.refined.plate_scale;
  const CircleGridTarget plate(scaledPlate(in.target, unscale)),
      plate_sized(scaledPlate(sizes, unscale));
  for (size_t fi = 0; fi < in.free_views.size() && fi < sol.parameters.T_cam_target_free.size();
       ++fi) {
    const FreeView& f = in.free_views[fi];
    const size_t c = index.at(f.camera);
    const CameraIntrinsics& K = in.cameras[c].intrinsics;
    const Pose& T = sol.parameters.T_cam_target_free[fi];
    for (const auto& ob : f.circles) {
      const double e2 =
          (predictCircleCentre(K, plate.circle(ob.id), T, CentreModel::AreaCentroid) - ob.centre_px)
              .squaredNorm();
      t.addFree(c, static_cast<int>(fi), e2, ob.sigma_px, ob.area_px,
                ob.area_px > 0 ? discArea(K, T, plate_sized.circle(ob.id)) : 0);
    }
  }
  return t;
}

CircleGridTargetConfig withDiametersOf(CircleGridTargetConfig t, const CircleGridTargetConfig& d) {
  t.large_diameter_mm = d.large_diameter_mm;
  t.normal_diameter_mm = d.normal_diameter_mm;
  t.small_diameter_mm = d.small_diameter_mm;
  return t;
}

struct Candidate {
  enum Kind { Offset, Plate, Camera, IntrinsicsSwap, ImageSwap, Drop } kind = Offset;
  size_t a = 0, b = 0;  // group (Offset), camera(s)
  int placement = -1;
  RodInput input;
};

std::vector<CameraIntrinsics> intrinsicsOf(const RodInput& in) {
  std::vector<CameraIntrinsics> k;
  for (const auto& c : in.cameras) k.push_back(c.intrinsics);
  return k;
}

std::vector<Candidate> candidates(const RodInput& given) {
  std::vector<Candidate> out;
  auto add = [&](Candidate::Kind k, size_t a, size_t b = 0, int p = -1) -> RodInput& {
    out.push_back({k, a, b, p, given});
    return out.back().input;
  };
  for (size_t gi = 1; gi < given.rod.group_offsets_mm.size(); ++gi) {
    RodUncertainty& u = add(Candidate::Offset, gi).uncertainty;
    u.group_offset_sigma_mm.resize(given.rod.group_offsets_mm.size(), 0);
    u.group_offset_sigma_mm[gi] = 1000;
  }
  add(Candidate::Plate, 0).uncertainty.plate_scale_sigma = 0.05;
  const size_t nc = given.cameras.size();
  for (size_t k = 0; k < nc; ++k) {
    auto& u = add(Candidate::Camera, k).uncertainty.intrinsics;
    u.resize(nc, IntrinsicsCovariance::Zero());
    u[k] = wideIntrinsicsPrior();
  }
  // Two cameras' intrinsics files exchanged.
  for (const auto& [i, j] : sameSizePairs(intrinsicsOf(given))) {
    RodInput& in = add(Candidate::IntrinsicsSwap, i, j);
    std::swap(in.cameras[i].intrinsics, in.cameras[j].intrinsics);
    if (in.uncertainty.intrinsics.size() == nc)
      std::swap(in.uncertainty.intrinsics[i], in.uncertainty.intrinsics[j]);
  }
  return out;
}

// A misfit in placement p: two of its images exchanged (cameras of one image size, among the
// four whose views there fit worst), or the placement on its own (left out).
std::vector<Candidate> placementCandidates(const RodInput& given, const ModelFitTally& tally,
                                           int p) {
  std::vector<Candidate> out;
  for (const auto& [i, j] : worstViewPairs(tally, p, intrinsicsOf(given))) {
    Candidate c{Candidate::ImageSwap, i, j, p, given};
    TargetView *vi = nullptr, *vj = nullptr;
    for (auto& v : c.input.views)
      if (v.placement == p) {
        if (v.camera == given.cameras[i].name) vi = &v;
        if (v.camera == given.cameras[j].name) vj = &v;
      }
    if (!vi || !vj) continue;
    std::swap(vi->circles, vj->circles);
    out.push_back(c);
  }
  Candidate drop{Candidate::Drop, 0, 0, p, given};
  std::erase_if(drop.input.views, [&](const TargetView& v) { return v.placement == p; });
  out.push_back(drop);
  return out;
}

// A pitch typed wrong with the diameters right: the scale that fits the residuals, and the sizes
// with the diameters as given at it.
GateFinding pitchFinding(const std::string& fit, double scale, double pitch, double at_given,
                         double at_given_pitch) {
  return {"target pitch",
          fit +
              gateFmt(" with a pitch of %.3f mm (%.5f of the %.3f mm given) and ", scale * pitch,
                      scale, pitch) +
              gateFmt("the circle diameters as given: the imaged circles are then %+.2f %% the "
                      "size predicted, %+.2f %% at the given pitch",
                      100 * at_given, 100 * at_given_pitch),
          "pitch_x_mm / pitch_y_mm of the target in session.json (the circle diameters agree "
          "with the images)"};
}

// The imaged sizes off while the residuals fit: the pitch or the diameters? With the plate
// scale freed the rod offsets fix the scene's scale: a pitch typed wrong moves it (and the
// sizes at the given diameters then agree), wrong diameters leave it and the sizes off.
std::optional<GateFinding> diagnoseSizes(const RodInput& given, const RodSolution& sol,
                                         const ModelFitTally& tally, const RodGateOptions& o) {
  Candidate c{Candidate::Plate, 0, 0, -1, given};
  c.input.uncertainty.plate_scale_sigma = 0.05;
  RodSolveOptions so;
  so.covariance = false;
  try {
    const RodSolution s = refineRodJoint(c.input, sol, so);
    const RodInput in = refinedRodInput(c.input, s.refined);
    const double at_given = tallyRod(in, s, withDiametersOf(in.target, given.target)).sizeError();
    const double scale = s.refined.plate_scale;
    const std::string fit = imagesFitSentence(s.extrinsics.sigma0_px, sol.extrinsics.sigma0_px);
    if (std::abs(at_given) <= o.max_size_error)
      return pitchFinding(fit, scale, given.target.pitch_x_mm, at_given, tally.sizeError());
    return GateFinding{
        "target circle diameters",
        gateFmt("the pitch agrees with the rod (the plate scale, freed, stays at %.5f) but the "
                "imaged circles are %+.2f %% the size the given diameters predict",
                scale, 100 * at_given),
        "the circle diameters of the target in session.json (large_diameter_mm, "
        "normal_diameter_mm, small_diameter_mm)"};
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// Re-solves with each candidate and keeps those that let the images fit, residuals and sizes.
std::optional<GateFinding> diagnoseMisfit(const RodInput& given, const RodSolution& sol,
                                          const ModelFitTally& tally, double predicted_px,
                                          const RodGateOptions& o) {
  MisfitPattern where = misfitPattern(tally, o.max_chi2_ratio);
  const bool sizes = tally.haveSizes();
  const double s0_given = sol.extrinsics.sigma0_px;
  RodSolveOptions so;
  so.covariance = false;
  std::vector<CandidateFit> fits;
  std::vector<std::string> residual_only;  // fit the residuals, not the sizes
  // Whether `c` lets the images fit (residuals and sizes); its finding into `fits`.
  auto tryCandidate = [&](const Candidate& c) -> bool {
    try {
      // A changed input far from the solution (images or models exchanged, a placement
      // missing) starts from the closed form; a freed input from the solution.
      const RodSolution s = c.kind == Candidate::Drop || c.kind == Candidate::IntrinsicsSwap ||
                                    c.kind == Candidate::ImageSwap
                                ? solveRodJoint(c.input, so)
                                : refineRodJoint(c.input, sol, so);
      const double s0 = s.extrinsics.sigma0_px;
      if (!(s0 < s0_given && s0 < o.max_chi2_ratio * predicted_px)) return false;
      const RodInput in = refinedRodInput(c.input, s.refined);
      const double size = sizes ? tallyRod(in, s, in.target).sizeError() : 0;
      const std::string fit = imagesFitSentence(s0, s0_given);
      CandidateFit f;
      const bool size_ok = !sizes || std::abs(size) <= o.max_size_error;
      switch (c.kind) {
        case Candidate::Offset: {
          const std::string what = "rod group " + std::to_string(c.a) + " offset";
          const double now = s.refined.group_offsets_mm[c.a];
          if (!size_ok) {
            residual_only.push_back(what + gateFmt(" (%.3f mm)", now));
            return false;
          }
          f.plausibility = std::abs(s.refined.offset_shift_sigma[c.a]);
          f.finding = {what,
                       fit + " only when it is freed: " +
                           gateFmt("%.3f mm instead of the %.3f mm given", now,
                                   given.rod.group_offsets_mm[c.a]),
                       "the pin-group offsets of the rod (offset_mm in session.json)"};
          break;
        }
        case Candidate::Plate: {
          f.plausibility = std::abs(s.refined.plate_scale_shift_sigma);
          const double scale = s.refined.plate_scale, pitch = given.target.pitch_x_mm;
          if (size_ok) {
            f.finding = {"target",
                         fit + " only when it is freed: " +
                             gateFmt("scale %.5f of the given pitch %.3f mm", scale, pitch) +
                             " and diameters together",
                         "pitch_x_mm / pitch_y_mm and the circle diameters in session.json"};
            break;
          }
          // The scale that fits the residuals, with the diameters as given: a pitch typed wrong.
          const double at_given =
              tallyRod(in, s, withDiametersOf(in.target, given.target)).sizeError();
          if (std::abs(at_given) > o.max_size_error) {
            residual_only.push_back("the plate's scale");
            return false;
          }
          f.finding = pitchFinding(fit, scale, pitch, at_given, tally.sizeError());
          break;
        }
        default: {
          if (!size_ok) return false;
          const std::string &a = given.cameras[c.a].name, &b = given.cameras[c.b].name;
          if (c.kind == Candidate::Camera)
            f = cameraFreedFit(a, fit, given.cameras[c.a].intrinsics, s.refined.intrinsics[c.a],
                               s.refined.intrinsics_shift_sigma[c.a]);
          else if (c.kind == Candidate::IntrinsicsSwap)
            f = intrinsicsSwapFit(a, b, fit);
          else if (c.kind == Candidate::ImageSwap)
            f = imageSwapFit(a, b, c.placement, fit);
          else
            f = placementLeftOutFit(c.placement, fit, "rod, plate and cameras");
        }
      }
      f.s0 = s0;
      fits.push_back(f);
      return true;
    } catch (const std::exception&) {
      return false;  // a candidate the data cannot determine explains nothing
    }
  };
  bool any = false;
  for (const auto& c : candidates(given)) any = tryCandidate(c) || any;
  // No input of the scene or a camera explains it: is it one placement? The joint fit spreads
  // such a misfit over every view, so each placement is left out in turn (the worst first;
  // with three or more: two must remain), and where that lets the rest fit, its images are
  // exchanged in pairs.
  if (!any && tally.placements().size() >= 3)
    for (int p : placementsWorstFirst(tally)) {
      const std::vector<Candidate> cs = placementCandidates(given, tally, p);
      if (!tryCandidate(cs.back())) continue;  // the placement left out
      for (size_t k = 0; k + 1 < cs.size(); ++k) tryCandidate(cs[k]);
    }
  return nameCulprit(std::move(fits), residual_only, std::move(where));
}

}  // namespace

RodGate checkRodModelFit(const RodInput& given, const RodSolution& sol, const RodGateOptions& o) {
  RodGate g;
  const RodInput in = refinedRodInput(given, sol.refined);
  ModelFitTally tally = tallyRod(in, sol, in.target);
  const bool have_sigma = tally.summarise(sol.extrinsics.dof, sol.extrinsics.sigma0_px, g);

  // Refined inputs against their priors: the largest shifts first.
  std::vector<std::pair<double, GateFinding>> shifts;
  for (size_t k = 0; k < sol.refined.intrinsics_shift_sigma.size(); ++k) {
    GateFinding f;
    double worst = 0;
    if (intrinsicsShiftFinding(in.cameras[k].name, sol.refined.intrinsics_shift_sigma[k],
                               o.max_shift_sigma, f, worst))
      shifts.push_back({worst, f});
  }
  for (size_t gi = 0; gi < sol.refined.offset_shift_sigma.size(); ++gi) {
    const double sh = sol.refined.offset_shift_sigma[gi];
    if (std::abs(sh) > o.max_shift_sigma)
      shifts.push_back(
          {std::abs(sh),
           {"rod group " + std::to_string(gi) + " offset",
            gateFmt("refined to %.3f mm from %.3f mm given (%+.1fσ)",
                    sol.refined.group_offsets_mm[gi], given.rod.group_offsets_mm[gi], sh),
            "the pin-group offsets of the rod (offset_mm in session.json)"}});
  }
  if (std::abs(sol.refined.plate_scale_shift_sigma) > o.max_shift_sigma)
    shifts.push_back({std::abs(sol.refined.plate_scale_shift_sigma),
                      {"target",
                       gateFmt("plate scale refined to %.6f (%+.1fσ)", sol.refined.plate_scale,
                               sol.refined.plate_scale_shift_sigma),
                       "the target's pitch and circle diameters"}});
  std::stable_sort(shifts.begin(), shifts.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (auto& s : shifts) g.findings.push_back(s.second);

  // Imaged circle sizes: the same error in every camera points at the target, not a camera.
  addSizeFinding(g, tally.sizeError(), o.max_size_error, "target",
                 gateFmt("the given pitch (%.3f mm) and diameters predict at the solved poses",
                         given.target.pitch_x_mm),
                 "pitch_x_mm / pitch_y_mm and the circle diameters of the target in session.json");
  // Residual scale against the detector's own σ.
  if (have_sigma)
    addResidualScaleFindings(
        g, o.max_chi2_ratio,
        "its intrinsics file, the rod offsets and the target (a model that does not fit)");
  // A free view that stands out from its camera's placements: the plate moved during it, or
  // its image is not of this camera.
  if (have_sigma)
    for (size_t fi = 0; fi < given.free_views.size(); ++fi) {
      const FreeView& f = given.free_views[fi];
      size_t c = 0;
      while (in.cameras[c].name != f.camera) ++c;
      const double r = tally.freeViewRatio(c, static_cast<int>(fi));
      if (r > o.max_chi2_ratio)
        g.findings.push_back(
            {"camera " + f.camera + ", free view " + std::to_string(f.index + 1),
             gateFmt("residual scale %.1f× what the detector predicts for its centres", r),
             "that the plate was still during the exposure and the image is of this camera; "
             "leave the view out or take it again"});
    }
  // A misfit: which single input, changed, lets the images fit? That one is named first; the
  // sizes off while the residuals fit: which of pitch and diameters?
  std::optional<GateFinding> named;
  if (o.diagnose && have_sigma && g.sigma0_px > o.max_chi2_ratio * g.predicted_sigma_px)
    named = diagnoseMisfit(given, sol, tally, g.predicted_sigma_px, o);
  else if (o.diagnose && o.max_size_error > 0 && std::abs(g.size_error) > o.max_size_error)
    named = diagnoseSizes(given, sol, tally, o);
  if (named) g.findings.insert(g.findings.begin(), *named);
  g.pass = g.findings.empty();
  return g;
}

}  // namespace spancal
