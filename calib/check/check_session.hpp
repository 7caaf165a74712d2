#pragma once
// A check session on disk (docs/session-format.md) against a committed extrinsics file: detect
// every view, then the method's rig check (method R: rig_check.hpp, method L: line_check.hpp).
// Reads images, writes nothing; the caller records the result (checkToJson) — a check never
// touches the extrinsics. The method's choice is CalibrationMethod::check()
// (calib/pipeline/calibration_method.hpp).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/check/rig_check.hpp"
#include "calib/detect/circle_grid_detector.hpp"
#include "calib/io/session.hpp"
#include "calib/line/line_detector.hpp"

namespace spancal {

struct CheckViewDetection {
  int placement = 0;
  std::string camera, image;
  bool found = false;
  std::string reason;          // why the view was refused
  int circles = 0;             // circles (method R) or bar points (method L) detected
  double centre_sigma_px = 0;  // RMS of the detector's predicted centre σ
};

// What the check held of the committed calibration, per committed camera (check.json's
// committed_inputs): its T_base_cam, the camera model the check used (the committed one:
// check_inputs.hpp) and the covariance its change is tested against.
struct CheckCommittedInput {
  std::string camera;
  Pose T_base_cam = Pose::Identity();
  CameraIntrinsics intrinsics;
  std::string intrinsics_source;  // refined | given (committed), check session (none committed)
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
};

struct SessionCheck {
  std::string method;  // "R", "L"
  RigCheck check;
  std::vector<CheckViewDetection> detections;
  std::vector<CheckCommittedInput> committed_inputs;
};

// Throws InputError for a session that is not method R, unreadable images, or a committed file
// the check cannot use (rig_check.hpp). A camera whose every view was refused is "cannot tell",
// with the detector's reason.
SessionCheck checkRodSession(const Session& session, const ExtrinsicsSolution& committed,
                             const RigCheckOptions& options = {},
                             const CircleGridDetectorOptions& detector = {});

// The same for a method-L session (the bar, line_detector.hpp): a view whose bar is not found
// is listed with the detector's reason.
SessionCheck checkLineSession(const Session& session, const ExtrinsicsSolution& committed,
                              const RigCheckOptions& options = {},
                              const LineDetectorOptions& detector = {});

// The check's record (docs/session-format.md, check.json).
nlohmann::json checkToJson(const SessionCheck& check, const std::string& committed_file,
                           int committed_revision);

}  // namespace spancal
