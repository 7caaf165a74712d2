#pragma once
// What a circle detector hands the solvers of both methods: one measured centre per target
// circle (a circle of method R's plate or a point of method L's bar), and the circles one
// camera saw of one placement.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace spancal {

struct CircleObservation {
  CircleObservation() = default;
  CircleObservation(int id_, const Eigen::Vector2d& centre, double sigma = 0, double area = 0)
      : id(id_), centre_px(centre), sigma_px(sigma), area_px(area) {}

  int id = 0;                                           // target circle id (circle_grid_target.hpp)
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // area centroid of the blob, px
  // What the detector says of it, for the model-fit gate (0: unknown): the predicted 1σ of
  // each centre coordinate and the blob's area, px².
  double sigma_px = 0;
  double area_px = 0;
  // The blob's central second moments, px² (the image blur adds σ²I; zero: unknown). Method L's
  // gate reads the circle's extent along the bar from them and the area, which the display's
  // roll about the bar does not foreshorten (calib/line/line_gate.cpp).
  Eigen::Matrix2d moments_px = Eigen::Matrix2d::Zero();
};

using CircleObservations = std::vector<CircleObservation>;

// What one camera saw of one placement of the target.
struct TargetView {
  int placement = 0;
  std::string camera;
  // Method R: the rod's pin group the target sat on (-1: take it from RodConfig::camera_group).
  // Method L has no groups: -1.
  int group = -1;
  CircleObservations circles;  // method L: only the bar points it uses (BarTargetConfig)
};

// What one camera saw of the target held freely in front of it (issue 24): no rod, no pin, no
// partner camera — one unknown target pose per view. It informs that camera's intrinsics only
// (Zhang's set-up); the joint adjustment estimates them from these views and the placements
// together.
struct FreeView {
  std::string camera;
  int index = 0;  // 0-based, in the order of the session's free views (any camera)
  CircleObservations circles;
};

// Which point of a circle the measured centre is modelled as.
enum class CentreModel {
  AreaCentroid,     // image area centroid of the disc (bias-corrected, disc_projection.hpp)
  ProjectedCentre,  // projection of the circle's centre (the papers' model; biased)
};

}  // namespace spancal
