#include "daemon/spancald/real_seams.hpp"

#include <algorithm>
#include <cstring>

#include <spdlog/spdlog.h>

#include "calib/core/error.hpp"
#include "calib/geometry/planar_pose.hpp"
#include "calib/guidance/image_figures.hpp"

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
  if (!tryStart()) retry_thread_ = std::thread([this] { retryLoop(); });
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
  for (std::size_t i = 0; i < config_.cameras.size(); ++i) {
    try {
      acquire::Camera cam(static_cast<int>(i), config_.cameras[i], openers_[i]);
      cam.open(config_.trigger);
      cam.close();
    } catch (const std::exception& e) {
      missing[names_[i]] = std::string("missing at start: ") + e.what();
    }
  }
  if (missing.empty())
    for (const auto& n : names_) missing[n] = "the rig did not start: " + error;
  for (const auto& [cam, why] : missing) spdlog::error("camera {}: {}", cam, why);
  std::lock_guard lock(mutex_);
  missing_ = std::move(missing);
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
    for (const auto& c : d.circles) {
      v.ids.push_back(c.id);
      v.points_px.push_back(c.centre_px);
    }
    addImageFigures(v, image);
    v.reason = d.found() ? "" : "target not found: " + d.reason;
    if (d.found() && opt.camera && d.circles.size() >= 4) {
      std::vector<Eigen::Vector2d> plane;
      for (const auto& c : d.circles) plane.push_back(target_.circle(c.id).centre_target.head<2>());
      try {
        v.T_cam_target = planarPoseInitial(*opt.camera, plane, v.points_px);
      } catch (const SolveError&) {
        // Degenerate homography: the guidance then has no attitude for this view (the solve
        // itself refines every pose and reports such a view).
      }
    }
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

namespace spancal::daemon {

BarDetector::BarDetector(const DaemonConfig& config) : target_(config.bar) {
  for (const auto& c : config.cameras) intrinsics_[c.name] = c.intrinsics;
}

ViewOutcome BarDetector::detect(const std::string& camera, const cv::Mat& image) const {
  ViewOutcome v{camera, false, 0, ""};
  const auto it = intrinsics_.find(camera);
  if (it == intrinsics_.end()) {
    v.reason = "no intrinsics for camera '" + camera + "'";
    return v;
  }
  if (image.cols != it->second.width || image.rows != it->second.height) {
    v.reason = "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
               ", the intrinsics are for " + std::to_string(it->second.width) + "x" +
               std::to_string(it->second.height);
    return v;
  }
  try {
    const LineDetection d = detectBar(image, target_, it->second, camera, 0);
    v.found = true;
    v.points = static_cast<int>(d.view.points.size());
    for (const auto& p : d.view.points) {
      v.ids.push_back(p.id);
      v.points_px.push_back(p.px);
    }
    addImageFigures(v, image);
  } catch (const std::exception& e) {  // SolveError: no consistent bar; InputError: bad image
    v.reason = std::string("bar not found: ") + e.what();
  }
  return v;
}

SolveOutcome LineSessionSolver::solve(const Session& session) const {
  SolveOutcome o;
  try {
    // calib/line's leaveOnePlacementOut fits the held-out placement with every camera of the
    // input, so with three or more cameras in pairs it throws (the held-out pair lacks the
    // third camera). The gate needs only how far the extrinsics move without each placement:
    // re-solve without it, here.
    LinePipelineOptions po = options_;
    po.leave_one_out = false;
    const LinePipelineResult r = solveLineSession(session, po);
    o.solution = r.report.adjusted;
    o.ok = true;
    if (options_.leave_one_out && session.placements.size() >= 3) {
      LineSolveOptions so = po.solver;
      if (so.base_camera.empty()) so.base_camera = session.base_camera;
      const auto full = posesOf(r.report.adjusted);
      o.diagnostics.leave_one_out_run = true;
      for (const auto& left : session.placements) {
        LineSolveInput rest = r.input;
        std::erase_if(rest.views, [&](const BarView& v) { return v.placement == left.index; });
        for (const auto& [name, T] : posesOf(solveLineDetailed(rest, so).adjusted)) {
          const PoseDifference d = poseDifference(full.at(name), T);
          o.diagnostics.leave_one_out_arcsec =
              std::max(o.diagnostics.leave_one_out_arcsec, d.rotation_arcsec);
          o.diagnostics.leave_one_out_mm =
              std::max(o.diagnostics.leave_one_out_mm, d.translation_mm);
        }
      }
    }
  } catch (const std::exception& e) {
    o.ok = false;
    o.error = e.what();
  }
  return o;
}

std::unique_ptr<TargetDetector> makeDetector(const DaemonConfig& config) {
  if (config.method == Method::L) return std::make_unique<BarDetector>(config);
  return std::make_unique<GridDetector>(config);
}

std::unique_ptr<SessionSolver> makeSolver(const DaemonConfig& config) {
  if (config.method == Method::L) return std::make_unique<LineSessionSolver>();
  return std::make_unique<RodSessionSolver>();
}

}  // namespace spancal::daemon
