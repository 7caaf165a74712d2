#pragma once
// Cameras chained through the placements they saw together, from the base camera: the tree
// method R's closed form aligns camera by camera (rod_solver.hpp: each camera to its parent,
// paper eqs. 5-6, directly to the base when they share a placement) and the rig check's set of
// cameras its free fit can determine (calib/check/rig_check.hpp).
#include <set>
#include <vector>

namespace spancal {

struct CameraLink {
  int camera = 0;
  int parent = -1;  // the camera it is chained to; -1 for the base
};

// `placements[c]`: the placements camera c saw. Breadth-first from `base` over cameras sharing
// at least `min_shared` placements: every camera reached, in the order reached (the base
// first), each with the first camera reached among those it shares them with (queue order, then
// camera index). A camera no chain reaches is absent.
std::vector<CameraLink> chainCameras(const std::vector<std::set<int>>& placements, int base,
                                     int min_shared = 1);

}  // namespace spancal
