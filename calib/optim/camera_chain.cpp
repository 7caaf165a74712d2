#include "calib/optim/camera_chain.hpp"

#include <cstddef>

namespace spancal {

std::vector<CameraLink> chainCameras(const std::vector<std::set<int>>& placements, int base,
                                     int min_shared) {
  std::vector<bool> reached(placements.size(), false);
  std::vector<CameraLink> out{{base, -1}};
  reached[static_cast<size_t>(base)] = true;
  // `out` is the queue: a camera's links are examined in the order it was reached.
  for (size_t q = 0; q < out.size(); ++q) {
    const std::set<int>& seen = placements[static_cast<size_t>(out[q].camera)];
    for (size_t b = 0; b < placements.size(); ++b) {
      if (reached[b]) continue;
      int shared = 0;
      for (int p : placements[b]) shared += static_cast<int>(seen.count(p));
      if (shared < min_shared) continue;
      reached[b] = true;
      out.push_back({static_cast<int>(b), out[q].camera});
    }
  }
  return out;
}

}  // namespace spancal
