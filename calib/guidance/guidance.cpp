#include "calib/guidance/guidance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>

#include <Eigen/Geometry>

namespace spancal::guidance {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

std::string fmt(const char* f, double a, double b = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

const ViewObservation* viewOf(const PlacementObservation& p, const std::string& camera) {
  for (const auto& v : p.views)
    if (v.camera == camera) return &v;
  return nullptr;
}

// RMS image shift of the points both views saw (NaN when fewer than 3 in common).
double imageShift(const ViewObservation& a, const ViewObservation& b) {
  std::map<int, Eigen::Vector2d> pa;
  for (size_t i = 0; i < a.ids.size() && i < a.points_px.size(); ++i) pa[a.ids[i]] = a.points_px[i];
  double ss = 0;
  int n = 0;
  for (size_t i = 0; i < b.ids.size() && i < b.points_px.size(); ++i) {
    const auto it = pa.find(b.ids[i]);
    if (it == pa.end()) continue;
    ss += (it->second - b.points_px[i]).squaredNorm();
    ++n;
  }
  return n >= 3 ? std::sqrt(ss / n) : std::numeric_limits<double>::quiet_NaN();
}

// Direction of the points' principal axis in the image, radians in [0, pi).
std::optional<double> imageDirection(const ViewObservation& v) {
  if (v.points_px.size() < 2) return std::nullopt;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : v.points_px) mean += p;
  mean /= double(v.points_px.size());
  Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
  for (const auto& p : v.points_px) c += (p - mean) * (p - mean).transpose();
  const double a = 0.5 * std::atan2(2 * c(0, 1), c(0, 0) - c(1, 1));
  return a < 0 ? a + std::numbers::pi : a;
}

}  // namespace

std::string toString(FindingKind k) {
  switch (k) {
    case FindingKind::NotSeen:
      return "not_seen";
    case FindingKind::TooFewPoints:
      return "too_few_points";
    case FindingKind::TooOblique:
      return "too_oblique";
    case FindingKind::Blurred:
      return "blurred";
    case FindingKind::TooClose:
      return "too_close";
    case FindingKind::Missing:
      return "missing";
  }
  return "?";
}

double obliquityDeg(const Pose& T_cam_target) {
  const Eigen::Vector3d n = T_cam_target.linear().col(2);
  const Eigen::Vector3d ray = T_cam_target.translation().normalized();
  return std::acos(std::min(1.0, std::abs(n.dot(ray)))) * kDeg;
}

std::string PlacementAssessment::summary() const {
  if (findings.empty()) return "good";
  std::string s;
  for (const auto& f : findings) s += (s.empty() ? "" : "; ") + f.reason;
  return s;
}

PlacementAssessment assessPlacement(const PlacementObservation& current,
                                    const std::vector<PlacementObservation>& accepted,
                                    const std::vector<std::string>& expected,
                                    const GuidanceLimits& L) {
  PlacementAssessment a;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto add = [&](FindingKind k, const std::string& cam, double value, double limit,
                 const std::string& reason) {
    a.findings.push_back({k, cam, value, limit, reason});
  };
  std::vector<const ViewObservation*> usable;
  for (const auto& cam : expected) {
    PlacementAssessment::ViewFigures fig{cam, 0, nan, nan};
    const ViewObservation* v = viewOf(current, cam);
    if (!v || !v->found) {
      add(FindingKind::NotSeen, cam, 0, 0,
          "target not seen by camera " + cam +
              (v && !v->detector_reason.empty() ? " (" + v->detector_reason + ")" : ""));
      a.views.push_back(fig);
      continue;
    }
    fig.points = static_cast<int>(v->points_px.size());
    if (fig.points < L.min_points)
      add(FindingKind::TooFewPoints, cam, fig.points, L.min_points,
          "camera " + cam + " sees only " + std::to_string(fig.points) + " points (needs " +
              std::to_string(L.min_points) + "): bring the whole target into its view");
    if (v->T_cam_target) {
      fig.obliquity_deg = obliquityDeg(*v->T_cam_target);
      if (fig.obliquity_deg > L.max_obliquity_deg)
        add(FindingKind::TooOblique, cam, fig.obliquity_deg, L.max_obliquity_deg,
            "too oblique for camera " + cam +
                fmt(": the target is turned %.0f° from facing it (limit %.0f°)", fig.obliquity_deg,
                    L.max_obliquity_deg));
    }
    if (v->edge_sigma_px) {
      fig.edge_sigma_px = *v->edge_sigma_px;
      if (fig.edge_sigma_px > L.max_edge_sigma_px)
        add(FindingKind::Blurred, cam, fig.edge_sigma_px, L.max_edge_sigma_px,
            "blurred in camera " + cam +
                fmt(": edge σ %.1f px (limit %.1f px): hold the target still, check focus",
                    fig.edge_sigma_px, L.max_edge_sigma_px));
    }
    usable.push_back(v);
    a.views.push_back(fig);
  }
  // Too close to an earlier placement: every camera that saw both says so (poses when both
  // have one, else the image shift of the common points).
  double best = std::numeric_limits<double>::infinity();
  for (const auto& earlier : accepted) {
    bool all_close = !usable.empty();
    bool compared = false;
    double rot = 0, trans = 0, shift = 0;
    for (const ViewObservation* v : usable) {
      const ViewObservation* e = viewOf(earlier, v->camera);
      if (!e || !e->found) continue;
      bool close = false;
      if (v->T_cam_target && e->T_cam_target) {
        const PoseDifference d = poseDifference(*e->T_cam_target, *v->T_cam_target);
        rot = std::max(rot, d.rotation_arcsec / 3600.0);
        trans = std::max(trans,
                         (e->T_cam_target->translation() - v->T_cam_target->translation()).norm());
        close = d.rotation_arcsec / 3600.0 < L.min_rotation_change_deg &&
                (e->T_cam_target->translation() - v->T_cam_target->translation()).norm() <
                    L.min_translation_change_mm;
      } else {
        const double s = imageShift(*e, *v);
        if (std::isnan(s)) {
          all_close = false;
          continue;
        }
        shift = std::max(shift, s);
        close = s < L.min_image_shift_px;
      }
      compared = true;
      all_close = all_close && close;
    }
    if (!compared) continue;
    const double score = rot / L.min_rotation_change_deg + trans / L.min_translation_change_mm +
                         shift / L.min_image_shift_px;
    if (score < best) {
      best = score;
      a.closest_placement = earlier.placement;
      a.closest_rotation_deg = rot;
      a.closest_translation_mm = trans;
      a.closest_image_shift_px = shift;
    }
    if (all_close) {
      std::string why = "too close to placement " + std::to_string(earlier.placement) + " (";
      why += rot > 0 || trans > 0 ? fmt("%.1f° and %.0f mm apart", rot, trans)
                                  : fmt("the points moved %.0f px", shift);
      why += fmt("; move or turn the target by at least %.0f° or %.0f mm)",
                 L.min_rotation_change_deg, L.min_translation_change_mm);
      add(FindingKind::TooClose, "", rot > 0 ? rot : shift,
          rot > 0 ? L.min_rotation_change_deg : L.min_image_shift_px, why);
      break;
    }
  }
  a.accept = a.findings.empty();
  return a;
}

