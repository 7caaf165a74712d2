#pragma once
// The real implementations of the seams: frame sets from an acquire::CameraRig, the circle
// grid detector of calib/detect and method R's pipeline (calib/pipeline/rod_pipeline.hpp),
// the bar detector and method L's pipeline (calib/pipeline/line_pipeline.hpp).
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include "acquire/rig.hpp"
#include "calib/pipeline/line_pipeline.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "daemon/spancald/config.hpp"
#include "daemon/spancald/seams.hpp"

namespace spancal::daemon {

// Converts one frame to an 8/16-bit single-channel image (a copy: frames go back to the
// stream at once).
cv::Mat frameToMat(const acquire::Frame& f);

// Frame sets from a CameraRig that this source owns. A camera missing at start does not stop
// the service: the source keeps trying to start the rig (with backoff) and meanwhile reports
// every camera that could not be opened, with the reason, so a session is refused naming it.
// Once running, the rig's own reconnect thread handles cameras lost mid-session.
struct RigStartRetry {
  std::chrono::milliseconds initial{1000};
  std::chrono::milliseconds max{30000};
};

class RigFrameSource : public FrameSource {
 public:
  // Camera i of the rig is names[i]; openers (optional) open camera i instead of its selector
  // (fake cameras). Tries to start the rig at once and never throws for a missing camera.
  RigFrameSource(acquire::RigConfig rig, std::vector<std::string> names,
                 std::chrono::milliseconds timeout, std::vector<acquire::CameraOpener> openers = {},
                 RigStartRetry retry = {});
  ~RigFrameSource() override;
  RigFrameSource(const RigFrameSource&) = delete;
  RigFrameSource& operator=(const RigFrameSource&) = delete;

  std::vector<CapturedImage> capture(const act::Capture& shot) override;
  std::map<std::string, std::string> unavailable() const override;
  bool running() const;
  std::shared_ptr<acquire::CameraRig> rig() const;  // null until started

 private:
  bool tryStart();  // true when the rig runs
  void retryLoop();

  acquire::RigConfig config_;
  std::vector<std::string> names_;
  std::chrono::milliseconds timeout_;
  std::vector<acquire::CameraOpener> openers_;
  RigStartRetry retry_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::shared_ptr<acquire::CameraRig> rig_;
  std::map<std::string, std::string> missing_;  // while the rig is not running
  std::thread retry_thread_;
};

class GridDetector : public TargetDetector {
 public:
  explicit GridDetector(const DaemonConfig& config);
  ViewOutcome detect(const std::string& camera, const cv::Mat& image) const override;

 private:
  CircleGridTarget target_;
  std::map<std::string, CameraIntrinsics> intrinsics_;
};

// Method L: the bar (calib/line/line_detector.hpp) in the camera's configured range.
class BarDetector : public TargetDetector {
 public:
  explicit BarDetector(const DaemonConfig& config);
  ViewOutcome detect(const std::string& camera, const cv::Mat& image) const override;

 private:
  BarTarget target_;
  std::map<std::string, CameraIntrinsics> intrinsics_;
};

class RodSessionSolver : public SessionSolver {
 public:
  explicit RodSessionSolver(RodPipelineOptions options = {}) : options_(options) {}
  SolveOutcome solve(const Session& session) const override;

 private:
  RodPipelineOptions options_;
};

// Method L's pipeline (calib/pipeline/line_pipeline.hpp): bar detection, linear solution,
// joint bundle adjustment over every camera and placement, leave-one-placement-out.
class LineSessionSolver : public SessionSolver {
 public:
  explicit LineSessionSolver(LinePipelineOptions options = {}) : options_(options) {}
  SolveOutcome solve(const Session& session) const override;

 private:
  LinePipelineOptions options_;
};

// The detector and solver of the configured method.
std::unique_ptr<TargetDetector> makeDetector(const DaemonConfig& config);
std::unique_ptr<SessionSolver> makeSolver(const DaemonConfig& config);

}  // namespace spancal::daemon
