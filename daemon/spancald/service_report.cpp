// Service answers that only read state: status, history, export (YAML, JSON, Kalibr camchain),
// and the committed revision's 1σ that status shows — each from the revision's result record
// (readCommittedResult).
#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

#include "calib/core/error.hpp"
#include "calib/io/camera_model_file.hpp"
#include "daemon/spancald/service.hpp"

namespace spancal::daemon {

namespace {

std::string readText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The last check as status shows it: the revision it checked, and stale once another is
// committed (its verdict is about a calibration no longer in force).
nlohmann::json lastCheckStatus(nlohmann::json check, int committed_revision) {
  if (!check.is_object()) return check;
  // A record from before the field, or the committed revision unreadable: cannot tell.
  if (!check.contains("committed_revision") || !check["committed_revision"].is_number_integer() ||
      committed_revision < 0) {
    check["stale"] = nullptr;
    return check;
  }
  const int checked = check["committed_revision"].get<int>();
  check["stale"] = checked != committed_revision;
  if (checked != committed_revision)
    check["stale_reason"] = "it checked revision " + std::to_string(checked) + "; revision " +
                            std::to_string(committed_revision) +
                            " is committed since: run a check of it (`spancal check`)";
  return check;
}

}  // namespace

nlohmann::json cameraSigmaJson(const ExtrinsicsSolution& s) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& c : s.cameras) {
    if (c.camera == s.base_camera) continue;
    const CameraSigma sigma = cameraSigma(c);
    a.push_back({{"name", c.camera},
                 {"sigma_translation_mm", sigma.translation_mm},
                 {"sigma_rotation_arcsec", sigma.rotation_arcsec},
                 {"intrinsics", intrinsicsSource(c)}});
  }
  return a;
}

nlohmann::json historyJson(const CommitStore& store) {
  nlohmann::json h = nlohmann::json::array();
  for (const auto& r : store.history()) {
    nlohmann::json e{{"revision", r.revision}, {"verified", !r.checksum.empty()}};
    try {
      const CommittedResult c = readCommittedResult(store.revisionDir(r.revision), r.revision);
      const ResultRecord& rec = c.record;
      nlohmann::json cams = nlohmann::json::array();
      for (const auto& cam : rec.solution.cameras) {
        nlohmann::json j{{"name", cam.camera}, {"intrinsics", intrinsicsSource(cam)}};
        if (cam.camera == rec.solution.base_camera) {
          j["base"] = true;
        } else {
          const CameraSigma sigma = cameraSigma(cam);
          j["sigma_translation_mm"] = sigma.translation_mm;
          j["sigma_rotation_arcsec"] = sigma.rotation_arcsec;
        }
        cams.push_back(j);
      }
      e.update({{"created", c.commit.created},
                {"session_id", rec.session_id},
                {"method", rec.solution.method},
                {"solved", rec.created},
                {"written_by", rec.written_by},
                {"checksum", c.commit.checksum},
                {"record", true},
                {"cameras", cams}});
    } catch (const RevisionPredatesRecord& x) {
      // Its files verify; its extrinsics.json is not read for figures (docs/output-format.md).
      e.update({{"created", r.created},
                {"session_id", r.session_id},
                {"method", r.method},
                {"checksum", r.checksum},
                {"record", false},
                {"note", x.what()}});
    } catch (const std::exception& x) {
      e["verified"] = false;
      e["record"] = false;
      e["error"] = x.what();
    }
    h.push_back(e);
  }
  return h;
}

// Read once per commit (and at start), not on every status request.
void Service::refreshCommittedSigma() {
  const auto cur = store_.currentOrNone();
  committed_sigma_revision_ = cur ? cur->revision : 0;
  committed_sigma_ = nullptr;
  if (!cur) return;
  try {
    committed_sigma_ = cameraSigmaJson(
        readCommittedResult(store_.revisionDir(cur->revision), cur->revision).record.solution);
  } catch (const std::exception& e) {
    // Said in status (cameras_error), not only logged: the 1σ is missing for a reason.
    committed_sigma_ = e.what();
    spdlog::warn("revision {}: cannot read its 1σ for status: {}", cur->revision, e.what());
  }
}