int gridCell(const Eigen::Vector2d& px, int width, int height, int grid) {
  const int c = std::clamp(int(std::floor((px.x() + 0.5) / width * grid)), 0, grid - 1);
  const int r = std::clamp(int(std::floor((px.y() + 0.5) / height * grid)), 0, grid - 1);
  return r * grid + c;
}

std::string cellName(int cell, int grid) {
  const int r = cell / grid, c = cell % grid;
  if (grid == 3) {
    static const char* rows[] = {"top", "middle", "bottom"};
    static const char* cols[] = {"left", "centre", "right"};
    return std::string(rows[r]) + " " + cols[c];
  }
  return "row " + std::to_string(r + 1) + " col " + std::to_string(c + 1);
}

CoverageReport assessCoverage(const std::vector<PlacementObservation>& accepted,
                              const std::vector<CameraFrame>& cameras, const GuidanceLimits& L) {
  CoverageReport rep;
  for (const auto& cam : cameras) {
    CameraCoverage cc;
    cc.camera = cam.camera;
    cc.grid = L.grid;
    cc.counts.assign(static_cast<size_t>(L.grid * L.grid), 0);
    std::vector<Pose> poses;
    std::vector<double> dirs;
    int views = 0;
    for (const auto& p : accepted) {
      const ViewObservation* v = viewOf(p, cam.camera);
      if (!v || !v->found) continue;
      ++views;
      for (const auto& q : v->points_px)
        ++cc.counts[static_cast<size_t>(gridCell(q, cam.width, cam.height, L.grid))];
      if (v->T_cam_target) poses.push_back(*v->T_cam_target);
      if (const auto d = imageDirection(*v)) dirs.push_back(*d);
    }
    for (int i = 0; i < L.grid * L.grid; ++i)
      if (cc.counts[static_cast<size_t>(i)] == 0) cc.empty_cells.push_back(cellName(i, L.grid));
    if (views == 0) {
      cc.hints.push_back("camera " + cam.camera + " has no accepted view yet");
    } else if (!cc.empty_cells.empty()) {
      std::string cells;
      for (const auto& c : cc.empty_cells) cells += (cells.empty() ? "" : ", ") + c;
      cc.hints.push_back("camera " + cam.camera + ": no point yet in the " + cells +
                         " of the image; place the target so that it reaches there");
    }
    cc.attitude_from_pose = poses.size() == static_cast<size_t>(views) && !poses.empty();
    if (cc.attitude_from_pose) {
      for (size_t i = 0; i < poses.size(); ++i)
        for (size_t j = i + 1; j < poses.size(); ++j)
          cc.attitude_spread_deg = std::max(
              cc.attitude_spread_deg,
              rotationAngleArcsec(poses[i].linear().transpose() * poses[j].linear()) / 3600.0);
    } else {
      for (size_t i = 0; i < dirs.size(); ++i)
        for (size_t j = i + 1; j < dirs.size(); ++j) {
          double d = std::abs(dirs[i] - dirs[j]) * kDeg;
          cc.attitude_spread_deg = std::max(cc.attitude_spread_deg, std::min(d, 180 - d));
        }
    }
    if (views >= 1 && cc.attitude_spread_deg < L.min_attitude_spread_deg)
      cc.hints.push_back(
          "camera " + cam.camera +
          fmt(": the attitudes so far differ by only %.0f° (want %.0f°); turn or tilt the target "
              "(the rod about its axis, the bar in the image) for the next placement",
              cc.attitude_spread_deg, L.min_attitude_spread_deg));
    for (const auto& h : cc.hints) rep.hints.push_back(h);
    rep.cameras.push_back(std::move(cc));
  }
  rep.complete = rep.hints.empty();
  return rep;
}

}  // namespace spancal::guidance

