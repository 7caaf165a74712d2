#pragma once
// A known rig rendered for the daemon's demo, its end-to-end tests and the latency benchmark
// (daemon/spancald/demo_rig.hpp): the calibration session written as a session directory, and
// check placements (docs/check.md) rendered apart, again after a camera is moved. Each method
// simulates its own target (rod_session.hpp, line_session.hpp); the daemon asks the method
// (CalibrationMethod::simulateRig) and renders what it returns on its fake cameras without
// asking which method it holds.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "calib/core/pose.hpp"

namespace spancal {

struct RigSimOptions {
  int cameras = 3;
  int placements = 3;
  int check_placements = 0;  // method L: per camera pair, in the plan's order of pairs
  std::uint64_t seed = 11;
  double rod_spacing_mm = 2340;  // method R: distance between neighbouring pin groups
  double blur_sigma_px = 0.8;
  double noise_sigma = 2.0;
};

// A view's image and the shot's group (method R: the pin group; L: "") per (placement,
// camera index).
using RenderedViews = std::map<std::pair<int, int>, std::pair<cv::Mat, std::string>>;

class RigSimulation {
 public:
  virtual ~RigSimulation() = default;
  bool hasCheck() const { return !checkTruth().empty(); }
  // The true T_base_cam the check views are rendered from (empty without check placements).
  virtual std::vector<Pose> checkTruth() const = 0;
  // Moves camera `camera` of the check's rig (the calibration's views are not touched).
  virtual void setCheckTruth(int camera, const Pose& T_base_cam) = 0;
  // The check placements (renumbered from 0) from the check truth; render `render` (0, 1, …)
  // draws image noise of its own and may write into `scratch`/rendered_check_<render>.
  virtual RenderedViews renderCheck(const std::filesystem::path& scratch, int render) const = 0;
};

// Write the calibration session (images, ground_truth.json) into `dir` (which must not exist
// or be empty) and keep what the check placements need. Throw InputError / SolveError when
// the simulation cannot place the target (method L: 2 or 3 cameras only).
std::unique_ptr<RigSimulation> simulateRodRigSession(const std::filesystem::path& dir,
                                                     const RigSimOptions& options);
std::unique_ptr<RigSimulation> simulateLineRigSession(const std::filesystem::path& dir,
                                                      const RigSimOptions& options);

}  // namespace spancal
