#pragma once
// The service's operator guidance: the pure rules of calib/guidance applied to the session's
// shots. Each detected shot is assessed against the shots accepted so far (too close to one,
// too oblique, blurred), and the coverage of the accepted shots says which image regions or
// attitudes are still missing. Data in, data out; the service puts the verdict on the
// session machine judges each detected shot with it, and the service puts the hints into its
// status and events.
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/common/session_plan.hpp"
#include "daemon/spancald/view_outcome.hpp"

namespace spancal::daemon {

// One shot's views as the guidance sees them; `placement` numbers it for the operator
// (1-based plan placement). With `with_pose`, the views carry the plate's pose (method R), which
// the guidance uses for "too oblique". The service passes poses for the shot being judged only:
// "too close" then compares shots by image shift, as without poses, because the pose rule
// (5° and 30 mm) would refuse the rod's small changes of roll between attitudes, which do
// help the solve (docs/daemon.md, Guidance).
guidance::PlacementObservation observationOf(int placement, const std::vector<ViewOutcome>& views,
                                             bool with_pose = false);

struct PlacementVerdict {
  int placement = 0, shot = 0;          // 1-based
  bool assessed = false;                // false: guidance disabled
  std::vector<std::string> rejections;  // reasons that reject the shot
  std::vector<std::string> warnings;    // findings listed in warn_only
  guidance::PlacementAssessment assessment;
};

// `accepted`: (placement, shot) pairs (0-based) and their views, as the session machine holds
// them. Not-seen and too-few-points findings are left out: the session machine checks those
// with the same limit and its own wording.
PlacementVerdict judgePlacement(const GuidanceConfig& config, int placement, int shot,
                                const std::vector<ViewOutcome>& views,
                                const std::vector<std::string>& expected,
                                const std::vector<std::pair<int, int>>& accepted_shots,
                                const std::vector<std::vector<ViewOutcome>>& accepted_views);

// Coverage of the accepted shots over every camera of the rig (`frames`: name and image size,
// from its intrinsics).
guidance::CoverageReport coverageOf(const GuidanceConfig& config,
                                    const std::vector<guidance::CameraFrame>& frames,
                                    const std::vector<std::pair<int, int>>& accepted_shots,
                                    const std::vector<std::vector<ViewOutcome>>& accepted_views);

// The hints of `coverage` a later shot can still follow: those of the cameras in `to_come` (the
// cameras of the shots not yet taken). A hint after the last shot of a camera ("turn the plate
// … on the next placements" once the plan is complete, or on a check's single placement) cannot
// be acted on, and teaches the operator to ignore hints. `complete` keeps what the coverage is.
guidance::CoverageReport followableHints(guidance::CoverageReport coverage,
                                         const std::vector<std::string>& to_come);

// The prompt of free view k (0-based) of the n of `camera` (issue 24): hold the target freely in
// front of that camera only, and where, tilted how and how near — the schedule freeViewStep()
// gives (calib/intrinsics/free_view_poses.hpp), which covers what makes intrinsics observable:
// every corner and edge of the image (distortion, principal point), tilts of 30-45° about both
// image axes (focal length apart from distance: Zhang 2000), near and far views.
std::string freeViewPrompt(const std::string& camera, int k, int n);

// {"last": {placement, shot, accepted, reasons[], warnings[], closest_placement,
//  closest_image_shift_px}, "coverage_complete", "coverage_hints": [...]}; "last" is null
// before the first detected shot. `reasons`: every reason the shot was rejected for (the
// session machine's and the guidance's), empty when it was accepted.
nlohmann::json guidanceJson(const PlacementVerdict* last, const std::vector<std::string>& reasons,
                            const guidance::CoverageReport& coverage);

}  // namespace spancal::daemon