nlohmann::json Service::statusJson() const {
  const SessionStatus s = machine_.status();
  nlohmann::json j{{"phase", phaseName(s.phase)},
                   {"session_id", s.session_id},
                   {"placement", s.placement + 1},
                   {"placements", s.placements},
                   {"shot", s.shot + 1},
                   {"shots", s.shots},
                   {"group", s.group},
                   {"free_view", s.free_view + 1},
                   {"free_views", s.free_views},
                   {"prompt", s.prompt},
                   {"expected_cameras", s.expected_cameras},
                   {"message", s.last_message},
                   {"session_kind", s.check ? "check" : "calibration"}};
  nlohmann::json views = nlohmann::json::array();
  for (const auto& v : s.last_views)
    views.push_back(
        {{"camera", v.camera}, {"found", v.found}, {"points", v.points}, {"reason", v.reason}});
  j["last_views"] = views;
  nlohmann::json acc = nlohmann::json::object();
  for (const auto& [cam, n] : s.accepted_views) acc[cam] = n;
  j["accepted_views"] = acc;
  j["guidance"] = guidanceStatus();
  j["lamp"] = lamp_;
  j["lamp_wired"] = parts_.gpio != nullptr && parts_.gpio->has_output("lamp_" + lamp_);
  if (s.last_gates) {
    j["gates"] = {{"pass", s.last_gates->pass}, {"failures", s.last_gates->failures}};
  }
  // The last solve of this (or the last) session: each camera's 1σ as the gates judged it, and
  // its report — there before `commit` when the session waits for one (docs/daemon.md).
  if (const SolveOutcome* solved = machine_.lastSolve(); solved && solved->ok && !s.check) {
    nlohmann::json sj{{"session_id", s.session_id}, {"cameras", cameraSigmaJson(solved->solution)}};
    if (report_.session_id == s.session_id) {
      sj["report"] = {{"path", report_.path}, {"state", report_.state}};
      if (!report_.error.empty()) sj["report"]["error"] = report_.error;
    }
    j["solved"] = sj;
  }
  int committed_revision = 0;
  try {
    const auto cur = store_.current();
    if (cur) committed_revision = cur->revision;
    j["committed"] = cur ? nlohmann::json{{"revision", cur->revision},
                                          {"session_id", cur->session_id},
                                          {"created", cur->created},
                                          {"method", cur->method}}
                         : nlohmann::json(nullptr);
    if (cur && committed_sigma_revision_ == cur->revision && committed_sigma_.is_array())
      j["committed"]["cameras"] = committed_sigma_;
    if (cur && committed_sigma_revision_ == cur->revision && committed_sigma_.is_string())
      j["committed"]["cameras_error"] = committed_sigma_;
  } catch (const InputError& e) {
    j["committed"] = {{"error", e.what()}};
    committed_revision = -1;
  }
  j["last_check"] = lastCheckStatus(last_check_, committed_revision);
  nlohmann::json unavailable = nlohmann::json::object();
  for (const auto& [cam, why] : parts_.frames->unavailable()) unavailable[cam] = why;
  j["unavailable_cameras"] = unavailable;
  return j;
}

nlohmann::json Service::guidanceStatus() const {
  const SessionStatus s = machine_.status();
  return guidanceJson(s.last_verdict ? &*s.last_verdict : nullptr, s.last_rejections,
                      machine_.coverage());
}

nlohmann::json Service::exportJson(const std::string& format) const {
  const auto cur = store_.current();
  if (!cur) return {{"ok", false}, {"error", "nothing committed yet"}};
  if (format != "yaml" && format != "json" && format != "kalibr")
    return {{"ok", false},
            {"error", "unknown export format '" + format + "' (yaml, json, kalibr)"}};
  // The revision folder, not the links: the files exported are of the revision verified.
  const auto dir = store_.revisionDir(cur->revision);
  try {
    const CommittedResult c = readCommittedResult(dir, cur->revision);
    const std::string content =
        format == "kalibr" ? kalibrCamchain(c.record.solution)
                           : readText(dir / (format == "yaml" ? kExtrinsicsYaml : kExtrinsicsJson));
    return {{"ok", true}, {"format", format}, {"revision", cur->revision}, {"content", content}};
  } catch (const RevisionPredatesRecord& e) {
    if (format == "kalibr")
      return {{"ok", false},
              {"error", std::string("export refused: ") + e.what() +
                            " (the Kalibr export carries the intrinsics the extrinsics were "
                            "solved with, which only the record holds; --format json exports "
                            "the revision's extrinsics.json as it is)"}};
    // The revision's own file, verified by its SHA256SUMS, exported as it is and said so.
    return {{"ok", true},
            {"format", format},
            {"revision", cur->revision},
            {"note", e.what()},
            {"content", readText(dir / (format == "yaml" ? kExtrinsicsYaml : kExtrinsicsJson))}};
  } catch (const InputError& e) {
    return {{"ok", false}, {"error", e.what()}};
  }
}

std::string kalibrCamchain(const ExtrinsicsSolution& s) {
  std::ostringstream y;
  y.precision(17);
  y << "# Kalibr camchain exported by spancald (T_cn_cnm1 maps camera n-1 into camera n, m)\n";
  y << "# Kalibr numbers cameras from cam0; spancal's names are in each rostopic and below.\n";
  const Pose* previous = nullptr;
  for (std::size_t n = 0; n < s.cameras.size(); ++n) {
    const auto& c = s.cameras[n];
    // The intrinsics the extrinsics were solved with: the result record's.
    const CameraIntrinsics& k = c.intrinsics;
    if (k.dist.k3 != 0 || k.skew != 0)
      throw InputError("export: camera '" + c.camera +
                       "' has k3 or skew, which Kalibr's pinhole-radtan model cannot express");
    y << "# cam" << n << " = spancal camera '" << c.camera << "', intrinsics "
      << intrinsicsSource(c) << "\n";
    y << "cam" << n << ":\n";
    y << "  camera_model: pinhole\n";
    y << "  intrinsics: [" << k.fx << ", " << k.fy << ", " << k.cx << ", " << k.cy << "]\n";
    y << "  distortion_model: radtan\n";
    y << "  distortion_coeffs: [" << k.dist.k1 << ", " << k.dist.k2 << ", " << k.dist.p1 << ", "
      << k.dist.p2 << "]\n";
    y << "  resolution: [" << k.width << ", " << k.height << "]\n";
    y << "  rostopic: /" << c.camera << "/image_raw\n";
    if (previous) {
      // T_cn_cnm1 = T_cn_base * T_base_cnm1; translations in metres as Kalibr expects.
      Eigen::Matrix4d T = (c.T_base_cam.inverse() * *previous).matrix();
      T.block<3, 1>(0, 3) /= 1000.0;
      y << "  T_cn_cnm1:\n";
      for (int r = 0; r < 4; ++r)
        y << "  - [" << T(r, 0) << ", " << T(r, 1) << ", " << T(r, 2) << ", " << T(r, 3) << "]\n";
    }
    previous = &c.T_base_cam;
  }
  return y.str();
}

}  // namespace spancal::daemon
