#pragma once
// The real implementations of the seams: frame sets from an acquire::CameraRig, the circle
// grid detector of calib/detect, and method R's pipeline (calib/pipeline/rod_pipeline.hpp).
#include <memory>

#include "acquire/rig.hpp"
#include "calib/pipeline/rod_pipeline.hpp"
#include "daemon/spancald/config.hpp"
#include "daemon/spancald/seams.hpp"

namespace spancal::daemon {

// Converts one frame to an 8/16-bit single-channel image (a copy: frames go back to the
// stream at once).
cv::Mat frameToMat(const acquire::Frame& f);

class RigFrameSource : public FrameSource {
 public:
  // The rig is started by the caller; camera i of the rig is config camera i.
  RigFrameSource(acquire::CameraRig& rig, std::vector<std::string> names,
                 std::chrono::milliseconds timeout);
  std::vector<CapturedImage> capture(const act::Capture& shot) override;
  std::map<std::string, std::string> unavailable() const override;

 private:
  acquire::CameraRig& rig_;
  std::vector<std::string> names_;
  std::chrono::milliseconds timeout_;
};

class GridDetector : public TargetDetector {
 public:
  explicit GridDetector(const DaemonConfig& config);
  ViewOutcome detect(const std::string& camera, const cv::Mat& image) const override;

 private:
  CircleGridTarget target_;
  std::map<std::string, CameraIntrinsics> intrinsics_;
};

class RodSessionSolver : public SessionSolver {
 public:
  explicit RodSessionSolver(RodPipelineOptions options = {}) : options_(options) {}
  SolveOutcome solve(const Session& session) const override;

 private:
  RodPipelineOptions options_;
};

}  // namespace spancal::daemon
