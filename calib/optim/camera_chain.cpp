#include "calib/optim/camera_chain.hpp"

#include <cstddef>

namespace spancal {

std::vector<CameraLink> chainCameras(const std::vector<std::set<int>>& placements, int base,
                                     int min_shared) {
  auto shared = [&](int a, size_t b) {
    int n = 0;
    for (int p : placements[b]) n += static_cast<int>(placements[static_cast<size_t>(a)].count(p));
    return n;
  };
  std::vector<bool> reached(placements.size(), false);
  std::vector<CameraLink> out{{base, -1}};
  reached[static_cast<size_t>(base)] = true;
  // out[level_begin, level_end) is the level just reached; the next one hangs from it.
  for (size_t level_begin = 0; level_begin < out.size();) {
    const size_t level_end = out.size();
    for (size_t b = 0; b < placements.size(); ++b) {
      if (reached[b]) continue;
      int parent = -1, most = min_shared - 1;
      for (size_t q = level_begin; q < level_end; ++q) {
        const int n = shared(out[q].camera, b);
        if (n > most) most = n, parent = out[q].camera;
      }
      if (parent < 0) continue;
      reached[b] = true;
      out.push_back({static_cast<int>(b), parent});
    }
    level_begin = level_end;
  }
  return out;
}

}  // namespace spancal
