#pragma once
// One face for both methods. A CalibrationMethod detects its target in a view and calibrates a
// session; the code around it — the offline tool, the daemon, the report — is written once
// against this interface (in the spirit of COLMAP's estimators and controllers) and never asks
// which method it holds. The registry, calibrationMethod(), is the one place that does.
//
//   target --detector()--> ViewDetector (the target's geometry built once)
//   image --ViewDetector::detect()--> ViewDetection (a refusal is a value, with the reason)
//   session --detectSession()--> SessionDetections (calib/pipeline/session_detection.hpp: the
//   views detected once; the service hands over those it made shot by shot)
//   session + detections --calibrate()--> CalibrationResult: the result record (solution +
//   covariance, the stages, checks, per-view residuals; calib/pipeline/result_records.hpp), what is
//   written as solution.json and what the summary and the report are built from (no second solve)
//   check session + committed extrinsics --check()--> SessionCheck (has the rig moved?
//   calib/check; nothing is written)
//   --simulateRig()--> a rendered rig of the method's target (the daemon's demo and tests)
// Names and facts that need no computation (the name in files, the guidance rules, the
// residual's dof split, the demo's defaults) are the table of calib/core/method.hpp; what a
// method's part of the files holds is calib/io/method_parts.hpp.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "calib/check/check_session.hpp"
#include "calib/core/camera.hpp"
#include "calib/core/extrinsics.hpp"
#include "calib/core/pose.hpp"
#include "calib/io/result_record.hpp"
#include "calib/io/session.hpp"
#include "calib/optim/observation.hpp"
#include "calib/pipeline/session_detection.hpp"
#include "calib/sim/rig_simulation.hpp"

namespace spancal {

// The target of a session or a configuration; each method reads its own part.
struct TargetSpec {
  CircleGridTargetConfig grid;  // method R
  BarTargetConfig bar;          // method L
};

struct CalibrationOptions {
  bool leave_one_out = true;
  // Method R: centres modelled as projected circle centres (the papers' biased model) instead
  // of the imaged disc's centroid (docs/accuracy.md).
  bool projected_centre_model = false;
  // Threads for the views' detection (calibrateSession) and leave-one-out (0: every core); the
  // result is the same on any number.
  int threads = 0;
};

// What calibrate() returns: the result record and nothing method-specific. The record
// (calib/io/result_record.hpp) carries what any reader needs — the solution with each camera's
// model, the solve's stages, every check as generic findings, the views with their residuals
// — so the offline tool's summary, the report and the service read one type whatever the
// method. It is what `spancal solve` and the service write as solution.json.
struct CalibrationResult {
  ResultRecord record;
};

class CalibrationMethod {
 public:
  virtual ~CalibrationMethod() = default;
  virtual Method method() const = 0;
  virtual std::string targetName() const = 0;  // "the target", "the bar": for messages
  // The detector of this method's part of `target`. Throws InputError when that part cannot
  // describe a target.
  virtual std::unique_ptr<ViewDetector> detector(const TargetSpec& target) const = 0;
  // Circles a view needs to count, unless the configuration says otherwise: a grid's worth for
  // method R; for method L the bar's points within one camera's range.
  virtual int defaultMinPointsPerView() const = 0;
  // The solve of a session from its views' detections (detectSession, or the service's). Reads
  // no image. Throws InputError (session; detections that are not the session's views) or
  // SolveError (what is left cannot determine the extrinsics, naming the camera).
  virtual CalibrationResult calibrate(const Session& session, const SessionDetections& detections,
                                      const CalibrationOptions& options) const = 0;
  // The rig check of a check session against the committed extrinsics (docs/check.md). Throws
  // InputError (session, images, a committed file the check cannot use).
  virtual SessionCheck check(const Session& session, const ExtrinsicsSolution& committed,
                             const RigCheckOptions& options) const = 0;
  // A known rig of this method's target rendered into the session directory `dir`, with its
  // check placements (calib/sim/rig_simulation.hpp): what spancald's demo and end-to-end tests
  // put on their fake cameras.
  virtual std::unique_ptr<RigSimulation> simulateRig(const std::filesystem::path& dir,
                                                     const RigSimOptions& options) const = 0;
};

// The registry: the method of a session or configuration. A lookup in its list of methods
// (the table's order, calib/core/method.hpp); throws std::logic_error for a Method not in it.
const CalibrationMethod& calibrationMethod(Method m);

inline SessionCheck checkSession(const Session& s, const ExtrinsicsSolution& committed,
                                 const RigCheckOptions& o = {}) {
  return calibrationMethod(s.method).check(s, committed, o);
}

// The views detected with the session's intrinsics, then calibrate(). Throws InputError for an
// unreadable image too.
CalibrationResult calibrateSession(const Session& s, const CalibrationOptions& o = {});

}  // namespace spancal
