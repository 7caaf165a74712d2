#pragma once
// Data of a method-L session: what the detector hands the solver, and the bar placements
// the solver estimates. Pure data; no behaviour beyond the paper's eq. (7).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "calib/core/camera.hpp"
#include "calib/optim/observation.hpp"
#include "calib/target/bar_target.hpp"

namespace spancal {

// What is known of the accuracy of method L's inputs (issue 12). Empty or zero: exact.
struct LineUncertainty {
  // Per camera name: covariance of its intrinsics (camera.hpp's order; σ = 0 holds a
  // component, e.g. skew).
  std::map<std::string, IntrinsicsCovariance> intrinsics;
  // Relative 1σ of the bar's spacing (the display's pixel pitch: spacing and circle diameters
  // together; manufacturing, temperature).
  double spacing_scale_sigma = 0;

  bool any() const {
    if (spacing_scale_sigma > 0) return true;
    for (const auto& [name, C] : intrinsics)
      if (C.diagonal().maxCoeff() > 0) return true;
    return false;
  }
};

// The input of solveLine(): the bar, the cameras with known intrinsics, the detections.
struct LineSolveInput {
  BarTargetConfig target = paperBarConfig();
  std::vector<NamedCamera> cameras;
  std::vector<TargetView> views;
  LineUncertainty uncertainty;
};

// One placement of the bar in the base camera frame, parametrised as the paper's eq. (7):
// P_k = P_f + L_k1 (cos b sin a, cos b cos a, sin b). alpha is the angle of the bar's
// projection on the base camera's x-y plane from its y axis, beta the angle of the bar with
// that plane. (The chart is singular only for a bar along the optical axis, beta = +-90 deg.)
struct BarPlacement {
  int placement = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();  // P_f, mm, base frame
  double alpha = 0, beta = 0;                       // rad
  // Beyond the paper: the plane the circles are drawn on (the LCD) contains the bar; `roll`
  // turns its normal about the bar from referenceNormal() (rad). Only the area-centroid
  // measurement model (line_bundle.hpp) uses it.
  double roll = 0;

  Eigen::Vector3d direction() const {
    return {std::cos(beta) * std::sin(alpha), std::cos(beta) * std::cos(alpha), std::sin(beta)};
  }
  Eigen::Vector3d point(double s_mm) const { return first + s_mm * direction(); }
  // The plane normal at roll 0: -z of the base camera made perpendicular to the bar (a
  // display facing the base camera).
  Eigen::Vector3d referenceNormal() const {
    const Eigen::Vector3d d = direction();
    return (-Eigen::Vector3d::UnitZ() + d.z() * d).normalized();
  }
  Eigen::Vector3d planeNormal() const {
    const Eigen::Vector3d n0 = referenceNormal();
    return std::cos(roll) * n0 + std::sin(roll) * direction().cross(n0);
  }
  // The roll that gives plane normal n (projected perpendicular to the bar).
  void setPlaneNormal(const Eigen::Vector3d& n) {
    const Eigen::Vector3d d = direction(), n0 = referenceNormal();
    roll = std::atan2(d.cross(n0).dot(n), n0.dot(n));
  }
  // The angles of a (not necessarily unit) direction.
  void setDirection(const Eigen::Vector3d& d) {
    const Eigen::Vector3d u = d.normalized();
    beta = std::asin(std::clamp(u.z(), -1.0, 1.0));
    alpha = std::atan2(u.x(), u.y());
  }
};

}  // namespace spancal
