#pragma once
// Cameras chained through the placements they saw together, from the base camera: the tree
// method R's closed form aligns camera by camera (rod_solver.hpp: each camera to its parent,
// paper eqs. 5-6, directly to the base when they share a placement), the tree method L's linear
// solution chains its pair-wise essential matrices along (line_solver.hpp, eq. 7 per pair), and
// the rig check's set of cameras its free fit can determine (calib/check/rig_check.hpp).
#include <set>
#include <vector>

namespace spancal {

struct CameraLink {
  int camera = 0;
  int parent = -1;  // the camera it is chained to; -1 for the base
};

// `placements[c]`: the placements camera c saw. The shortest chains from `base` over cameras
// sharing at least `min_shared` placements, level by level: every camera reached, in the order
// reached (the base first; within a level by camera index), each with its parent among the
// previous level's cameras — the one it shares the most placements with (a pair estimate from
// more placements is the better start), the first reached of equals. A camera no chain reaches
// is absent.
std::vector<CameraLink> chainCameras(const std::vector<std::set<int>>& placements, int base,
                                     int min_shared = 1);

}  // namespace spancal
