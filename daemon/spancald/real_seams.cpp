#include "daemon/spancald/real_seams.hpp"

#include <cstring>

#include "calib/core/error.hpp"

namespace spancal::daemon {

cv::Mat frameToMat(const acquire::Frame& f) {
  const auto& i = f.info();
  const int type = i.format == acquire::PixelFormat::Mono8 ? CV_8UC1 : CV_16UC1;
  cv::Mat m(i.height, i.width, type);
  const std::size_t bytes = m.total() * m.elemSize();
  if (f.bytes().size() < bytes) return {};
  std::memcpy(m.data, f.bytes().data(), bytes);
  return m;
}

RigFrameSource::RigFrameSource(acquire::CameraRig& rig, std::vector<std::string> names,
                               std::chrono::milliseconds timeout)
    : rig_(rig), names_(std::move(names)), timeout_(timeout) {}

std::vector<CapturedImage> RigFrameSource::capture(const act::Capture& shot) {
  // Sets left from an earlier (cancelled) capture are not this shot's.
  while (rig_.next_set(std::chrono::nanoseconds(0))) {
  }
  const acquire::TriggerReport report = rig_.trigger();
  std::optional<acquire::FrameSet> set;
  const auto deadline = std::chrono::steady_clock::now() + timeout_;
  while (std::chrono::steady_clock::now() < deadline) {
    set = rig_.next_set(deadline - std::chrono::steady_clock::now());
    if (!set || set->sequence >= report.sequence) break;
  }
  std::vector<CapturedImage> out;
  for (const auto& name : shot.cameras) {
    CapturedImage img{name, {}, {}};
    int i = -1;
    for (std::size_t k = 0; k < names_.size(); ++k)
      if (names_[k] == name) i = static_cast<int>(k);
    if (i < 0) {
      img.missing = "not a camera of the rig";
    } else if (!set || set->sequence != report.sequence) {
      img.missing = "no frame set within " + std::to_string(timeout_.count()) + " ms";
    } else {
      const auto& f = set->frames[static_cast<std::size_t>(i)];
      for (const auto& m : set->missing)
        if (m.camera == i) img.missing = m.reason;
      if (img.missing.empty() && f.ok()) img.image = frameToMat(f);
      if (img.image.empty() && img.missing.empty()) img.missing = "frame unusable";
    }
    out.push_back(std::move(img));
  }
  return out;
}

std::map<std::string, std::string> RigFrameSource::unavailable() const {
  std::map<std::string, std::string> out;
  for (std::size_t k = 0; k < names_.size(); ++k)
    if (!rig_.camera_available(static_cast<int>(k))) out[names_[k]] = "lost, reconnecting";
  return out;
}

GridDetector::GridDetector(const DaemonConfig& config) : target_(config.grid) {
  for (const auto& c : config.cameras) intrinsics_[c.name] = c.intrinsics;
}

ViewOutcome GridDetector::detect(const std::string& camera, const cv::Mat& image) const {
  ViewOutcome v{camera, false, 0, ""};
  CircleGridDetectorOptions opt;
  if (const auto it = intrinsics_.find(camera); it != intrinsics_.end()) {
    opt.camera = it->second;
    if (image.cols != it->second.width || image.rows != it->second.height) {
      v.reason = "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                 ", the intrinsics are for " + std::to_string(it->second.width) + "x" +
                 std::to_string(it->second.height);
      return v;
    }
  }
  try {
    const CircleGridDetection d = detectCircleGrid(image, target_, opt);
    v.found = d.found();
    v.points = static_cast<int>(d.circles.size());
    v.reason = d.found() ? "" : "target not found: " + d.reason;
  } catch (const InputError& e) {
    v.reason = e.what();
  }
  return v;
}

SolveOutcome RodSessionSolver::solve(const Session& session) const {
  SolveOutcome o;
  try {
    const RodPipelineResult r = solveRodSession(session, options_);
    o.solution = r.joint.extrinsics;
    o.ok = true;
    if (options_.leave_one_out && session.placements.size() >= 2) {
      o.diagnostics.leave_one_out_run = true;
      o.diagnostics.leave_one_out_arcsec = r.leave_one_out.max_shift_arcsec;
      o.diagnostics.leave_one_out_mm = r.leave_one_out.max_shift_mm;
    }
  } catch (const std::exception& e) {
    o.error = e.what();
  }
  return o;
}

}  // namespace spancal::daemon