namespace spancal::guidance {

double twistDeg(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b,
                const Eigen::Vector3d& axis) {
  const Eigen::Quaterniond q(R_a.transpose() * R_b);
  double t = 2 * std::atan2(q.vec().dot(axis.normalized()), q.w()) * kDeg;
  if (t > 180) t -= 360;
  if (t <= -180) t += 360;
  return t;
}

double rollSpreadDeg(const std::vector<Eigen::Matrix3d>& attitudes, const Eigen::Vector3d& axis) {
  if (attitudes.size() < 2) return 0;
  double lo = 0, hi = 0;
  for (size_t i = 1; i < attitudes.size(); ++i) {
    const double t = twistDeg(attitudes[0], attitudes[i], axis);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  return hi - lo;
}

void assessRollSpread(const std::vector<PlacementObservation>& accepted, const GuidanceLimits& L,
                      CoverageReport& coverage) {
  if (!L.roll_axis_target) return;
  std::vector<std::string> short_of;
  double worst = std::numeric_limits<double>::infinity();
  for (auto& cc : coverage.cameras) {
    std::vector<Eigen::Matrix3d> R;
    for (const auto& p : accepted) {
      const ViewObservation* v = viewOf(p, cc.camera);
      if (v && v->found && v->T_cam_target) R.push_back(v->T_cam_target->linear());
    }
    if (R.empty()) continue;
    cc.roll_spread_deg = rollSpreadDeg(R, *L.roll_axis_target);
    if (cc.roll_spread_deg < L.min_roll_spread_deg) {
      short_of.push_back(cc.camera);
      worst = std::min(worst, cc.roll_spread_deg);
    }
  }
  if (short_of.empty()) return;
  std::string names;
  for (const auto& n : short_of) names += (names.empty() ? "" : ", ") + n;
  const std::string hint =
      std::string(short_of.size() > 1 ? "cameras " : "camera ") + names +
      fmt(": the intrinsics are being refined and the plate has turned about the rod by only "
          "%.0f° so far (want %.0f°); ",
          worst, L.min_roll_spread_deg) +
      fmt("turn the plate about the rod by about ±%.0f° on the next placements, one way and the "
          "other, so that the intrinsics can be told from the extrinsics",
          std::ceil(L.min_roll_spread_deg / 2));
  for (auto& cc : coverage.cameras)
    if (std::find(short_of.begin(), short_of.end(), cc.camera) != short_of.end())
      cc.hints.push_back(hint);
  coverage.hints.push_back(hint);
  coverage.complete = false;
}

void assessBarTurnSpread(const GuidanceLimits& L, CoverageReport& coverage) {
  if (!L.bar_turn_rule) return;
  std::vector<std::string> short_of;
  double worst = std::numeric_limits<double>::infinity();
  for (const auto& cc : coverage.cameras) {
    // No view yet: the coverage says so already.
    if (std::all_of(cc.counts.begin(), cc.counts.end(), [](int n) { return n == 0; })) continue;
    if (cc.attitude_spread_deg < L.min_bar_turn_spread_deg) {
      short_of.push_back(cc.camera);
      worst = std::min(worst, cc.attitude_spread_deg);
    }
  }
  if (short_of.empty()) return;
  std::string names;
  for (const auto& n : short_of) names += (names.empty() ? "" : ", ") + n;
  const std::string hint =
      std::string(short_of.size() > 1 ? "cameras " : "camera ") + names +
      fmt(": the intrinsics are being refined and the bar's direction in the image has turned by "
          "only %.0f° so far (want %.0f°); ",
          worst, L.min_bar_turn_spread_deg) +
      fmt("turn the bar in the image by about ±%.0f° on the next placements, one way and the "
          "other, and tilt it in depth (one end up to 25° nearer the cameras than the other)",
          std::ceil(L.min_bar_turn_spread_deg / 2));
  for (auto& cc : coverage.cameras)
    if (std::find(short_of.begin(), short_of.end(), cc.camera) != short_of.end())
      cc.hints.push_back(hint);
  coverage.hints.push_back(hint);
  coverage.complete = false;
}

}  // namespace spancal::guidance
