#pragma once
// What the detector reports for one camera's image of one shot: the session machine judges a
// shot by it, the guidance assesses it, the service publishes it.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "calib/core/pose.hpp"

namespace spancal::daemon {

// Detection of one camera in one shot.
struct ViewOutcome {
  std::string camera;
  bool found = false;
  int points = 0;
  std::string reason;  // why not found (camera lost, no frame, target not found, …)
  // For the operator guidance (calib/guidance): the detected ids and their image positions
  // (same order), the image size and its blur figure when measurable.
  std::vector<int> ids{};
  std::vector<Eigen::Vector2d> points_px{};
  int width = 0, height = 0;
  std::optional<double> edge_sigma_px{};
  // Method R: the plate's pose from the homography of the detected centres (an initial value,
  // good to a degree: enough to tell the operator the plate is turned too far from a camera).
  std::optional<Pose> T_cam_target{};
};

}  // namespace spancal::daemon
