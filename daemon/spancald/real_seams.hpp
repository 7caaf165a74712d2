#pragma once
// The real implementations of the seams: frame sets from an acquire::CameraRig, and the
// configured method's detector and calibration (calib/controller/calibration_method.hpp).
#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

#include "acquire/rig.hpp"
#include "calib/controller/calibration_method.hpp"
#include "daemon/common/config.hpp"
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
  bool refused_ = false;  // a camera refused its configuration: retrying cannot help
  std::thread retry_thread_;
};

// The configured method's detector (calib/controller/calibration_method.hpp) for every camera,
// with the image figures the guidance uses.
class MethodDetector : public TargetDetector {
 public:
  explicit MethodDetector(const DaemonConfig& config);
  ViewOutcome detect(const std::string& camera, const cv::Mat& image) const override;

 private:
  std::unique_ptr<ViewDetector> detector_;
  std::map<std::string, CameraIntrinsics> intrinsics_;
};

// Calibrates a recorded session by its method from the detections the service made as the shots
// came (CalibrationMethod::calibrate: no image is read again); the outcome carries the whole
// result, so the report is built from it.
class MethodSolver : public SessionSolver {
 public:
  explicit MethodSolver(CalibrationOptions options = {}) : options_(options) {}
  SolveOutcome solve(const Session& session, const SessionDetections& detections) const override;

 private:
  CalibrationOptions options_;
};

// The detector and solver of the configured method.
std::unique_ptr<TargetDetector> makeDetector(const DaemonConfig& config);
std::unique_ptr<SessionSolver> makeSolver(const DaemonConfig& config);

}  // namespace spancal::daemon
