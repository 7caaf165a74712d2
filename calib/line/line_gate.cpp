#include "calib/line/line_gate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "calib/core/intrinsic_names.hpp"
#include "calib/geometry/disc_projection.hpp"

namespace spancal {

namespace {

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// T_cam_bar of a placement: the display frame (bar direction, n × d, plane normal n) at P_f.
Pose camFromBar(const Pose& T_base_cam, const BarPlacement& p) {
  const Eigen::Vector3d d = p.direction(), n = p.planeNormal();
  Pose T_base_bar = Pose::Identity();
  T_base_bar.linear().col(0) = d;
  T_base_bar.linear().col(1) = n.cross(d);
  T_base_bar.linear().col(2) = n;
  T_base_bar.translation() = p.first;
  return T_base_cam.inverse() * T_base_bar;
}

}  // namespace

std::string LineGate::message() const {
  std::string m;
  for (const auto& f : findings)
    m += (m.empty() ? "" : "\n") + f.what + ": " + f.detail + "; check " + f.check;
  return m;
}

LineGate checkLineModelFit(const LineSolveInput& given, const LineSolveReport& rep,
                           const LineGateOptions& o) {
  LineGate g;
  const LineRefinedInputs& ref = rep.refined;
  // The bar as refined (spacing and diameters at the refined scale).
  BarTargetConfig tc = given.target;
  tc.spacing_mm *= ref.spacing_scale;
  tc.diameter_mm *= ref.spacing_scale;
  tc.marker_diameter_mm *= ref.spacing_scale;
  const BarTarget target(tc);
  std::map<int, const BarPlacement*> placement;
  for (const auto& p : rep.placements) placement[p.placement] = &p;
  const std::map<std::string, Pose> T = posesOf(rep.adjusted);
  struct Acc {
    double chi2 = 0, ssr = 0, size_sum = 0, size_w = 0;
    int n = 0, n_sigma = 0;
  };
  std::map<std::string, Acc> acc;
  for (const auto& c : given.cameras) acc[c.name];
  for (const auto& v : given.views) {
    const auto pit = placement.find(v.placement);
    const auto tit = T.find(v.camera);
    if (pit == placement.end() || tit == T.end() || v.circles.empty()) continue;
    const auto kit = ref.intrinsics.find(v.camera);
    CameraIntrinsics K{};
    for (const auto& c : given.cameras)
      if (c.name == v.camera) K = c.intrinsics;
    if (kit != ref.intrinsics.end()) K = kit->second;
    const auto r = lineViewResiduals(target, K, tit->second, *pit->second, v);
    const Pose Tcb = camFromBar(tit->second, *pit->second);
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = Tcb.rotation();
    const Eigen::Vector3d t = Tcb.translation();
    const auto lin = K.linearArray();
    const auto dist = K.dist.asArray();
    Acc& a = acc[v.camera];
    for (size_t k = 0; k < v.circles.size(); ++k) {
      const CircleObservation& p = v.circles[k];
      const double e2 = r[k].squaredNorm();
      a.ssr += e2;
      ++a.n;
      if (p.sigma_px > 0) {
        a.chi2 += e2 / (p.sigma_px * p.sigma_px);
        ++a.n_sigma;
      }
      if (p.area_px > 0) {
        // |area|: the display's normal faces the camera, so the rim runs clockwise in the image.
        const double pred =
            std::abs(discImageArea(lin.data(), dist.data(), R.data(), t.data(),
                                   target.position(p.id), 0, target.diameter(p.id)));
        if (pred > 0) {
          a.size_sum += p.area_px * (std::sqrt(p.area_px / pred) - 1);
          a.size_w += p.area_px;
        }
      }
    }
  }
  int n_all = 0;
  for (const auto& [name, a] : acc) n_all += a.n;
  const double dof_frac = n_all > 0 ? static_cast<double>(rep.adjusted.dof) / (2.0 * n_all) : 0;
  for (const auto& [name, a] : acc) {
    LineGate::Camera c;
    c.camera = name;
    const double dof_c = 2.0 * a.n * dof_frac;
    c.sigma0_px = dof_c > 0 ? std::sqrt(a.ssr / dof_c) : 0;
    c.chi2_ratio = a.n_sigma == a.n && a.n > 0 && dof_c > 0 ? std::sqrt(a.chi2 / dof_c) : 0;
    c.size_error = a.size_w > 0 ? a.size_sum / a.size_w : 0;
    g.cameras.push_back(c);
  }

  // Refined inputs against their priors.
  for (const auto& [name, sh] : ref.intrinsics_shift_sigma) {
    std::string list;
    for (size_t i = 0; i < 10; ++i)
      if (std::abs(sh[i]) > o.max_shift_sigma)
        list +=
            std::string(list.empty() ? "" : ", ") + kIntrinsicNames[i] + " " + fmt("%+.1fσ", sh[i]);
    if (!list.empty())
      g.findings.push_back({"camera " + name,
                            "the images move its intrinsics far from the given ones (" + list + ")",
                            "that its intrinsics file belongs to this camera and lens (not swapped "
                            "with another camera's, refocused or re-zoomed since)"});
  }
  if (std::abs(ref.spacing_shift_sigma) > o.max_shift_sigma)
    g.findings.push_back(
        {"bar spacing",
         fmt("spacing scale refined to %.6f (%+.1fσ)", ref.spacing_scale, ref.spacing_shift_sigma),
         "the bar's spacing_mm and circle diameters"});
  // Imaged sizes: the same error in every camera points at the bar, not a camera.
  double size_sum = 0, size_w = 0;
  for (const auto& [name, a] : acc) size_sum += a.size_sum, size_w += a.size_w;
  if (o.max_size_error > 0 && size_w > 0 && std::abs(size_sum / size_w) > o.max_size_error)
    g.findings.push_back(
        {"bar spacing",
         fmt("the imaged circles are %+.2f %% the size the given spacing (%.3f mm) and diameters "
             "predict at the solved placements",
             100 * size_sum / size_w, given.target.spacing_mm),
         "spacing_mm of the bar and its circle diameters in session.json"});
  // Residual scale against the detector's own σ.
  for (const auto& c : g.cameras)
    if (c.chi2_ratio > o.max_chi2_ratio)
      g.findings.push_back(
          {"camera " + c.camera,
           fmt("residual scale %.4f px is %.1f× what the detector predicts for its centres",
               c.sigma0_px, c.chi2_ratio),
           "its intrinsics file and the bar (a model that does not fit)"});
  g.pass = g.findings.empty();
  return g;
}

}  // namespace spancal
