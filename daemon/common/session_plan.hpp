#pragma once
// What a calibration session is asked to do, apart from the devices: the placement plan, the
// quality gates, the operator guidance's limits and the session's behaviour. The pure session
// machine (session_machine.hpp) needs only these; the daemon's configuration (config.hpp) holds
// them next to the cameras, GPIO and paths.
#include <chrono>
#include <string>
#include <vector>

#include "calib/core/method.hpp"
#include "calib/guidance/guidance.hpp"

namespace spancal::daemon {

// One shot of a placement (calib/core/method.hpp): the target seated where `cameras` see it,
// confirmed, then one frame set.
using PlanShot = PlacementShot;
struct PlanPlacement {
  std::string prompt;  // what the operator is told to do
  std::vector<PlanShot> shots;
  // A free view (issue 24; [plan] free_views): the target held freely in front of the one
  // camera of its one shot, for that camera's intrinsics; its 0-based number among the plan's
  // free views (the session's free view index). -1: a placement. Free views follow the
  // placements in the plan.
  int free_view = -1;
  bool isFreeView() const { return free_view >= 0; }
};

struct QualityGates {
  double max_rms_px = 0.5;                // reprojection RMS of the whole fit
  double max_camera_rms_px = 0.8;         // of any one camera
  double max_sigma_rotation_arcsec = 30;  // a camera's 1σ (cameraSigma: the 3-D norm)
  double max_sigma_translation_mm = 1.0;  // a camera's 1σ (docs/conventions.md)
  int min_views_per_camera = 3;           // accepted views per camera (coverage)
  int min_points_per_view = 20;           // circles a view needs to be accepted
  double max_leave_one_out_arcsec = 60;   // worst rotation change leaving one placement out
  double max_leave_one_out_mm = 2.0;      // worst translation change leaving one placement out
};

// Operator guidance on each shot (calib/guidance/guidance.hpp; docs/daemon.md "Guidance"):
// a shot too close to an earlier one, too oblique or blurred is rejected with the reason,
// unless its kind is listed in `warn_only` (then it is accepted with a warning). The coverage
// hints are advice only. `limits.min_points` follows gates.min_points_per_view; not-seen and
// too-few-points are the session machine's own checks.
// The library's limits, but a shot counts as a repeat below 10 px of image shift (not 25): the
// rod's attitudes of a method R plan move the grid only ~20 px in the rendered rigs, while a
// true repeat moves it by the detection noise (~0.1 px).
inline guidance::GuidanceLimits serviceGuidanceLimits() {
  guidance::GuidanceLimits l;
  l.min_image_shift_px = 10;
  return l;
}
struct GuidanceConfig {
  bool enabled = true;
  guidance::GuidanceLimits limits = serviceGuidanceLimits();
  std::vector<guidance::FindingKind> warn_only;
};

struct SessionBehaviour {
  bool auto_commit = true;  // commit when the gates pass (else: `spancal commit`)
  std::chrono::milliseconds confirm_holdoff{500};  // a second confirm this soon is a bounce
  std::chrono::milliseconds frame_timeout{2000};
};

}  // namespace spancal::daemon
