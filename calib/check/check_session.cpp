#include "calib/check/check_session.hpp"

#include <cmath>
#include <map>

#include "calib/check/check_inputs.hpp"
#include "calib/check/line_check.hpp"
#include "calib/core/error.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "calib/pipeline/rod_pipeline.hpp"

namespace spancal {

namespace {

// A camera with views, none of them found: say what the detector said.
void explainUnseen(SessionCheck& out) {
  for (auto& cc : out.check.cameras) {
    if (cc.verdict != CheckVerdict::CannotTell || cc.points > 0) continue;
    std::string why;
    for (const auto& d : out.detections)
      if (d.camera == cc.camera && !d.found)
        why += (why.empty() ? "" : "; ") + std::string("placement ") + std::to_string(d.placement) +
               ": " + d.reason;
    if (why.empty()) continue;
    cc.reason = "target not found (" + why + ")";
    cc.message = cc.camera + ": cannot tell (" + cc.reason + ")";
  }
}

// The committed camera models for the check (check_inputs.hpp), by camera name.
CheckIntrinsics intrinsicsFor(const Session& s, const ExtrinsicsSolution& committed,
                              std::map<std::string, CameraIntrinsics>& by_name) {
  std::vector<NamedCamera> given;
  for (const auto& c : s.cameras) given.push_back({c.name, c.intrinsics});
  CheckIntrinsics ci = checkIntrinsics(given, committed);
  for (const auto& c : ci.cameras) by_name[c.name] = c.intrinsics;
  return ci;
}

// A view's camera model (a camera the session does not list: Session::camera names it).
const CameraIntrinsics& modelOf(const Session& s,
                                const std::map<std::string, CameraIntrinsics>& by_name,
                                const std::string& camera) {
  const auto it = by_name.find(camera);
  return it != by_name.end() ? it->second : s.camera(camera).intrinsics;
}

// The intrinsics notes first: they say which model every figure after them was computed with.
// And what the check held of the committed calibration, for its record.
void addNotes(SessionCheck& out, const CheckIntrinsics& ci, const ExtrinsicsSolution& committed,
              const std::map<std::string, CameraIntrinsics>& used) {
  out.check.notes.insert(out.check.notes.begin(), ci.notes.begin(), ci.notes.end());
  std::vector<std::string> unused;
  for (const auto& c : committed.cameras) {
    const auto it = used.find(c.camera);
    const bool committed_model = c.intrinsics.fx > 0 && c.intrinsics.width > 0;
    out.committed_inputs.push_back({c.camera, c.T_base_cam,
                                    it != used.end() ? it->second : c.intrinsics,
                                    !committed_model       ? "check session"
                                    : c.intrinsics_refined ? "refined"
                                                           : "given",
                                    committedChangeCovariance(c, unused)});
  }
}

}  // namespace

SessionCheck checkRodSession(const Session& s, const ExtrinsicsSolution& committed,
                             const RigCheckOptions& options,
                             const CircleGridDetectorOptions& detector) {
  SessionCheck out;
  RodInput input = rodInputFromSession(s);
  std::map<std::string, CameraIntrinsics> K;
  const CheckIntrinsics ci = intrinsicsFor(s, committed, K);
  input.cameras = ci.cameras;
  const CircleGridTarget target(s.grid);
  std::vector<double> sigma;
  for (const auto& placement : s.placements)
    for (const auto& view : placement.views) {
      CircleGridDetectorOptions det = detector;
      det.camera = modelOf(s, K, view.camera);
      const CircleGridDetection d = detectCircleGrid(loadViewImage(s, view), target, det);
      CheckViewDetection rep{placement.index,
                             view.camera,
                             view.image.string(),
                             d.found(),
                             d.reason,
                             static_cast<int>(d.circles.size()),
                             0};
      if (d.found()) {
        double s2 = 0;
        for (const auto& c : d.circles) s2 += c.centre_sigma_px * c.centre_sigma_px;
        rep.centre_sigma_px = std::sqrt(s2 / static_cast<double>(d.circles.size()));
        int group = -1;
        for (size_t g = 0; g < s.rod.groups.size(); ++g)
          if (s.rod.groups[g].name == view.group) group = static_cast<int>(g);
        input.views.push_back({placement.index, view.camera, group, observationsOf(d)});
        sigma.push_back(rep.centre_sigma_px);
      }
      out.detections.push_back(rep);
    }
  out.method = "R";
  out.check = checkRodRig(input, sigma, committed, options);
  addNotes(out, ci, committed, K);
  explainUnseen(out);
  return out;
}

SessionCheck checkLineSession(const Session& s, const ExtrinsicsSolution& committed,
                              const RigCheckOptions& options, const LineDetectorOptions& detector) {
  if (s.method != Method::L)
    throw InputError(s.dir.string() + ": session is for method " + methodName(s.method) +
                     ", not L");
  SessionCheck out;
  LineSolveInput input;
  // The bar at the check's temperature, as the solve takes it (detection: the nominal bar, as
  // the solve's).
  input.target = lineTargetOf(s);
  std::map<std::string, CameraIntrinsics> K;
  const CheckIntrinsics ci = intrinsicsFor(s, committed, K);
  input.cameras = ci.cameras;
  const BarTarget target(s.bar);
  for (const auto& placement : s.placements)
    for (const auto& view : placement.views) {
      CheckViewDetection rep{placement.index, view.camera, view.image.string(), false, "", 0, 0};
      try {
        const LineDetection d =
            detectBar(loadViewImage(s, view), target, modelOf(s, K, view.camera), view.camera,
                      placement.index, detector);
        rep.found = true;
        rep.circles = static_cast<int>(d.view.circles.size());
        double s2 = 0;
        for (const auto& p : d.view.circles) s2 += p.sigma_px * p.sigma_px;
        rep.centre_sigma_px = rep.circles > 0 ? std::sqrt(s2 / rep.circles) : 0;
        input.views.push_back(d.view);
      } catch (const SolveError& e) {
        rep.reason = e.what();  // the detector's refusal: this view is left out
      }
      out.detections.push_back(rep);
    }
  out.method = "L";
  out.check = checkLineRig(input, committed, options);
  addNotes(out, ci, committed, K);
  explainUnseen(out);
  return out;
}

nlohmann::json checkToJson(const SessionCheck& c, const std::string& committed_file,
                           int committed_revision) {
  using nlohmann::json;
  auto vec = [](const auto& v) {
    json a = json::array();
    for (int i = 0; i < v.size(); ++i) a.push_back(v(i));
    return a;
  };
  json cams = json::array();
  for (const auto& cc : c.check.cameras) {
    json j = {{"name", cc.camera},
              {"reference", cc.reference},
              {"verdict", checkVerdictName(cc.verdict)},
              {"message", cc.message},
              {"reason", cc.reason},
              {"views", cc.views},
              {"points", cc.points}};
    if (cc.verdict != CheckVerdict::CannotTell) {
      j["fixed_rms_px"] = cc.fixed_rms_px;
      j["free_rms_px"] = cc.free_rms_px;
      j["detector_sigma_px"] = cc.detector_sigma_px;
      j["fit_tested"] = cc.fit_tested;
      j["fit_sigma_px"] = cc.fit_sigma_px;
      j["fit_dof"] = cc.fit_dof;
      j["fit_reference"] = cc.fit_reference;
      if (cc.fit_tested) {
        j["fit_reference_sigma_px"] = cc.fit_reference_sigma_px;
        j["fit_reference_dof"] = cc.fit_reference_dof;
        j["fit_ratio"] = cc.fit_ratio;
        j["fit_limit"] = cc.fit_limit;
      }
    }
    if (cc.change_determined) {
      j["change_rotation_arcsec"] = vec(cc.change.head<3>() * kRadToArcsec);
      j["change_translation_mm"] = vec(cc.change.tail<3>());
      j["rotation_arcsec"] = cc.rotation_arcsec;
      j["translation_mm"] = cc.translation_mm;
      j["sigma_rotation_arcsec"] = cc.sigma_rotation_arcsec;
      j["sigma_translation_mm"] = cc.sigma_translation_mm;
      j["mahalanobis"] = cc.mahalanobis;
      j["change_dof"] = cc.change_dof;
      j["mahalanobis_limit"] = cc.mahalanobis_limit;
    }
    cams.push_back(j);
  }
  json views = json::array();
  for (const auto& d : c.detections)
    views.push_back({{"placement", d.placement},
                     {"camera", d.camera},
                     {"image", d.image},
                     {"found", d.found},
                     {"reason", d.reason},
                     {"circles", d.circles},
                     {"centre_sigma_px", d.centre_sigma_px}});
  json inputs = json::array();
  for (const auto& in : c.committed_inputs) {
    const CameraIntrinsics& k = in.intrinsics;
    json rows = json::array(), cov = json::array();
    for (int r = 0; r < 4; ++r)
      rows.push_back(vec(Eigen::RowVector4d(in.T_base_cam.matrix().row(r))));
    for (int r = 0; r < 6; ++r)
      cov.push_back(vec(Eigen::Matrix<double, 1, 6>(in.covariance.row(r))));
    inputs.push_back(
        {{"name", in.camera},
         {"T_base_cam", rows},
         {"intrinsics",
          {k.fx, k.fy, k.cx, k.cy, k.skew, k.dist.k1, k.dist.k2, k.dist.p1, k.dist.p2, k.dist.k3}},
         {"intrinsics_source", in.intrinsics_source},
         {"covariance", cov}});
  }
  return {{"format", "spancal-check"},
          {"method", c.method},
          {"format_version", 1},
          {"verdict", checkVerdictName(c.check.verdict)},
          {"summary", c.check.summary},
          {"notes", c.check.notes},
          {"committed_file", committed_file},
          {"committed_revision", committed_revision},
          {"committed_inputs", inputs},
          {"placements", c.check.placements},
          {"tests", c.check.tests},
          {"cameras", cams},
          {"views", views}};
}

}  // namespace spancal
