#include "daemon/common/check_run.hpp"

#include <spdlog/spdlog.h>

#include "calib/check/check_report.hpp"
#include "calib/check/check_session.hpp"
#include "calib/controller/calibration_method.hpp"
#include "calib/core/error.hpp"
#include "calib/io/atomic_file.hpp"
#include "daemon/common/revision_files.hpp"

#include <fstream>
#include <map>
#include <set>

namespace spancal::daemon {

void parseCheckSection(const TomlNode& t, DaemonConfig& cfg) {
  t.onlyKeys({"false_alarm", "min_points", "min_bar_points", "placements"});
  if (t.has("false_alarm")) {
    const double a = t.at("false_alarm").number();
    if (!(a > 0 && a < 1)) t.at("false_alarm").fail("must lie between 0 and 1 (e.g. 0.01)");
    cfg.check.false_alarm = a;
  }
  if (t.has("min_points")) {
    const std::int64_t n = t.at("min_points").integer();
    if (n < 1 || n > 100000) t.at("min_points").fail("must be between 1 and 100000");
    cfg.check.min_points = static_cast<int>(n);
  }
  if (t.has("min_bar_points")) {
    const std::int64_t n = t.at("min_bar_points").integer();
    if (n < 3 || n > 100000) t.at("min_bar_points").fail("must be between 3 and 100000");
    cfg.check.min_bar_points = static_cast<int>(n);
  }
  if (t.has("placements")) {
    const std::int64_t n = t.at("placements").integer();
    if (n < 1 || n > static_cast<std::int64_t>(cfg.plan.size()))
      t.at("placements")
          .fail("must be between 1 and the plan's " + std::to_string(cfg.plan.size()) +
                " placements (a check runs the first ones)");
    cfg.check.placements = static_cast<int>(n);
  }
}

std::vector<PlanPlacement> checkPlan(const DaemonConfig& config) {
  // Method R: the first placements of the plan (each seen by every pair of pin groups). Method
  // L: a bar placement is seen by the cameras of its shots only, so the first placements of
  // each such set of cameras, in plan order: every camera the plan calibrates is checked.
  std::vector<PlanPlacement> plan;
  std::map<std::set<std::string>, int> taken;
  for (const auto& p : config.plan) {
    if (p.isFreeView()) continue;  // they tell intrinsics, not where a camera is
    std::set<std::string> cams;
    if (methodTraits(config.method).placement_per_camera_set)
      for (const auto& s : p.shots) cams.insert(s.cameras.begin(), s.cameras.end());
    if (taken[cams]++ < config.check.placements) plan.push_back(p);
  }
  for (auto& p : plan) p.prompt = "check placement {k} of {n}: " + p.prompt;
  return plan;
}

CheckRun runCheckSession(const Session& session, const std::filesystem::path& revision_dir,
                         int revision, const CheckConfig& config) {
  CheckRun run;
  try {
    const std::filesystem::path committed_file = revision_dir / kResultRecordFile;
    ExtrinsicsSolution committed;
    try {
      committed = readCommittedResult(revision_dir, revision).record.solution;
    } catch (const RevisionPredatesRecord& e) {
      // Its extrinsics.json may lack the camera models or the covariance given them: a check
      // against it could count twice what it holds, or pair the wrong intrinsics.
      throw InputError(std::string("check refused: ") + e.what() +
                       " (the check tests against the camera models and covariance of the "
                       "revision's result record)");
    }
    RigCheckOptions opt;
    opt.false_alarm_rate = config.false_alarm;
    opt.min_points = config.min_points;
    opt.min_bar_points = config.min_bar_points;
    const SessionCheck c = checkSession(session, committed, opt);
    writeFileAtomically(session.dir / "check.json",
                        checkToJson(c, committed_file.string(), revision).dump(2) + "\n", 0644);
    run.ok = true;
    run.verdict = checkVerdictName(c.check.verdict);
    run.summary = c.check.summary;
    for (const auto& n : c.check.notes) spdlog::warn("check {}: {}", session.id, n);
    nlohmann::json cams = nlohmann::json::array();
    for (const auto& cc : c.check.cameras) {
      if (cc.verdict == CheckVerdict::Holds)
        spdlog::info("check {}: {}", session.id, cc.message);
      else
        spdlog::warn("check {}: {}", session.id, cc.message);
      nlohmann::json j{
          {"name", cc.camera}, {"verdict", checkVerdictName(cc.verdict)}, {"message", cc.message}};
      if (cc.change_determined) {
        j["translation_mm"] = cc.translation_mm;
        j["rotation_arcsec"] = cc.rotation_arcsec;
        j["mahalanobis"] = cc.mahalanobis;
        j["mahalanobis_limit"] = cc.mahalanobis_limit;
        j["change_dof"] = cc.change_dof;
      }
      if (cc.fit_tested) {
        j["fit_ratio"] = cc.fit_ratio;
        j["fit_limit"] = cc.fit_limit;
      }
      cams.push_back(j);
    }
    run.status = {{"session_id", session.id},
                  {"method", c.method},
                  {"verdict", run.verdict},
                  {"summary", run.summary},
                  {"notes", c.check.notes},
                  {"committed_revision", revision},
                  {"placements", c.check.placements},
                  {"record", (session.dir / "check.json").string()},
                  {"cameras", cams}};
    // The page is for reading; a page that cannot be written never changes the answer.
    try {
      writeCheckReport(session.dir / "check.html", c, session, committed_file.string(), revision);
      run.status["report"] = (session.dir / "check.html").string();
    } catch (const std::exception& e) {
      spdlog::warn("check {}: no report page: {}", session.id, e.what());
    }
  } catch (const std::exception& e) {
    run.ok = false;
    run.error = e.what();
    run.summary = e.what();
    run.status = {{"session_id", session.id},
                  {"verdict", "failed"},
                  {"summary", run.error},
                  {"committed_revision", revision}};
  }
  return run;
}

void saveLastCheck(const std::filesystem::path& sessions_dir, const nlohmann::json& status) {
  try {
    writeFileAtomically(sessions_dir / kLastCheckFile, status.dump(2) + "\n", 0644);
  } catch (const std::exception& e) {
    spdlog::warn("cannot keep the last check for a restart: {}", e.what());
  }
}

nlohmann::json loadLastCheck(const std::filesystem::path& sessions_dir) {
  const std::filesystem::path file = sessions_dir / kLastCheckFile;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) return nullptr;
  try {
    // A small file the service wrote; anything large or malformed is not one.
    if (std::filesystem::file_size(file) > (1u << 20)) throw InputError("larger than 1 MiB");
    std::ifstream in(file, std::ios::binary);
    nlohmann::json j = nlohmann::json::parse(in);
    if (!j.is_object() || !j.contains("verdict") || !j["verdict"].is_string() ||
        !j.contains("session_id") || !j["session_id"].is_string())
      throw InputError("not a check's answer (verdict, session_id)");
    j["before_restart"] = true;
    j["note"] = "from before the service restarted (" + file.string() + ")";
    return j;
  } catch (const std::exception& e) {
    spdlog::warn("{}: ignored, not the last check's answer: {}", file.string(), e.what());
    return nullptr;
  }
}

}  // namespace spancal::daemon
