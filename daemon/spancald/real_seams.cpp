#include "daemon/spancald/real_seams.hpp"

#include <algorithm>
#include <cstring>

#include <spdlog/spdlog.h>

#include "acquire/errors.hpp"
#include "calib/core/error.hpp"
#include "calib/guidance/image_figures.hpp"
#include "daemon/common/session_report.hpp"

namespace spancal::daemon {

namespace {

// The image size and, when measurable, its blur figure: what the placement guidance needs
// besides the points (docs/daemon.md "Guidance").
void addImageFigures(ViewOutcome& v, const cv::Mat& image) {
  v.width = image.cols;
  v.height = image.rows;
  const guidance::SharpnessFigure s = guidance::measureSharpness(image);
  if (s.measurable) v.edge_sigma_px = s.edge_sigma_px;
}

}  // namespace

cv::Mat frameToMat(const acquire::Frame& f) {
  const auto& i = f.info();
  const int type = i.format == acquire::PixelFormat::Mono8 ? CV_8UC1 : CV_16UC1;
  cv::Mat m(i.height, i.width, type);
  const std::size_t bytes = m.total() * m.elemSize();
  if (f.bytes().size() < bytes) return {};
  std::memcpy(m.data, f.bytes().data(), bytes);
  return m;
}

RigFrameSource::RigFrameSource(acquire::RigConfig rig, std::vector<std::string> names,
                               std::chrono::milliseconds timeout,
                               std::vector<acquire::CameraOpener> openers, RigStartRetry retry)
    : config_(std::move(rig)),
      names_(std::move(names)),
      timeout_(timeout),
      openers_(std::move(openers)),
      retry_(retry) {
  if (names_.size() != config_.cameras.size())
    throw InputError("rig: " + std::to_string(names_.size()) + " names for " +
                     std::to_string(config_.cameras.size()) + " cameras");
  openers_.resize(config_.cameras.size());
  // The service takes one shot at a time and waits `timeout` for it (session.frame_timeout_ms):
  // the rig must wait as long before it closes a set incomplete or refuses a late frame.
  // With the rig's own defaults (200 ms, 50 ms window) the first frame after a start or a
  // reconnect, which a camera delivers late, was lost ("no frame within 200 ms").
  const std::int64_t timeout_ns = std::chrono::nanoseconds(timeout_).count();
  config_.sets.timeout_ns = std::max(config_.sets.timeout_ns, timeout_ns);
  config_.sets.window_ns = std::max(config_.sets.window_ns, timeout_ns);
  if (!tryStart() && !refused_) retry_thread_ = std::thread([this] { retryLoop(); });
}

RigFrameSource::~RigFrameSource() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (retry_thread_.joinable()) retry_thread_.join();
  std::shared_ptr<acquire::CameraRig> rig;
  {
    std::lock_guard lock(mutex_);
    rig = std::move(rig_);
  }
  if (rig) rig->stop();
}

bool RigFrameSource::tryStart() {
  std::string error;
  try {
    auto rig = std::make_shared<acquire::CameraRig>(config_, openers_);
    rig->start();
    std::lock_guard lock(mutex_);
    rig_ = std::move(rig);
    missing_.clear();
    return true;
  } catch (const std::exception& e) {
    error = e.what();
  }
  // Which cameras? Open each alone (the rig names only the first that failed).
  std::map<std::string, std::string> missing;
  bool refused = false;
  for (std::size_t i = 0; i < config_.cameras.size(); ++i) {
    try {
      acquire::Camera cam(static_cast<int>(i), config_.cameras[i], openers_[i]);
      cam.open(config_.trigger);
      cam.close();
    } catch (const acquire::ConfigError& e) {
      // Found, but its settings refused (an image size its intrinsics are not for): the same
      // every time, so it is said as such and not retried (spancald --check reports it too).
      missing[names_[i]] =
          std::string("refused: ") + e.what() + "; fix the configuration and restart spancald";
      refused = true;
    } catch (const std::exception& e) {
      missing[names_[i]] = std::string("missing at start: ") + e.what();
    }
  }
  if (missing.empty())
    for (const auto& n : names_) missing[n] = "the rig did not start: " + error;
  for (const auto& [cam, why] : missing) spdlog::error("camera {}: {}", cam, why);
  std::lock_guard lock(mutex_);
  missing_ = std::move(missing);
  refused_ = refused;
  return false;
}

