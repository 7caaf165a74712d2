#pragma once
// What the detector reports for one camera's image of one shot: the session machine judges a
// shot by it, the guidance assesses it, the service publishes it.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "calib/core/pose.hpp"
#include "calib/optim/observation.hpp"

namespace spancal::daemon {

// Detection of one camera in one shot.
struct ViewOutcome {
  std::string camera;
  bool found = false;
  int points = 0;
  std::string reason;  // why not found (camera lost, no frame, target not found, …)
  // The detected circles with their 1σ: what the guidance reads (ids, image positions) and
  // what the solve is handed when the shot is kept (the service does not detect it again).
  CircleObservations circles{};
  // For the operator guidance (calib/guidance): the image size and its blur figure when
  // measurable.
  int width = 0, height = 0;
  std::optional<double> edge_sigma_px{};
  // Method R: the plate's pose from the homography of the detected centres (an initial value,
  // good to a degree: enough to tell the operator the plate is turned too far from a camera).
  std::optional<Pose> T_cam_target{};
};

}  // namespace spancal::daemon
