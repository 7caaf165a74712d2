#include "daemon/spancald/placement_guidance.hpp"

#include <algorithm>
#include <cmath>

#include "calib/intrinsics/free_view_poses.hpp"

namespace spancal::daemon {

guidance::PlacementObservation observationOf(int placement, const std::vector<ViewOutcome>& views,
                                             bool with_pose) {
  guidance::PlacementObservation p;
  p.placement = placement;
  for (const auto& v : views) {
    guidance::ViewObservation o;
    o.camera = v.camera;
    o.width = v.width;
    o.height = v.height;
    o.found = v.found;
    o.detector_reason = v.reason;
    for (const auto& c : v.circles) {
      o.ids.push_back(c.id);
      o.points_px.push_back(c.centre_px);
    }
    o.edge_sigma_px = v.edge_sigma_px;
    if (with_pose) o.T_cam_target = v.T_cam_target;
    p.views.push_back(std::move(o));
  }
  return p;
}

PlacementVerdict judgePlacement(const GuidanceConfig& config, int placement, int shot,
                                const std::vector<ViewOutcome>& views,
                                const std::vector<std::string>& expected,
                                const std::vector<std::pair<int, int>>& accepted_shots,
                                const std::vector<std::vector<ViewOutcome>>& accepted_views) {
  PlacementVerdict v;
  v.placement = placement + 1;
  v.shot = shot + 1;
  if (!config.enabled) return v;
  v.assessed = true;
  std::vector<guidance::PlacementObservation> earlier;
  for (std::size_t i = 0; i < accepted_shots.size() && i < accepted_views.size(); ++i)
    earlier.push_back(observationOf(accepted_shots[i].first + 1, accepted_views[i]));
  v.assessment = guidance::assessPlacement(observationOf(v.placement, views, true), earlier,
                                           expected, config.limits);
  for (const auto& f : v.assessment.findings) {
    using K = guidance::FindingKind;
    if (f.kind == K::NotSeen || f.kind == K::TooFewPoints) continue;
    const bool warn = std::find(config.warn_only.begin(), config.warn_only.end(), f.kind) !=
                      config.warn_only.end();
    (warn ? v.warnings : v.rejections).push_back(f.reason);
  }
  return v;
}

guidance::CoverageReport coverageOf(const GuidanceConfig& config,
                                    const std::vector<guidance::CameraFrame>& frames,
                                    const std::vector<std::pair<int, int>>& accepted_shots,
                                    const std::vector<std::vector<ViewOutcome>>& accepted_views) {
  std::vector<guidance::PlacementObservation> acc, posed;
  for (std::size_t i = 0; i < accepted_shots.size() && i < accepted_views.size(); ++i) {
    acc.push_back(observationOf(accepted_shots[i].first + 1, accepted_views[i]));
    posed.push_back(observationOf(accepted_shots[i].first + 1, accepted_views[i], true));
  }
  guidance::CoverageReport report = guidance::assessCoverage(acc, frames, config.limits);
  // The turn about the rod needs the plates' poses (method R's detector gives them).
  guidance::assessRollSpread(posed, config.limits, report);
  guidance::assessBarTurnSpread(config.limits, report);
  return report;
}

guidance::CoverageReport followableHints(guidance::CoverageReport coverage,
                                         const std::vector<std::string>& to_come) {
  auto coming = [&](const std::string& c) {
    return std::find(to_come.begin(), to_come.end(), c) != to_come.end();
  };
  std::vector<std::string> kept;
  // A hint naming several cameras (the turn about the rod) is in each one's list: kept while
  // any of them has a shot to come.
  for (const auto& h : coverage.hints) {
    const bool followable =
        std::any_of(coverage.cameras.begin(), coverage.cameras.end(), [&](const auto& cc) {
          return coming(cc.camera) &&
                 std::find(cc.hints.begin(), cc.hints.end(), h) != cc.hints.end();
        });
    if (followable) kept.push_back(h);
  }
  for (auto& cc : coverage.cameras)
    if (!coming(cc.camera)) cc.hints.clear();
  coverage.hints = std::move(kept);
  return coverage;
}

std::string freeViewPrompt(const std::string& camera, int k, int n) {
  const FreeViewStep step = freeViewStep(k);
  static const char* rows[3] = {"top", "middle", "bottom"};
  static const char* cols[3] = {"left", "middle", "right"};
  std::string where;
  if (step.cell_x == 0 && step.cell_y == 0)
    where = "the centre of the image";
  else if (step.cell_x == 0 || step.cell_y == 0)
    where = std::string("the middle of the image's ") +
            (step.cell_x == 0 ? rows[step.cell_y + 1] : cols[step.cell_x + 1]) + " edge";
  else
    where = std::string("the image's ") + rows[step.cell_y + 1] + "-" + cols[step.cell_x + 1] +
            " corner";
  const int axis = static_cast<int>(std::lround(step.tilt_axis_deg)) % 180;
  const std::string tilt = axis == 0    ? "about the image's horizontal axis (top edge towards "
                                          "or away from the camera)"
                           : axis == 90 ? "about the image's vertical axis (left or right edge "
                                          "towards the camera)"
                                        : "about both image axes (one corner towards the camera)";
  const std::string distance = step.distance_factor < 1   ? "nearer than the working distance"
                               : step.distance_factor > 1 ? "farther than the working distance"
                                                          : "at the working distance";
  return "free view " + std::to_string(k + 1) + " of " + std::to_string(n) + " of " + camera +
         " (its intrinsics): hold the target freely in front of " + camera +
         " only, its centre near " + where + ", tilted 30-45° " + tilt + ", " + distance +
         ", the whole target in view and still. Over its free views: every corner and edge of "
         "the image, tilts about both axes, near and far";
}

nlohmann::json guidanceJson(const PlacementVerdict* last, const std::vector<std::string>& reasons,
                            const guidance::CoverageReport& coverage) {
  nlohmann::json j{{"coverage_complete", coverage.complete}, {"coverage_hints", coverage.hints}};
  if (!last) {
    j["last"] = nullptr;
    return j;
  }
  nlohmann::json l{{"placement", last->placement}, {"shot", last->shot},
                   {"accepted", reasons.empty()},  {"assessed", last->assessed},
                   {"reasons", reasons},           {"warnings", last->warnings}};
  if (last->assessment.closest_placement >= 0) {
    l["closest_placement"] = last->assessment.closest_placement;
    l["closest_image_shift_px"] = last->assessment.closest_image_shift_px;
  }
  j["last"] = l;
  return j;
}

}  // namespace spancal::daemon