void RigFrameSource::retryLoop() {
  auto backoff = retry_.initial;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      if (cv_.wait_for(lock, backoff, [&] { return stop_; })) return;
    }
    spdlog::info("rig: trying to start the cameras again");
    if (tryStart()) {
      spdlog::info("rig: every camera is back; sessions can start");
      return;
    }
    if (refused_) return;  // a configuration error now: retrying cannot help
    backoff = std::min(backoff * 2, retry_.max);
  }
}

bool RigFrameSource::running() const {
  std::lock_guard lock(mutex_);
  return rig_ != nullptr;
}

std::shared_ptr<acquire::CameraRig> RigFrameSource::rig() const {
  std::lock_guard lock(mutex_);
  return rig_;
}

std::vector<CapturedImage> RigFrameSource::capture(const act::Capture& shot) {
  const std::shared_ptr<acquire::CameraRig> rig_ptr = rig();
  std::vector<CapturedImage> out;
  if (!rig_ptr) {
    const auto missing = unavailable();
    for (const auto& name : shot.cameras) {
      const auto it = missing.find(name);
      out.push_back({name, {}, it != missing.end() ? it->second : "the rig is not running"});
    }
    return out;
  }
  acquire::CameraRig& rig = *rig_ptr;
  // Sets left from an earlier (cancelled) capture are not this shot's.
  while (rig.next_set(std::chrono::nanoseconds(0))) {
  }
  const acquire::TriggerReport report = rig.trigger();
  std::optional<acquire::FrameSet> set;
  const auto deadline = std::chrono::steady_clock::now() + timeout_;
  while (std::chrono::steady_clock::now() < deadline) {
    set = rig.next_set(deadline - std::chrono::steady_clock::now());
    if (!set || set->sequence >= report.sequence) break;
  }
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
  std::lock_guard lock(mutex_);
  if (!rig_) return missing_;
  std::map<std::string, std::string> out;
  for (std::size_t k = 0; k < names_.size(); ++k)
    if (!rig_->camera_available(static_cast<int>(k))) out[names_[k]] = "lost, reconnecting";
  return out;
}

MethodDetector::MethodDetector(const DaemonConfig& config)
    : detector_(calibrationMethod(config.method).detector({config.grid, config.bar})) {
  for (const auto& c : config.cameras) intrinsics_[c.name] = c.intrinsics;
}

ViewOutcome MethodDetector::detect(const std::string& camera, const cv::Mat& image) const {
  ViewOutcome v{camera, false, 0, ""};
  const auto it = intrinsics_.find(camera);
  if (it == intrinsics_.end()) {
    v.reason = "no intrinsics for camera '" + camera + "'";
    return v;
  }
  const ViewDetection d = detector_->detect(camera, it->second, image);
  v.found = d.found;
  v.reason = d.reason;
  v.points = static_cast<int>(d.circles.size());
  v.circles = d.circles;
  v.T_cam_target = d.T_cam_target;
  if (image.cols == it->second.width && image.rows == it->second.height) addImageFigures(v, image);
  return v;
}

SolveOutcome MethodSolver::solve(const Session& session,
                                 const SessionDetections& detections) const {
  SolveOutcome o;
  try {
    auto result = std::make_shared<CalibrationResult>(
        calibrationMethod(session.method).calibrate(session, detections, options_));
    o.solution = result->record.solution;
    o.diagnostics = diagnosticsOf(*result);
    o.result = std::move(result);
    o.ok = true;
  } catch (const std::exception& e) {
    o.error = e.what();
  }
  return o;
}

std::unique_ptr<TargetDetector> makeDetector(const DaemonConfig& config) {
  return std::make_unique<MethodDetector>(config);
}

std::unique_ptr<SessionSolver> makeSolver(const DaemonConfig& /*config*/) {
  return std::make_unique<MethodSolver>();
}

}  // namespace spancal::daemon
