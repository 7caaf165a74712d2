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
      if (d.camera == cc.camera && !d.detection.found)
        why += (why.empty() ? "" : "; ") + std::string("placement ") + std::to_string(d.placement) +
               ": " + d.detection.reason;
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

// The check's camera models (the committed ones, check_inputs.hpp) for detection; a camera the
// session lists but the check has no model of keeps the session's.
CameraModels detectionModels(const Session& s, const std::map<std::string, CameraIntrinsics>& K) {
  CameraModels m = sessionCameraModels(s);
  for (const auto& [name, model] : K) m[name] = model;
  return m;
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

// The rig check tests where the cameras are: a free view (issue 24) tells only its camera's
// intrinsics, so the check reads the placements' images alone.
Session placementsOnly(Session s) {
  s.free_views.clear();
  return s;
}

}  // namespace

double checkCentreSigmaPx(const DetectedView& view) {
  return view.detection.found ? rmsCentreSigmaPx(view.detection.circles) : 0;
}

SessionCheck checkRodSession(const Session& s, const ExtrinsicsSolution& committed,
                             const RigCheckOptions& options) {
  SessionCheck out;
  RodInput input = rodInputFromSession(s);
  std::map<std::string, CameraIntrinsics> K;
  const CheckIntrinsics ci = intrinsicsFor(s, committed, K);
  input.cameras = ci.cameras;
  out.detections =
      detectSession(placementsOnly(s), *makeGridViewDetector(s.grid), detectionModels(s, K));
  input.views = targetViewsOf(s, out.detections);
  std::vector<double> sigma;
  for (const auto& d : out.detections)
    if (d.detection.found) sigma.push_back(checkCentreSigmaPx(d));
  out.method = "R";
  out.check = checkRodRig(input, sigma, committed, options);
  addNotes(out, ci, committed, K);
  explainUnseen(out);
  return out;
}

SessionCheck checkLineSession(const Session& s, const ExtrinsicsSolution& committed,
                              const RigCheckOptions& options) {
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
  out.detections = detectSession(s, *makeBarViewDetector(s.bar), detectionModels(s, K));
  input.views = targetViewsOf(s, out.detections);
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
                     {"found", d.detection.found},
                     {"reason", d.detection.reason},
                     {"circles", d.detection.circles.size()},
                     {"centre_sigma_px", checkCentreSigmaPx(d)}});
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
