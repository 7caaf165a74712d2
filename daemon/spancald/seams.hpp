#pragma once
// What the service needs from the outside world, as small interfaces: a frame set from the
// cameras, the target found in one image, a session solved. The real implementations
// (real_seams.hpp: the acquire/ rig, calib/detect, calib/pipeline) and test doubles plug in
// the same way.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "calib/io/session.hpp"
#include "calib/pipeline/session_detection.hpp"
#include "daemon/spancald/session_machine.hpp"

namespace spancal::daemon {

// One camera's image of a frame set, or why there is none.
struct CapturedImage {
  std::string camera;
  cv::Mat image;        // 8- or 16-bit, one channel; empty when missing
  std::string missing;  // "camera lost (…)", "no frame within 2000 ms", …
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Triggers one frame set and returns an image (or the reason) for each camera in `cameras`.
  // Runs on the acquisition thread; must not detect.
  virtual std::vector<CapturedImage> capture(const act::Capture& shot) = 0;
  // Cameras that are not usable right now, with the reason (status reports).
  virtual std::map<std::string, std::string> unavailable() const { return {}; }
};

class TargetDetector {
 public:
  virtual ~TargetDetector() = default;
  // Thread-safe: called for several cameras at once, off the acquisition thread.
  virtual ViewOutcome detect(const std::string& camera, const cv::Mat& image) const = 0;
};

class SessionSolver {
 public:
  virtual ~SessionSolver() = default;
  // Solves a recorded session (session.json and images on disk) from its views' detections, one
  // per view in session order (calib/pipeline/session_detection.hpp): those the detector made
  // when the shots came. Never throws: failures are an outcome with the reason.
  virtual SolveOutcome solve(const Session& session, const SessionDetections& detections) const = 0;
};

}  // namespace spancal::daemon
