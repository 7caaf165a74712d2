#pragma once
// A check session on disk (docs/session-format.md, method R) against a committed extrinsics
// file: detect every view, then the rig check (rig_check.hpp). Reads images, writes nothing;
// the caller records the result (checkToJson) — a check never touches the extrinsics.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/check/rig_check.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/io/session.hpp"

namespace spancal {

struct CheckViewDetection {
  int placement = 0;
  std::string camera, image;
  bool found = false;
  std::string reason;  // why the view was refused
  int circles = 0;
  double centre_sigma_px = 0;  // RMS of the detector's predicted centre σ
};

struct SessionCheck {
  RigCheck check;
  std::vector<CheckViewDetection> detections;
};

// Throws InputError for a session that is not method R, unreadable images, or a committed file
// the check cannot use (rig_check.hpp). A camera whose every view was refused is "cannot tell",
// with the detector's reason.
SessionCheck checkRodSession(const Session& session, const ExtrinsicsSolution& committed,
                             const RigCheckOptions& options = {},
                             const CircleGridDetectorOptions& detector = {});

// The check's record (docs/session-format.md, check.json).
nlohmann::json checkToJson(const SessionCheck& check, const std::string& committed_file,
                           int committed_revision);

}  // namespace spancal
