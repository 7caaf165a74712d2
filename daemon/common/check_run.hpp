#pragma once
// spancald's check session (docs/check.md): the [check] section of the configuration, the
// check's plan, and the run of a recorded check session against the committed revision —
// detection and calib/check's rig check, its record (check.json) and report page (check.html)
// in the session folder. Nothing is committed; the extrinsics file is only read.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/io/session.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/toml_node.hpp"

namespace spancal::daemon {

// [check] false_alarm (0 < α < 1), min_points (>= 1, method R), min_bar_points (>= 3, method L),
// placements (1 .. plan size; method L: per set of cameras the plan places the bar for). Throws
// InputError at the key.
void parseCheckSection(const TomlNode& check, DaemonConfig& config);

struct CheckRun {
  bool ok = false;  // false: the check could not be made (error says why)
  std::string error;
  std::string verdict;  // checkVerdictName()
  std::string summary;
  nlohmann::json status;  // what `status` shows as last_check
};

// Runs the check of `session` (recorded by the service) against the committed revision in
// `revision_dir` (revision `revision`), read through readCommittedResult: the camera models,
// T_base_cam and covariances of its result record. A revision without one (committed by an
// older spancald) is refused, saying so. Writes check.json and check.html into the session
// folder and logs each camera's answer. Never throws.
CheckRun runCheckSession(const Session& session, const std::filesystem::path& revision_dir,
                         int revision, const CheckConfig& config);

// The last check's answer across restarts: `status` shows it until the next check, and the
// service keeps it in <sessions dir>/last_check.json (kLastCheckFile). Saving logs a failure and
// never throws; loading gives null when there is none, and logs and ignores a file it cannot
// read; a loaded answer carries "before_restart": true and "note" saying so.
inline constexpr const char* kLastCheckFile = "last_check.json";
void saveLastCheck(const std::filesystem::path& sessions_dir, const nlohmann::json& status);
nlohmann::json loadLastCheck(const std::filesystem::path& sessions_dir);

}  // namespace spancal::daemon
