#include "calib/io/extrinsics_file.hpp"

#include <chrono>
#include <ctime>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <array>
#include <cmath>

#include "calib/core/error.hpp"
#include "calib/core/intrinsic_names.hpp"
#include "calib/core/residual_scale.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/camera_model_file.hpp"
#include "calib/io/json_file.hpp"
#include "spancal_version.hpp"

namespace spancal {

namespace {

nlohmann::json vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json matrixRows(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

Eigen::Vector3d rotationVector(const Pose& T) {
  const Eigen::AngleAxisd aa(T.rotation());
  return aa.axis() * aa.angle();
}

// The camera's intrinsics as refined, their shift in prior σ and covariance (issue 12).
nlohmann::json refinedIntrinsicsJson(const CameraExtrinsics& c) {
  const auto lin = c.intrinsics.linearArray();
  const auto dist = c.intrinsics.dist.asArray();
  nlohmann::json values, shift;
  for (size_t i = 0; i < 10; ++i) {
    values[kIntrinsicNames[i]] = i < 5 ? lin[i] : dist[i - 5];
    shift[kIntrinsicNames[i]] = c.intrinsics_shift_sigma[i];
  }
  return {{"values", values},
          {"shift_sigma", shift},
          {"covariance", matrixRows(c.intrinsics_covariance)},
          {"image_width", c.intrinsics.width},
          {"image_height", c.intrinsics.height}};
}

// The intrinsics the extrinsics were solved with (refined or as given): what a reader must pair
// them with. Absent when the solver left none (a closed-form result without its inputs).
bool hasIntrinsics(const CameraExtrinsics& c) {
  return c.intrinsics.fx > 0 && c.intrinsics.width > 0;
}

nlohmann::json intrinsicsJson(const CameraExtrinsics& c) {
  const CameraIntrinsics& k = c.intrinsics;
  return {{"source", intrinsicsSource(c)},
          {"camera_matrix", {{k.fx, k.skew, k.cx}, {0.0, k.fy, k.cy}, {0.0, 0.0, 1.0}}},
          {"distortion_coefficients", {k.dist.k1, k.dist.k2, k.dist.p1, k.dist.p2, k.dist.k3}},
          {"image_width", k.width},
          {"image_height", k.height}};
}

nlohmann::json budgetJson(const ErrorBudget& b) {
  auto part = [](double arcsec, double mm) {
    return nlohmann::json{{"rotation_arcsec", arcsec}, {"translation_mm", mm}};
  };
  return {{"detection_noise", part(b.noise_arcsec, b.noise_mm)},
          {"intrinsics", part(b.intrinsics_arcsec, b.intrinsics_mm)},
          {"rod", part(b.rod_arcsec, b.rod_mm)},
          {"target", part(b.target_arcsec, b.target_mm)},
          {"total", part(b.total_arcsec, b.total_mm)}};
}

template <int N>
void readMatrix(const JsonNode& m, Eigen::Matrix<double, N, N>& out) {
  const std::string shape = std::to_string(N) + "x" + std::to_string(N);
  if (m.size() != N) m.fail("expected a " + shape + " matrix");
  for (size_t r = 0; r < N; ++r) {
    const JsonNode row = m.at(r);
    if (row.size() != N) row.fail("expected " + std::to_string(N) + " numbers");
    for (size_t k = 0; k < N; ++k)
      out(static_cast<int>(r), static_cast<int>(k)) = row.at(k).number();
  }
}

// refinedIntrinsicsJson read back.
void readRefinedIntrinsics(const JsonNode& j, CameraExtrinsics& e) {
  const JsonNode values = j.at("values");
  std::array<double, 10> v{};
  for (size_t i = 0; i < 10; ++i) v[i] = values.at(kIntrinsicNames[i]).number();
  CameraIntrinsics& K = e.intrinsics;
  K.fx = v[0], K.fy = v[1], K.cx = v[2], K.cy = v[3], K.skew = v[4];
  K.dist = Distortion::fromArray(v.data() + 5);
  K.width = j.at("image_width").integer();
  K.height = j.at("image_height").integer();
  try {
    K.validate("refined intrinsics");
  } catch (const InputError& err) {
    values.fail(err.what());
  }
  if (j.has("shift_sigma")) {
    const JsonNode sh = j.at("shift_sigma");
    for (size_t i = 0; i < 10; ++i)
      e.intrinsics_shift_sigma[i] = sh.numberOr(kIntrinsicNames[i], 0);
  }
  if (j.has("covariance")) readMatrix(j.at("covariance"), e.intrinsics_covariance);
  e.intrinsics_refined = true;
}

}  // namespace

std::string writtenBy() { return std::string("spancal ") + kVersion; }

std::string utcNowIso8601() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// The solution with each camera's residual scale filled from its views where it has them
// (calib/core/residual_scale.hpp); a solution read back from a file keeps the file's figures.
ExtrinsicsSolution withResidualScales(const ExtrinsicsSolution& s) {
  ExtrinsicsSolution w = s;
  if (!w.views.empty()) setCameraResidualScales(w);
  return w;
}

nlohmann::json extrinsicsToJson(const ExtrinsicsSolution& solution,
                                const ExtrinsicsMetadata& meta) {
  const ExtrinsicsSolution s = withResidualScales(solution);
  nlohmann::json j;
  j["format"] = "spancal-extrinsics";
  j["version"] = kExtrinsicsFormatVersion;
  j["revision"] = meta.revision;
  j["created"] = meta.created;
  j["session_id"] = meta.session_id;
  j["written_by"] = writtenBy();
  j["method"] = s.method;
  j["base_camera"] = s.base_camera;
  j["sigma0_px"] = s.sigma0_px;
  j["dof"] = s.dof;
  j["cameras"] = nlohmann::json::array();
  for (const auto& c : s.cameras) {
    j["cameras"].push_back({{"name", c.camera},
                            {"T_base_cam", matrixRows(c.T_base_cam.matrix())},
                            {"rotation_vector_rad", vec3(rotationVector(c.T_base_cam))},
                            {"translation_mm", vec3(c.T_base_cam.translation())},
                            {"sigma_rotation_arcsec", vec3(c.sigma_rotation_arcsec)},
                            {"sigma_translation_mm", vec3(c.sigma_translation_mm)},
                            {"covariance", matrixRows(c.covariance)},
                            {"points", c.points},
                            {"rms_px", c.rms_px}});
    if (hasIntrinsics(c)) j["cameras"].back()["intrinsics"] = intrinsicsJson(c);
    if (c.intrinsics_refined) j["cameras"].back()["refined_intrinsics"] = refinedIntrinsicsJson(c);
    if (c.has_covariance_given_intrinsics)  // what the rig check tests against (docs/check.md)
      j["cameras"].back()["covariance_given_intrinsics"] =
          matrixRows(c.covariance_given_intrinsics);
    if (c.has_budget) j["cameras"].back()["error_budget"] = budgetJson(c.budget);
    if (c.residual_dof > 0) {
      j["cameras"].back()["residual_sigma_px"] = c.residual_sigma_px;
      j["cameras"].back()["residual_dof"] = c.residual_dof;
    }
  }
  j["views"] = nlohmann::json::array();
  for (const auto& v : s.views)
    j["views"].push_back({{"placement", v.placement},
                          {"camera", v.camera},
                          {"points", v.points},
                          {"rms_px", v.rms_px},
                          {"max_px", v.max_px}});
  return j;
}

std::string extrinsicsToYaml(const ExtrinsicsSolution& solution, const ExtrinsicsMetadata& meta) {
  const ExtrinsicsSolution s = withResidualScales(solution);
  cv::FileStorage fs("extrinsics.yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "format"
     << "spancal-extrinsics"
     << "version" << kExtrinsicsFormatVersion;
  fs << "revision" << meta.revision << "created" << meta.created << "session_id" << meta.session_id
     << "written_by" << writtenBy();
  fs << "method" << s.method << "base_camera" << s.base_camera << "sigma0_px" << s.sigma0_px
     << "dof" << s.dof;
  fs << "cameras"
     << "[";
  for (const auto& c : s.cameras) {
    cv::Mat T, cov, sr, st;
    cv::eigen2cv(Eigen::Matrix4d(c.T_base_cam.matrix()), T);
    cv::eigen2cv(c.covariance, cov);
    cv::eigen2cv(c.sigma_rotation_arcsec, sr);
    cv::eigen2cv(c.sigma_translation_mm, st);
    fs << "{"
       << "name" << c.camera << "T_base_cam" << T << "sigma_rotation_arcsec" << sr
       << "sigma_translation_mm" << st << "covariance" << cov << "points" << c.points << "rms_px"
       << c.rms_px;
    if (c.residual_dof > 0)
      fs << "residual_sigma_px" << c.residual_sigma_px << "residual_dof" << c.residual_dof;
    if (hasIntrinsics(c)) {
      const CameraIntrinsics& k = c.intrinsics;
      const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, k.skew, k.cx, 0, k.fy, k.cy, 0, 0, 1);
      const cv::Mat D =
          (cv::Mat_<double>(1, 5) << k.dist.k1, k.dist.k2, k.dist.p1, k.dist.p2, k.dist.k3);
      fs << "intrinsics_source" << intrinsicsSource(c) << "image_width" << k.width << "image_height"
         << k.height << "camera_matrix" << K << "distortion_coefficients" << D;
    }
    fs << "}";
  }
  fs << "]";
  return fs.releaseAndGetString();
}

void writeExtrinsics(const std::filesystem::path& dir, const ExtrinsicsSolution& s,
                     const ExtrinsicsMetadata& meta, unsigned mode) {
  writeFileAtomically(dir / kExtrinsicsYaml, extrinsicsToYaml(s, meta), mode);
  writeFileAtomically(dir / kExtrinsicsJson, extrinsicsToJson(s, meta).dump(2) + "\n", mode);
}

namespace {

// A camera's "intrinsics" object back into `e` (intrinsics, intrinsics_refined); validated.
void readIntrinsicsJson(const JsonNode& n, CameraExtrinsics& e) {
  const std::string source = n.at("source").string();
  if (source != "refined" && source != "given") n.at("source").fail("expected refined or given");
  e.intrinsics_refined = source == "refined";
  const JsonNode K = n.at("camera_matrix"), D = n.at("distortion_coefficients");
  if (K.size() != 3 || K.at(0).size() != 3 || K.at(1).size() != 3) K.fail("expected a 3x3 matrix");
  if (D.size() != 5) D.fail("expected 5 numbers (k1 k2 p1 p2 k3)");
  CameraIntrinsics& k = e.intrinsics;
  k.fx = K.at(0).at(0).number(), k.skew = K.at(0).at(1).number(), k.cx = K.at(0).at(2).number();
  k.fy = K.at(1).at(1).number(), k.cy = K.at(1).at(2).number();
  double d[5];
  for (size_t i = 0; i < 5; ++i) d[i] = D.at(i).number();
  k.dist = Distortion::fromArray(d);
  k.width = n.at("image_width").integer();
  k.height = n.at("image_height").integer();
  k.validate(e.camera + " intrinsics");
}

}  // namespace

ExtrinsicsSolution readExtrinsicsJson(const std::filesystem::path& file, ExtrinsicsMetadata* meta) {
  const nlohmann::json doc = readJsonFile(file);
  const JsonNode root(doc, file.string(), "");
  if (root.at("format").string() != "spancal-extrinsics")
    root.at("format").fail("expected \"spancal-extrinsics\"");
  ExtrinsicsSolution s;
  s.method = root.at("method").string();
  s.base_camera = root.at("base_camera").string();
  s.sigma0_px = root.numberOr("sigma0_px", 0);
  s.dof = root.integerOr("dof", 0);
  if (meta) {
    meta->session_id = root.stringOr("session_id", "");
    meta->created = root.stringOr("created", "");
    meta->revision = root.integerOr("revision", 0);
    meta->written_by = root.stringOr("written_by", "");
  }
  const JsonNode cams = root.at("cameras");
  for (size_t i = 0; i < cams.size(); ++i) {
    const JsonNode c = cams.at(i);
    CameraExtrinsics e;
    e.camera = c.at("name").string();
    const JsonNode T = c.at("T_base_cam");
    if (T.size() != 4) T.fail("expected a 4x4 matrix");
    Eigen::Matrix4d m;
    for (size_t r = 0; r < 4; ++r) {
      const JsonNode row = T.at(r);
      if (row.size() != 4) row.fail("expected 4 numbers");
      for (size_t k = 0; k < 4; ++k)
        m(static_cast<int>(r), static_cast<int>(k)) = row.at(k).number();
    }
    e.T_base_cam.matrix() = m;
    const JsonNode sr = c.at("sigma_rotation_arcsec"), st = c.at("sigma_translation_mm");
    for (size_t k = 0; k < 3; ++k) {
      e.sigma_rotation_arcsec(static_cast<int>(k)) = sr.at(k).number();
      e.sigma_translation_mm(static_cast<int>(k)) = st.at(k).number();
    }
    if (c.has("covariance")) readMatrix(c.at("covariance"), e.covariance);
    // The rig check's reference (docs/check.md); older files lack it and the check says so.
    if (c.has("covariance_given_intrinsics")) {
      readMatrix(c.at("covariance_given_intrinsics"), e.covariance_given_intrinsics);
      e.has_covariance_given_intrinsics = true;
    }
    // The intrinsics the extrinsics were solved with, where the solve refined them.
    if (c.has("refined_intrinsics")) readRefinedIntrinsics(c.at("refined_intrinsics"), e);
    e.rms_px = c.numberOr("rms_px", 0);
    e.points = c.integerOr("points", 0);
    // Written since the rig check's F test (calib/core/residual_scale.hpp); older files lack it
    // and the check rebuilds it from the per-view residuals below (rig_check.cpp says which).
    if (c.has("residual_sigma_px") || c.has("residual_dof")) {
      e.residual_sigma_px = c.at("residual_sigma_px").number();
      e.residual_dof = c.at("residual_dof").number();
      if (!(e.residual_sigma_px > 0) || !(e.residual_dof > 0) || !std::isfinite(e.residual_dof))
        c.at("residual_sigma_px").fail("expected residual_sigma_px and residual_dof > 0");
    }
    if (c.has("intrinsics")) readIntrinsicsJson(c.at("intrinsics"), e);
    s.cameras.push_back(e);
  }
  if (root.has("views")) {
    const JsonNode views = root.at("views");
    for (size_t i = 0; i < views.size(); ++i) {
      const JsonNode v = views.at(i);
      s.views.push_back({v.at("placement").integer(), v.at("camera").string(),
                         v.at("points").integer(), v.at("rms_px").number(),
                         v.numberOr("max_px", 0)});
      if (s.views.back().points < 0) v.at("points").fail("expected a count >= 0");
      if (!(s.views.back().rms_px >= 0)) v.at("rms_px").fail("expected a number >= 0");
    }
  }
  return s;
}

}  // namespace spancal
