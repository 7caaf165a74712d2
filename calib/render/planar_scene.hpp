#pragma once
// A flat scene for the renderer: a rectangular plate on the target plane Z = 0 carrying
// non-overlapping solid discs. Method R's circle grid, method L's bar of circles drawn on an
// LCD and the fake cameras of acquire/ all reduce to this.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "calib/target/circle_grid_target.hpp"

namespace spancal {

struct Disc {
  Eigen::Vector3d centre_target = Eigen::Vector3d::Zero();  // mm, Z must be 0
  double diameter_mm = 0;
};

// Levels are fractions of full scale (0 = black, 1 = white), linear in irradiance.
struct PlanarScene {
  std::vector<Disc> discs;
  Eigen::AlignedBox2d plate_mm;    // plate outline in target X, Y
  double background_level = 0.25;  // everything off the plate or behind the camera
  double plate_level = 0.08;
  double disc_level = 0.85;
};

// The circle grid on its plate (plate edge config().plate_margin_mm beyond the outer circle
// centres). White-on-black: bright discs (0.85) on a dark plate (0.08); black-on-white: the
// reverse. Background 0.25 either way.
PlanarScene sceneFromCircleGrid(const CircleGridTarget& target);

}  // namespace spancal
