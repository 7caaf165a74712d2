#pragma once
// A check session on disk (docs/session-format.md) against a committed extrinsics file: detect
// every view (detectSession, with the committed camera models), then the method's rig check (method
// R: rig_check.hpp, method L: line_check.hpp). Reads images, writes nothing; the caller records the
// result (checkToJson) — a check never touches the extrinsics. The method's choice is
// CalibrationMethod::check() (calib/controller/calibration_method.hpp).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/check/rig_check.hpp"
#include "calib/io/session.hpp"
#include "calib/pipeline/session_detection.hpp"

namespace spancal {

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
  SessionDetections detections;  // detected with the check's camera models
  std::vector<CheckCommittedInput> committed_inputs;
};

// A view's centre 1σ as the check weighs it and records it (check.json, the check report): the
// RMS of the detector's predicted 1σ of its centres; 0 for a view whose target was not found.
double checkCentreSigmaPx(const DetectedView& view);

// Throws InputError for a session that is not method R, unreadable images, or a committed file
// the check cannot use (rig_check.hpp). A camera whose every view was refused is "cannot tell",
// with the detector's reason.
SessionCheck checkRodSession(const Session& session, const ExtrinsicsSolution& committed,
                             const RigCheckOptions& options = {});

// The same for a method-L session (the bar, line_detector.hpp): a view whose bar is not found
// is listed with the detector's reason.
SessionCheck checkLineSession(const Session& session, const ExtrinsicsSolution& committed,
                              const RigCheckOptions& options = {});

// The check's record (docs/session-format.md, check.json).
nlohmann::json checkToJson(const SessionCheck& check, const std::string& committed_file,
                           int committed_revision);

}  // namespace spancal
