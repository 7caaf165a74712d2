#include "calib/rod/rod_gate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "calib/core/intrinsic_names.hpp"
#include "calib/geometry/disc_projection.hpp"
#include "calib/optim/pose_refinement.hpp"

namespace spancal {

namespace {

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// Area (px²) of the image of a disc at the plate scale `scale` (disc_projection.hpp).
double discImageArea(const CameraIntrinsics& cam, const Pose& T, const TargetCircle& c,
                     double scale) {
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = T.rotation();
  const Eigen::Vector3d t = T.translation();
  const auto lin = cam.linearArray();
  const auto dist = cam.dist.asArray();
  return spancal::discImageArea(lin.data(), dist.data(), R.data(), t.data(),
                                scale * c.centre_target.x(), scale * c.centre_target.y(),
                                scale * c.diameter_mm);
}

// Re-solves with one input at a time freed (a wide prior) and keeps the one that brings the
// residual scale back to the detector's, if any.
std::optional<RodGateFinding> diagnoseMisfit(const RodInput& given, const RodSolution& sol,
                                             double predicted_px, const RodGateOptions& o) {
  struct Candidate {
    std::string what, check;
    RodInput input;
  };
  std::vector<Candidate> cands;
  for (size_t gi = 1; gi < given.rod.group_offsets_mm.size(); ++gi) {
    Candidate c{"rod group " + std::to_string(gi) + " offset",
                "the pin-group offsets of the rod (offset_mm in session.json)", given};
    c.input.uncertainty.group_offset_sigma_mm.resize(given.rod.group_offsets_mm.size(), 0);
    c.input.uncertainty.group_offset_sigma_mm[gi] = 1000;
    cands.push_back(c);
  }
  {
    Candidate c{"target", "pitch_x_mm / pitch_y_mm and the circle diameters in session.json",
                given};
    c.input.uncertainty.plate_scale_sigma = 0.05;
    cands.push_back(c);
  }
  for (size_t k = 0; k < given.cameras.size(); ++k) {
    Candidate c{"camera " + given.cameras[k].name,
                "that its intrinsics file belongs to this camera and lens", given};
    auto& u = c.input.uncertainty.intrinsics;
    u.resize(given.cameras.size(), IntrinsicsCovariance::Zero());
    const double wide[10] = {30, 30, 30, 30, 0, 0.05, 0, 0.01, 0.01, 0};
    for (int i = 0; i < 10; ++i) u[k](i, i) = wide[i] * wide[i];
    cands.push_back(c);
  }
  RodSolveOptions so;
  so.covariance = false;
  // Every candidate that lets the images fit, with how far it had to move in units of its wide
  // prior: a uniform plate scale and a rod offset both scale the whole scene, so they fit
  // equally well (2000 for 2340 mm is a plate at 0.855 of its size to the images); of
  // candidates within 2 % in residual scale the most plausible change (the smallest shift in
  // its wide prior) is named, the other mentioned.
  struct Fit {
    double s0 = 0, shift = 0;
    RodGateFinding finding;
  };
  std::vector<Fit> fits;
  for (const auto& c : cands) {
    try {
      const RodSolution s = refineRodJoint(c.input, sol, so);
      const double s0 = s.extrinsics.sigma0_px;
      if (!(s0 < sol.extrinsics.sigma0_px && s0 < o.max_chi2_ratio * predicted_px)) continue;
      std::string detail =
          fmt("the images fit (residual scale %.4f px, from %.4f px) only when it is freed", s0,
              sol.extrinsics.sigma0_px);
      double shift = 0;
      if (c.what.rfind("rod group", 0) == 0) {
        const size_t gi = static_cast<size_t>(std::stoi(c.what.substr(10)));
        detail += fmt(": %.3f mm instead of the %.3f mm given", s.refined.group_offsets_mm[gi],
                      given.rod.group_offsets_mm[gi]);
        shift = std::abs(s.refined.offset_shift_sigma[gi]);
      } else if (c.what == "target") {
        detail += fmt(": scale %.5f of the given pitch %.3f mm", s.refined.plate_scale,
                      given.target.pitch_x_mm);
        shift = std::abs(s.refined.plate_scale_shift_sigma);
      } else {
        for (const auto& sh : s.refined.intrinsics_shift_sigma)
          for (double v : sh) shift = std::max(shift, std::abs(v));
      }
      fits.push_back({s0, shift, RodGateFinding{c.what, detail, c.check}});
    } catch (const std::exception&) {
      // A candidate the data cannot determine explains nothing.
    }
  }
  if (fits.empty()) return std::nullopt;
  const double best_s0 =
      std::min_element(fits.begin(), fits.end(), [](auto& a, auto& b) { return a.s0 < b.s0; })->s0;
  std::vector<const Fit*> tied;
  for (const auto& f : fits)
    if (f.s0 <= 1.02 * best_s0) tied.push_back(&f);
  std::sort(tied.begin(), tied.end(), [](auto a, auto b) { return a->shift < b->shift; });
  RodGateFinding out = tied.front()->finding;
  for (size_t k = 1; k < tied.size(); ++k) {
    const std::string& d = tied[k]->finding.detail;
    const size_t colon = d.find(": ");
    out.detail += "; the images fit as well with " + tied[k]->finding.what + " freed" +
                  (colon == std::string::npos ? "" : " (" + d.substr(colon + 2) + ")") +
                  fmt(", a less plausible change (%.1f against %.1f of its wide prior)",
                      tied[k]->shift, tied.front()->shift);
  }
  return out;
}

}  // namespace

std::string RodGate::message() const {
  std::string m;
  for (const auto& f : findings)
    m += (m.empty() ? "" : "\n") + f.what + ": " + f.detail + "; check " + f.check;
  return m;
}

RodGate checkRodModelFit(const RodInput& given, const RodSolution& sol, const RodGateOptions& o) {
  RodGate g;
  const RodInput in = refinedRodInput(given, sol.refined);
  const std::vector<TargetView> views = validateRodInput(in);
  const CircleGridTarget target(in.target);
  const double scale = 1;  // `in` carries the refined scale in its target
  std::map<std::string, size_t> cam_index;
  for (size_t k = 0; k < in.cameras.size(); ++k) cam_index[in.cameras[k].name] = k;
  struct Acc {
    double chi2 = 0, ssr = 0, size_sum = 0, size_w = 0;
    int n = 0, n_sigma = 0;
  };
  std::vector<Acc> acc(in.cameras.size());
  for (const auto& v : views) {
    const size_t c = cam_index.at(v.camera);
    const CameraIntrinsics& K = in.cameras[c].intrinsics;
    const Pose T = sol.parameters.T_base_cam[c].inverse() *
                   sol.parameters.T_base_rod.at(v.placement) *
                   Pose(Eigen::Translation3d(in.rod.offset(v.group)));
    for (const auto& ob : v.circles) {
      const TargetCircle& tc = target.circle(ob.id);
      const double e2 =
          (predictCircleCentre(K, tc, T, CentreModel::AreaCentroid) - ob.centre_px).squaredNorm();
      Acc& a = acc[c];
      a.ssr += e2;
      ++a.n;
      if (ob.sigma_px > 0) {
        a.chi2 += e2 / (ob.sigma_px * ob.sigma_px);
        ++a.n_sigma;
      }
      if (ob.area_px > 0) {
        // Linear size ratio, weighted by the circle's area (the large circles' rims are
        // measured more precisely).
        const double pred = discImageArea(K, T, tc, scale);
        if (pred > 0) {
          a.size_sum += ob.area_px * (std::sqrt(ob.area_px / pred) - 1);
          a.size_w += ob.area_px;
        }
      }
    }
  }
  // dof per camera: its share of the whole problem's.
  int n_all = 0;
  double chi2_all = 0, ssr_all = 0;
  int n_sigma_all = 0;
  for (const auto& a : acc)
    n_all += a.n, chi2_all += a.chi2, ssr_all += a.ssr, n_sigma_all += a.n_sigma;
  const double dof_frac = n_all > 0 ? static_cast<double>(sol.extrinsics.dof) / (2.0 * n_all) : 0;
  g.sigma0_px = sol.extrinsics.sigma0_px;
  const bool have_sigma = n_sigma_all == n_all && n_all > 0 && dof_frac > 0;
  if (have_sigma)
    g.predicted_sigma_px = g.sigma0_px / std::sqrt(chi2_all / (2.0 * n_all * dof_frac));
  for (size_t c = 0; c < in.cameras.size(); ++c) {
    const Acc& a = acc[c];
    RodGate::Camera rc;
    rc.camera = in.cameras[c].name;
    const double dof_c = 2.0 * a.n * dof_frac;
    rc.sigma0_px = dof_c > 0 ? std::sqrt(a.ssr / dof_c) : 0;
    rc.chi2_ratio = have_sigma && dof_c > 0 ? std::sqrt(a.chi2 / dof_c) : 0;
    rc.size_error = a.size_w > 0 ? a.size_sum / a.size_w : 0;
    g.cameras.push_back(rc);
  }

  // Refined inputs against their priors: the largest shifts first.
  struct Shift {
    double sigma;
    RodGateFinding f;
  };
  std::vector<Shift> shifts;
  for (size_t k = 0; k < sol.refined.intrinsics_shift_sigma.size(); ++k) {
    const auto& sh = sol.refined.intrinsics_shift_sigma[k];
    std::string list;
    double worst = 0;
    for (size_t i = 0; i < 10; ++i)
      if (std::abs(sh[i]) > o.max_shift_sigma) {
        list +=
            std::string(list.empty() ? "" : ", ") + kIntrinsicNames[i] + " " + fmt("%+.1fσ", sh[i]);
        worst = std::max(worst, std::abs(sh[i]));
      }
    if (!list.empty())
      shifts.push_back({worst,
                        {"camera " + in.cameras[k].name,
                         "the images move its intrinsics far from the given ones (" + list + ")",
                         "that its intrinsics file belongs to this camera and lens (not swapped "
                         "with another camera's, refocused or re-zoomed since)"}});
  }
  for (size_t gi = 0; gi < sol.refined.offset_shift_sigma.size(); ++gi) {
    const double sh = sol.refined.offset_shift_sigma[gi];
    if (std::abs(sh) > o.max_shift_sigma)
      shifts.push_back({std::abs(sh),
                        {"rod group " + std::to_string(gi) + " offset",
                         fmt("refined to %.3f mm from %.3f mm given (%+.1fσ)",
                             sol.refined.group_offsets_mm[gi], given.rod.group_offsets_mm[gi], sh),
                         "the pin-group offsets of the rod (offset_mm in session.json)"}});
  }
  if (std::abs(sol.refined.plate_scale_shift_sigma) > o.max_shift_sigma)
    shifts.push_back({std::abs(sol.refined.plate_scale_shift_sigma),
                      {"target",
                       fmt("plate scale refined to %.6f (%+.1fσ)", sol.refined.plate_scale,
                           sol.refined.plate_scale_shift_sigma),
                       "the target's pitch and circle diameters"}});
  std::sort(shifts.begin(), shifts.end(),
            [](const auto& a, const auto& b) { return a.sigma > b.sigma; });
  for (auto& s : shifts) g.findings.push_back(s.f);

  // Imaged circle sizes: the same error in every camera points at the target, not a camera.
  double size_sum = 0, size_w = 0;
  for (const auto& a : acc) size_sum += a.size_sum, size_w += a.size_w;
  if (size_w > 0 && std::abs(size_sum / size_w) > o.max_size_error)
    g.findings.push_back(
        {"target",
         fmt("the imaged circles are %+.2f %% the size the given pitch (%.3f mm) and diameters "
             "predict at the solved poses",
             100 * size_sum / size_w, given.target.pitch_x_mm),
         "pitch_x_mm / pitch_y_mm and the circle diameters of the target in session.json"});

  // Residual scale against the detector's own σ.
  if (have_sigma) {
    std::vector<const RodGate::Camera*> bad;
    for (const auto& c : g.cameras)
      if (c.chi2_ratio > o.max_chi2_ratio) bad.push_back(&c);
    std::sort(bad.begin(), bad.end(), [](auto a, auto b) { return a->chi2_ratio > b->chi2_ratio; });
    for (const auto* c : bad)
      g.findings.push_back(
          {"camera " + c->camera,
           fmt("residual scale %.4f px is %.1f× what the detector predicts for its centres",
               c->sigma0_px, c->chi2_ratio),
           "its intrinsics file, the rod offsets and the target (a model that does not fit)"});
  }
  // A misfit: which single input, freed, lets the images fit? That one is named first.
  if (have_sigma && g.sigma0_px > o.max_chi2_ratio * g.predicted_sigma_px && o.diagnose)
    if (auto f = diagnoseMisfit(given, sol, g.predicted_sigma_px, o))
      g.findings.insert(g.findings.begin(), *f);
  g.pass = g.findings.empty();
  return g;
}

}  // namespace spancal
