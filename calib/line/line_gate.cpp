#include "calib/line/line_gate.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "calib/geometry/disc_projection.hpp"

namespace spancal {

namespace {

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
  // The cameras in name order (as the report lists them).
  std::map<std::string, size_t> index;
  for (const auto& c : given.cameras) index[c.name];
  std::vector<std::string> names;
  for (auto& [name, k] : index) k = names.size(), names.push_back(name);
  ModelFitTally tally(names);
  for (const auto& v : given.views) {
    const auto pit = placement.find(v.placement);
    const auto tit = T.find(v.camera);
    const auto iit = index.find(v.camera);
    if (pit == placement.end() || tit == T.end() || iit == index.end() || v.circles.empty())
      continue;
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
    for (size_t k = 0; k < v.circles.size(); ++k) {
      const CircleObservation& p = v.circles[k];
      // |area|: the display's normal faces the camera, so the rim runs clockwise in the image.
      const double pred =
          p.area_px > 0 ? std::abs(discImageArea(lin.data(), dist.data(), R.data(), t.data(),
                                                 target.position(p.id), 0, target.diameter(p.id)))
                        : 0;
      tally.add(iit->second, v.placement, r[k].squaredNorm(), p.sigma_px, p.area_px, pred);
    }
  }
  tally.summarise(rep.adjusted.dof, rep.adjusted.sigma0_px, g);

  // Refined inputs against their priors.
  for (const auto& [name, sh] : ref.intrinsics_shift_sigma) {
    GateFinding f;
    double worst = 0;
    if (intrinsicsShiftFinding(name, sh, o.max_shift_sigma, f, worst)) g.findings.push_back(f);
  }
  if (std::abs(ref.spacing_shift_sigma) > o.max_shift_sigma)
    g.findings.push_back({"bar spacing",
                          gateFmt("spacing scale refined to %.6f (%+.1fσ)", ref.spacing_scale,
                                  ref.spacing_shift_sigma),
                          "the bar's spacing_mm and circle diameters"});
  // Imaged sizes: the same error in every camera points at the bar, not a camera.
  addSizeFinding(g, tally.sizeError(), o.max_size_error, "bar spacing",
                 gateFmt("the given spacing (%.3f mm) and diameters predict at the solved "
                         "placements",
                         given.target.spacing_mm),
                 "spacing_mm of the bar and its circle diameters in session.json");
  // Residual scale against the detector's own σ, and where the misfit sits (one camera in every
  // placement: its own model; two: two models exchanged; one placement: its images).
  const size_t before = g.findings.size();
  addResidualScaleFindings(g, o.max_chi2_ratio,
                           "its intrinsics file and the bar (a model that does not fit)");
  if (g.findings.size() > before)
    g.findings[before].detail +=
        "; the misfit sits " + misfitPattern(tally, o.max_chi2_ratio).where;
  g.pass = g.findings.empty();
  return g;
}

}  // namespace spancal
