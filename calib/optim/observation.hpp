#pragma once
// What a circle detector hands the solvers: one measured circle centre per target circle.
#include <Eigen/Core>
#include <vector>

namespace spancal {

struct CircleObservation {
  int id = 0;                                           // target circle id (circle_grid_target.hpp)
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // area centroid of the blob, px
};

using CircleObservations = std::vector<CircleObservation>;

// Which point of a circle the measured centre is modelled as.
enum class CentreModel {
  AreaCentroid,     // image area centroid of the disc (bias-corrected, disc_projection.hpp)
  ProjectedCentre,  // projection of the circle's centre (the papers' model; biased)
};

}  // namespace spancal
