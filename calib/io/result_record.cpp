#include "calib/io/result_record.hpp"

#include <cmath>
#include <cstdio>

#include "calib/core/error.hpp"
#include "calib/core/intrinsic_names.hpp"
#include "calib/io/atomic_file.hpp"
#include "calib/io/input_file.hpp"
#include "calib/io/json_file.hpp"
#include "calib/io/session.hpp"

namespace spancal {

namespace {

using json = nlohmann::json;

// ---- writing ----

json rows(const Eigen::MatrixXd& m) {
  json r = json::array();
  for (int i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (int k = 0; k < m.cols(); ++k) row.push_back(m(i, k));
    r.push_back(row);
  }
  return r;
}

json vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

json intrinsicsJson(const CameraIntrinsics& k) {
  const auto lin = k.linearArray();
  const auto dist = k.dist.asArray();
  json j;
  for (size_t i = 0; i < 10; ++i) j[kIntrinsicNames[i]] = i < 5 ? lin[i] : dist[i - 5];
  j["image_width"] = k.width;
  j["image_height"] = k.height;
  return j;
}

json budgetJson(const ErrorBudget& b) {
  return {{"noise_arcsec", b.noise_arcsec},
          {"noise_mm", b.noise_mm},
          {"intrinsics_arcsec", b.intrinsics_arcsec},
          {"intrinsics_mm", b.intrinsics_mm},
          {"rod_arcsec", b.rod_arcsec},
          {"rod_mm", b.rod_mm},
          {"target_arcsec", b.target_arcsec},
          {"target_mm", b.target_mm},
          {"total_arcsec", b.total_arcsec},
          {"total_mm", b.total_mm}};
}

json cameraJson(const CameraExtrinsics& c) {
  json j{{"name", c.camera},
         {"T_base_cam", rows(c.T_base_cam.matrix())},
         {"covariance", rows(c.covariance)},
         {"sigma_rotation_arcsec", vec(c.sigma_rotation_arcsec)},
         {"sigma_translation_mm", vec(c.sigma_translation_mm)},
         {"points", c.points},
         {"rms_px", c.rms_px},
         {"intrinsics_refined", c.intrinsics_refined},
         {"intrinsics", intrinsicsJson(c.intrinsics)},
         {"intrinsics_covariance", rows(c.intrinsics_covariance)},
         {"intrinsics_shift_sigma", c.intrinsics_shift_sigma},
         {"residual_sigma_px", c.residual_sigma_px},
         {"residual_dof", c.residual_dof}};
  if (c.has_covariance_given_intrinsics)
    j["covariance_given_intrinsics"] = rows(c.covariance_given_intrinsics);
  if (c.has_budget) j["error_budget"] = budgetJson(c.budget);
  return j;
}

json viewJson(const RecordView& v) {
  json pts = json::array();
  for (const auto& p : v.points)
    pts.push_back(
        {p.id, p.observed_px.x(), p.observed_px.y(), p.residual_px.x(), p.residual_px.y()});
  json j{{"placement", v.placement},
         {"camera", v.camera},
         {"image", v.image},
         {"found", v.found},
         {"reason", v.reason},
         {"circles", v.circles},
         {"centre_sigma_px", v.centre_sigma_px},
         {"fitted", v.fitted},
         {"points", pts},
         {"loo_rms_px", v.loo_rms_px}};
  if (v.T_cam_target) j["T_cam_target"] = rows(v.T_cam_target->matrix());
  return j;
}

json jointJson(const JointCovariance& jc) {
  if (jc.matrix.rows() != static_cast<Eigen::Index>(jc.parameters.size()) ||
      jc.matrix.cols() != jc.matrix.rows())
    throw InputError("result record: joint_covariance: " + std::to_string(jc.parameters.size()) +
                     " parameters for a " + std::to_string(jc.matrix.rows()) + "x" +
                     std::to_string(jc.matrix.cols()) + " matrix");
  json params = json::array();
  for (const auto& p : jc.parameters)
    params.push_back({{"block", p.block}, {"component", p.component}, {"unit", p.unit}});
  return {{"parameters", params}, {"matrix", rows(jc.matrix)}};
}

// A NaN or infinity would be written as null and the file refused on reading: refuse it here,
// where the solve can still say which figure it is.
void requireFinite(const json& j, const std::string& path) {
  if (j.is_number_float() && !std::isfinite(j.get<double>()))
    throw InputError("result record: " + path + " is not a finite number");
  if (j.is_object())
    for (const auto& [k, v] : j.items()) requireFinite(v, path.empty() ? k : path + "." + k);
  if (j.is_array())
    for (size_t i = 0; i < j.size(); ++i) requireFinite(j[i], path + "[" + std::to_string(i) + "]");
}

// ---- reading ----

// An array of at most `max` elements (a huge one is refused before it is walked).
size_t boundedSize(const JsonNode& n, size_t max) {
  const size_t s = n.size();
  if (s > max)
    n.fail("array of " + std::to_string(s) + " elements (at most " + std::to_string(max) + ")");
  return s;
}

Eigen::MatrixXd readRows(const JsonNode& n, int r, int c) {
  if (n.size() != static_cast<size_t>(r))
    n.fail("expected a " + std::to_string(r) + "x" + std::to_string(c) + " matrix");
  Eigen::MatrixXd m(r, c);
  for (int i = 0; i < r; ++i) {
    const JsonNode row = n.at(static_cast<size_t>(i));
    if (row.size() != static_cast<size_t>(c))
      row.fail("expected " + std::to_string(c) + " numbers");
    for (int k = 0; k < c; ++k) m(i, k) = row.at(static_cast<size_t>(k)).number();
  }
  return m;
}

Eigen::Vector3d readVec3(const JsonNode& n) {
  if (n.size() != 3) n.fail("expected 3 numbers");
  return {n.at(0).number(), n.at(1).number(), n.at(2).number()};
}

Pose readPose(const JsonNode& n) {
  const Eigen::Matrix4d m = readRows(n, 4, 4);
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      m.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
    n.fail("not a rigid transform (rotation not orthonormal or last row not 0 0 0 1)");
  Pose T = Pose::Identity();
  T.matrix() = m;
  return T;
}

CameraIntrinsics readIntrinsics(const JsonNode& n, const std::string& who) {
  std::array<double, 10> v{};
  for (size_t i = 0; i < 10; ++i) v[i] = n.at(kIntrinsicNames[i]).number();
  CameraIntrinsics k;
  k.fx = v[0], k.fy = v[1], k.cx = v[2], k.cy = v[3], k.skew = v[4];
  k.dist = Distortion::fromArray(v.data() + 5);
  k.width = n.at("image_width").integer();
  k.height = n.at("image_height").integer();
  try {
    k.validate(who);
  } catch (const InputError& e) {
    n.fail(e.what());
  }
  return k;
}

double nonNegative(const JsonNode& n) {
  const double v = n.number();
  if (!(v >= 0)) n.fail("expected a number >= 0");
  return v;
}

int count(const JsonNode& n) {
  const int v = n.integer();
  if (v < 0) n.fail("expected a count >= 0");
  return v;
}

int boundedCount(const JsonNode& n, int max) {
  const int v = count(n);
  if (v > max) n.fail(std::to_string(v) + " is more than " + std::to_string(max));
  return v;
}

ErrorBudget readBudget(const JsonNode& n, const std::string& camera) {
  ErrorBudget b;
  b.camera = camera;
  b.noise_arcsec = n.at("noise_arcsec").number(), b.noise_mm = n.at("noise_mm").number();
  b.intrinsics_arcsec = n.at("intrinsics_arcsec").number();
  b.intrinsics_mm = n.at("intrinsics_mm").number();
  b.rod_arcsec = n.at("rod_arcsec").number(), b.rod_mm = n.at("rod_mm").number();
  b.target_arcsec = n.at("target_arcsec").number(), b.target_mm = n.at("target_mm").number();
  b.total_arcsec = n.at("total_arcsec").number(), b.total_mm = n.at("total_mm").number();
  return b;
}

CameraExtrinsics readCamera(const JsonNode& n) {
  CameraExtrinsics c;
  c.camera = n.at("name").string();
  c.T_base_cam = readPose(n.at("T_base_cam"));
  c.covariance = readRows(n.at("covariance"), 6, 6);
  c.sigma_rotation_arcsec = readVec3(n.at("sigma_rotation_arcsec"));
  c.sigma_translation_mm = readVec3(n.at("sigma_translation_mm"));
  c.points = count(n.at("points"));
  c.rms_px = nonNegative(n.at("rms_px"));
  c.intrinsics_refined = n.at("intrinsics_refined").boolean();
  c.intrinsics = readIntrinsics(n.at("intrinsics"), c.camera + " intrinsics");
  c.intrinsics_covariance = readRows(n.at("intrinsics_covariance"), 10, 10);
  const JsonNode sh = n.at("intrinsics_shift_sigma");
  if (sh.size() != 10) sh.fail("expected 10 numbers");
  for (size_t i = 0; i < 10; ++i) c.intrinsics_shift_sigma[i] = sh.at(i).number();
  c.residual_sigma_px = nonNegative(n.at("residual_sigma_px"));
  c.residual_dof = nonNegative(n.at("residual_dof"));
  if (n.has("covariance_given_intrinsics")) {
    c.covariance_given_intrinsics = readRows(n.at("covariance_given_intrinsics"), 6, 6);
    c.has_covariance_given_intrinsics = true;
  }
  if (n.has("error_budget")) {
    c.budget = readBudget(n.at("error_budget"), c.camera);
    c.has_budget = true;
  }
  return c;
}

RecordView readView(const JsonNode& n, const std::vector<CameraExtrinsics>& cameras) {
  RecordView v;
  v.placement = count(n.at("placement"));
  v.camera = n.at("camera").string();
  bool known = false;
  for (const auto& c : cameras) known = known || c.camera == v.camera;
  if (!known) n.at("camera").fail("camera '" + v.camera + "' is not in the solution");
  v.image = n.at("image").string();
  v.found = n.at("found").boolean();
  v.reason = n.at("reason").string();
  v.circles = count(n.at("circles"));
  v.centre_sigma_px = nonNegative(n.at("centre_sigma_px"));
  v.fitted = n.at("fitted").boolean();
  const JsonNode pts = n.at("points");
  const size_t np = boundedSize(pts, kMaxRecordViewPoints);
  v.points.reserve(np);
  for (size_t i = 0; i < np; ++i) {
    const JsonNode p = pts.at(i);
    if (p.size() != 5) p.fail("expected [id, x, y, residual x, residual y]");
    v.points.push_back({count(p.at(0)),
                        {p.at(1).number(), p.at(2).number()},
                        {p.at(3).number(), p.at(4).number()}});
  }
  v.loo_rms_px = n.at("loo_rms_px").number();
  if (n.has("T_cam_target")) v.T_cam_target = readPose(n.at("T_cam_target"));
  return v;
}

// The rows a block of the joint covariance must have; empty when the name is none of
// joint_covariance.hpp's or names no camera of the solution (or the exact base camera's pose).
std::vector<JointParameter> expectedRows(const std::string& block,
                                         const std::vector<CameraExtrinsics>& cams,
                                         const std::string& base) {
  const size_t slash = block.rfind('/');
  const std::string owner = block.substr(0, slash);
  if (owner != "rod" && owner != "target") {
    bool known = false;
    for (const auto& c : cams) known = known || c.camera == owner;
    if (!known || block == poseBlockName(base)) return {};
  }
  return jointBlockRows(block);
}

JointCovariance readJoint(const JsonNode& n, const std::vector<CameraExtrinsics>& cams,
                          const std::string& base) {
  JointCovariance jc;
  const JsonNode ps = n.at("parameters");
  const size_t np = boundedSize(ps, kMaxJointParameters);
  for (size_t i = 0; i < np;) {
    const JsonNode p0 = ps.at(i);
    const std::string block = p0.at("block").string();
    if (jc.find(block) >= 0) p0.at("block").fail("block '" + block + "' appears twice");
    const std::vector<JointParameter> want = expectedRows(block, cams, base);
    if (want.empty())
      p0.at("block").fail("'" + block +
                          "' is not a block of the joint covariance (<non-base camera>/T_base_cam, "
                          "<camera>/intrinsics, rod/offset_g<group>, target/scale)");
    for (size_t k = 0; k < want.size(); ++k, ++i) {
      if (i >= np) ps.fail("block '" + block + "' ends early");
      const JsonNode p = ps.at(i);
      if (p.at("block").string() != block || p.at("component").string() != want[k].component ||
          p.at("unit").string() != want[k].unit)
        p.fail("expected {block: " + block + ", component: " + want[k].component +
               ", unit: " + want[k].unit + "}");
      jc.parameters.push_back(want[k]);
    }
  }
  const JsonNode m = n.at("matrix");
  const int dim = static_cast<int>(np);
  jc.matrix = readRows(m, dim, dim);
  for (int i = 0; i < dim; ++i) {
    if (!(jc.matrix(i, i) >= 0))
      m.at(static_cast<size_t>(i))
          .fail("negative variance on the diagonal (row " + std::to_string(i) + ")");
    for (int k = 0; k < i; ++k) {
      const double a = jc.matrix(i, k), b = jc.matrix(k, i);
      if (std::abs(a - b) > 1e-9 * std::sqrt(jc.matrix(i, i) * jc.matrix(k, k)))
        m.fail("not symmetric: [" + std::to_string(i) + "][" + std::to_string(k) + "] " +
               std::to_string(a) + " but [" + std::to_string(k) + "][" + std::to_string(i) + "] " +
               std::to_string(b));
    }
  }
  return jc;
}

std::vector<std::string> readStrings(const JsonNode& n, size_t max) {
  std::vector<std::string> out;
  const size_t s = boundedSize(n, max);
  for (size_t i = 0; i < s; ++i) out.push_back(n.at(i).string());
  return out;
}

std::uint64_t fnv1a64(std::uint64_t h, std::string_view bytes) {
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

}  // namespace

const CameraExtrinsics* ResultRecord::camera(const std::string& name) const {
  for (const auto& c : solution.cameras)
    if (c.camera == name) return &c;
  return nullptr;
}

RelativePoseSigma relativePoseSigma(const ResultRecord& r, const std::string& a,
                                    const std::string& b) {
  return relativePoseSigma(r.solution, r.joint_covariance, a, b);
}

std::string sessionFingerprint(const Session& s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  h = fnv1a64(h, readInputFile(s.dir / kSessionFile, kMaxJsonFileBytes, "session file"));
  for (const auto& p : s.placements)
    for (const auto& v : p.views)
      h = fnv1a64(h, std::to_string(p.index) + '\n' + v.camera + '\n' + v.image.string() + '\n');
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string recordMismatch(const ResultRecord& r, const Session& s) {
  if (r.session_id != s.id)
    return "it is the record of session '" + r.session_id + "', not of '" + s.id + "'";
  if (r.method != s.method) return "it is for method " + methodName(r.method);
  if (r.session_fingerprint != sessionFingerprint(s))
    return "session.json or its list of images changed since the solve (fingerprint " +
           r.session_fingerprint + ", now " + sessionFingerprint(s) + ")";
  if (r.inputs.size() != s.cameras.size()) return "its cameras are not the session's";
  for (size_t k = 0; k < s.cameras.size(); ++k) {
    const CameraIntrinsics &a = r.inputs[k].intrinsics, &b = s.cameras[k].intrinsics;
    if (r.inputs[k].name != s.cameras[k].name) return "its cameras are not the session's";
    if (a.linearArray() != b.linearArray() || a.dist.asArray() != b.dist.asArray() ||
        a.width != b.width || a.height != b.height)
      return "camera '" + s.cameras[k].name + "': its intrinsics file changed since the solve";
  }
  return "";
}

json resultRecordToJson(const ResultRecord& r) {
  json j;
  j["format"] = kResultRecordFormat;
  j["version"] = r.version;
  j["written_by"] = r.written_by;
  j["created"] = r.created;
  j["session"] = {{"id", r.session_id}, {"fingerprint", r.session_fingerprint}};
  j["method"] = methodName(r.method);
  j["options"] = {{"leave_one_out", r.leave_one_out_requested},
                  {"projected_centre_model", r.projected_centre_model}};
  json inputs = json::array();
  for (const auto& c : r.inputs)
    inputs.push_back({{"name", c.name},
                      {"intrinsics_file", c.intrinsics_file},
                      {"intrinsics", intrinsicsJson(c.intrinsics)},
                      {"covariance_source", c.covariance_source},
                      {"covariance", rows(c.covariance)},
                      {"free_views", c.free_views}});
  j["inputs"] = {{"cameras", inputs}, {"session", r.session_inputs}};
  const ExtrinsicsSolution& s = r.solution;
  json cams = json::array();
  for (const auto& c : s.cameras) cams.push_back(cameraJson(c));
  json vres = json::array();
  for (const auto& v : s.views)
    vres.push_back({{"placement", v.placement},
                    {"camera", v.camera},
                    {"points", v.points},
                    {"rms_px", v.rms_px},
                    {"max_px", v.max_px}});
  j["solution"] = {{"method", s.method},       {"base_camera", s.base_camera},
                   {"sigma0_px", s.sigma0_px}, {"dof", s.dof},
                   {"cameras", cams},          {"view_residuals", vres}};
  j["joint_covariance"] = jointJson(r.joint_covariance);
  j["refined_inputs"] = {{"target_scale", r.refined.target_scale},
                         {"target_scale_shift_sigma", r.refined.target_scale_shift_sigma},
                         {"group_offsets_mm", r.refined.group_offsets_mm},
                         {"group_offset_shift_sigma", r.refined.group_offset_shift_sigma},
                         {"residual_sigma_px", r.refined.residual_sigma_px},
                         {"passes", r.refined.passes}};
  json views = json::array();
  for (const auto& v : r.views) views.push_back(viewJson(v));
  j["views"] = views;
  json free = json::array();
  for (const auto& f : r.free_views)
    free.push_back({{"index", f.index},
                    {"camera", f.camera},
                    {"image", f.image},
                    {"found", f.found},
                    {"reason", f.reason},
                    {"circles", f.circles}});
  j["free_views"] = free;
  json mf_cams = json::array();
  for (const auto& c : r.model_fit.cameras)
    mf_cams.push_back({{"camera", c.camera},
                       {"sigma0_px", c.sigma0_px},
                       {"chi2_ratio", c.chi2_ratio},
                       {"size_error", c.size_error}});
  const RecordLeaveOneOut& l = r.leave_one_out;
  json loo_p = json::array();
  for (const auto& p : l.placements)
    loo_p.push_back({{"placement", p.placement},
                     {"checked", p.checked},
                     {"skipped", p.skipped},
                     {"rms_px", p.rms_px},
                     {"shift_arcsec", p.shift_arcsec},
                     {"shift_mm", p.shift_mm}});
  const RecordCheckTable& t = r.method_check;
  json gates = json::array();
  for (const auto& g : r.gates)
    gates.push_back({{"gate", g.gate},
                     {"subject", g.subject},
                     {"value", g.value},
                     {"limit", g.limit},
                     {"upper", g.upper},
                     {"pass", g.pass},
                     {"unit", g.unit}});
  j["checks"] = {{"model_fit",
                  {{"checked", r.model_fit.checked},
                   {"pass", r.model_fit.pass},
                   {"message", r.model_fit.message},
                   {"sigma0_px", r.model_fit.sigma0_px},
                   {"predicted_sigma_px", r.model_fit.predicted_sigma_px},
                   {"cameras", mf_cams}}},
                 {"leave_one_out",
                  {{"run", l.run},
                   {"prediction_rms_px", l.prediction_rms_px},
                   {"fitted_rms_px", l.fitted_rms_px},
                   {"max_shift_arcsec", l.max_shift_arcsec},
                   {"max_shift_mm", l.max_shift_mm},
                   {"skipped", l.skipped},
                   {"placements", loo_p}}},
                 {"method_check",
                  {{"title", t.title},
                   {"explanation", t.explanation},
                   {"columns", t.columns},
                   {"rows", t.rows},
                   {"headline", t.headline},
                   {"unavailable", t.unavailable}}},
                 {"quality_gates", gates},
                 {"quality_gates_source", r.gates_source}};
  json outlines = json::array();
  for (const auto& o : r.targets) {
    json pts = json::array();
    for (const auto& p : o.points_base) pts.push_back(vec(p));
    outlines.push_back({{"placement", o.placement}, {"closed", o.closed}, {"points_base", pts}});
  }
  j["targets"] = outlines;
  json stages = json::array();
  for (const auto& st : r.stages) {
    json sc = json::array();
    for (const auto& c : st.cameras)
      sc.push_back({{"camera", c.camera},
                    {"rms_px", c.rms_px},
                    {"rotation_change_arcsec", c.rotation_change_arcsec},
                    {"translation_change_mm", c.translation_change_mm}});
    stages.push_back({{"name", st.name}, {"cameras", sc}});
  }
  j["stages"] = stages;
  j["notes"] = r.notes;
  requireFinite(j, "");
  return j;
}

ResultRecord resultRecordFromJson(const json& doc, const std::string& file) {
  const JsonNode root(doc, file, "");
  if (root.at("format").string() != kResultRecordFormat)
    root.at("format").fail(std::string("expected \"") + kResultRecordFormat + "\"");
  ResultRecord r;
  r.version = root.at("version").integer();
  if (r.version != kResultRecordVersion)
    root.at("version").fail("version " + std::to_string(r.version) + " is not one this spancal (" +
                            std::to_string(kResultRecordVersion) +
                            ") reads: solve the session again");
  r.written_by = root.at("written_by").string();
  r.created = root.at("created").string();
  const JsonNode session = root.at("session");
  r.session_id = session.at("id").string();
  r.session_fingerprint = session.at("fingerprint").string();
  const MethodTraits* m = methodByName(root.at("method").string());
  if (!m) root.at("method").fail("expected " + methodChoices());
  r.method = m->method;
  const JsonNode opt = root.at("options");
  r.leave_one_out_requested = opt.at("leave_one_out").boolean();
  r.projected_centre_model = opt.at("projected_centre_model").boolean();

  const JsonNode inputs = root.at("inputs");
  const JsonNode in_cams = inputs.at("cameras");
  for (size_t i = 0, n = boundedSize(in_cams, kMaxSessionCameras); i < n; ++i) {
    const JsonNode c = in_cams.at(i);
    RecordInputCamera ic;
    ic.name = c.at("name").string();
    ic.intrinsics_file = c.at("intrinsics_file").string();
    ic.intrinsics = readIntrinsics(c.at("intrinsics"), ic.name + " given intrinsics");
    ic.covariance_source = c.at("covariance_source").string();
    if (ic.covariance_source != "file" && ic.covariance_source != "tolerances" &&
        ic.covariance_source != "none")
      c.at("covariance_source").fail("expected file, tolerances or none");
    ic.covariance = readRows(c.at("covariance"), 10, 10);
    // Records written before issue 24 carry no count: no free views.
    if (c.has("free_views")) ic.free_views = boundedCount(c.at("free_views"), kMaxFreeViews);
    r.inputs.push_back(ic);
  }
  const JsonNode si = inputs.at("session");
  if (!si.value().is_object()) si.fail("expected an object");
  r.session_inputs = si.value();

  const JsonNode sol = root.at("solution");
  ExtrinsicsSolution& s = r.solution;
  s.method = sol.at("method").string();
  s.base_camera = sol.at("base_camera").string();
  s.sigma0_px = nonNegative(sol.at("sigma0_px"));
  s.dof = sol.at("dof").integer();
  const JsonNode cams = sol.at("cameras");
  for (size_t i = 0, n = boundedSize(cams, kMaxSessionCameras); i < n; ++i)
    s.cameras.push_back(readCamera(cams.at(i)));
  if (!r.camera(s.base_camera))
    sol.at("base_camera").fail("camera '" + s.base_camera + "' is not in the solution");
  const JsonNode vres = sol.at("view_residuals");
  for (size_t i = 0, n = boundedSize(vres, kMaxRecordViews); i < n; ++i) {
    const JsonNode v = vres.at(i);
    s.views.push_back({count(v.at("placement")), v.at("camera").string(), count(v.at("points")),
                       nonNegative(v.at("rms_px")), nonNegative(v.at("max_px"))});
  }

  r.joint_covariance = readJoint(root.at("joint_covariance"), s.cameras, s.base_camera);

  const JsonNode ref = root.at("refined_inputs");
  r.refined.target_scale = ref.at("target_scale").number();
  if (!(r.refined.target_scale > 0)) ref.at("target_scale").fail("expected a number > 0");
  r.refined.target_scale_shift_sigma = ref.at("target_scale_shift_sigma").number();
  for (const char* key : {"group_offsets_mm", "group_offset_shift_sigma"}) {
    const JsonNode a = ref.at(key);
    std::vector<double>& out = std::string(key) == "group_offsets_mm"
                                   ? r.refined.group_offsets_mm
                                   : r.refined.group_offset_shift_sigma;
    for (size_t i = 0, n = boundedSize(a, kMaxRecordViews); i < n; ++i)
      out.push_back(a.at(i).number());
  }
  r.refined.residual_sigma_px = nonNegative(ref.at("residual_sigma_px"));
  r.refined.passes = count(ref.at("passes"));

  const JsonNode views = root.at("views");
  for (size_t i = 0, n = boundedSize(views, kMaxRecordViews); i < n; ++i)
    r.views.push_back(readView(views.at(i), s.cameras));
  if (root.has("free_views")) {
    const JsonNode free = root.at("free_views");
    for (size_t i = 0, n = boundedSize(free, kMaxFreeViews); i < n; ++i) {
      const JsonNode f = free.at(i);
      r.free_views.push_back({boundedCount(f.at("index"), kMaxFreeViews - 1),
                              f.at("camera").string(), f.at("image").string(),
                              f.at("found").boolean(), f.at("reason").string(),
                              boundedCount(f.at("circles"), 100000)});
    }
  }

  const JsonNode checks = root.at("checks");
  const JsonNode mf = checks.at("model_fit");
  r.model_fit.checked = mf.at("checked").boolean();
  r.model_fit.pass = mf.at("pass").boolean();
  r.model_fit.message = mf.at("message").string();
  r.model_fit.sigma0_px = nonNegative(mf.at("sigma0_px"));
  r.model_fit.predicted_sigma_px = nonNegative(mf.at("predicted_sigma_px"));
  const JsonNode mfc = mf.at("cameras");
  for (size_t i = 0, n = boundedSize(mfc, kMaxSessionCameras); i < n; ++i) {
    const JsonNode c = mfc.at(i);
    r.model_fit.cameras.push_back({c.at("camera").string(), nonNegative(c.at("sigma0_px")),
                                   nonNegative(c.at("chi2_ratio")), c.at("size_error").number()});
  }
  const JsonNode loo = checks.at("leave_one_out");
  RecordLeaveOneOut& l = r.leave_one_out;
  l.run = loo.at("run").boolean();
  l.prediction_rms_px = nonNegative(loo.at("prediction_rms_px"));
  l.fitted_rms_px = nonNegative(loo.at("fitted_rms_px"));
  l.max_shift_arcsec = nonNegative(loo.at("max_shift_arcsec"));
  l.max_shift_mm = nonNegative(loo.at("max_shift_mm"));
  l.skipped = count(loo.at("skipped"));
  const JsonNode lp = loo.at("placements");
  for (size_t i = 0, n = boundedSize(lp, kMaxPlacements); i < n; ++i) {
    const JsonNode p = lp.at(i);
    l.placements.push_back({count(p.at("placement")), p.at("checked").boolean(),
                            p.at("skipped").string(), nonNegative(p.at("rms_px")),
                            nonNegative(p.at("shift_arcsec")), nonNegative(p.at("shift_mm"))});
  }
  const JsonNode mc = checks.at("method_check");
  RecordCheckTable& t = r.method_check;
  t.title = mc.at("title").string();
  t.explanation = mc.at("explanation").string();
  t.columns = readStrings(mc.at("columns"), 64);
  const JsonNode tr = mc.at("rows");
  for (size_t i = 0, n = boundedSize(tr, kMaxRecordViews); i < n; ++i) {
    t.rows.push_back(readStrings(tr.at(i), 64));
    if (t.rows.back().size() != t.columns.size())
      tr.at(i).fail("expected " + std::to_string(t.columns.size()) + " cells (one per column)");
  }
  t.headline = mc.at("headline").string();
  t.unavailable = mc.at("unavailable").string();
  const JsonNode gates = checks.at("quality_gates");
  for (size_t i = 0, n = boundedSize(gates, kMaxRecordViews); i < n; ++i) {
    const JsonNode g = gates.at(i);
    r.gates.push_back({g.at("gate").string(), g.at("subject").string(), g.at("value").number(),
                       g.at("limit").number(), g.at("upper").boolean(), g.at("pass").boolean(),
                       g.at("unit").string()});
  }
  r.gates_source = checks.at("quality_gates_source").string();

  const JsonNode targets = root.at("targets");
  for (size_t i = 0, n = boundedSize(targets, kMaxRecordViews); i < n; ++i) {
    const JsonNode o = targets.at(i);
    RecordOutline out{count(o.at("placement")), {}, o.at("closed").boolean()};
    const JsonNode pts = o.at("points_base");
    for (size_t k = 0, np = boundedSize(pts, 64); k < np; ++k)
      out.points_base.push_back(readVec3(pts.at(k)));
    r.targets.push_back(out);
  }
  const JsonNode stages = root.at("stages");
  for (size_t i = 0, n = boundedSize(stages, 16); i < n; ++i) {
    const JsonNode st = stages.at(i);
    RecordStage out{st.at("name").string(), {}};
    const JsonNode sc = st.at("cameras");
    for (size_t k = 0, nc = boundedSize(sc, kMaxSessionCameras); k < nc; ++k) {
      const JsonNode c = sc.at(k);
      out.cameras.push_back({c.at("camera").string(), nonNegative(c.at("rms_px")),
                             nonNegative(c.at("rotation_change_arcsec")),
                             nonNegative(c.at("translation_change_mm"))});
    }
    r.stages.push_back(out);
  }
  r.notes = readStrings(root.at("notes"), 1000);
  return r;
}

std::filesystem::path writeResultRecord(const std::filesystem::path& dir, const ResultRecord& r,
                                        unsigned mode) {
  const std::filesystem::path file = dir / kResultRecordFile;
  writeFileAtomically(file, resultRecordToJson(r).dump(1) + "\n", mode);
  return file;
}

ResultRecord readResultRecord(const std::filesystem::path& file) {
  return resultRecordFromJson(readJsonFile(file), file.string());
}

}  // namespace spancal
