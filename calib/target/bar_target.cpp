#include "calib/target/bar_target.hpp"

#include <algorithm>
#include <cmath>

#include "calib/core/error.hpp"

namespace spancal {

BarTargetConfig paperBarConfig() {
  BarTargetConfig c;
  c.camera_ranges["cam1"] = {0, 9};
  c.camera_ranges["cam2"] = {11, 20};
  return c;
}

BarTarget::BarTarget(BarTargetConfig config) : config_(std::move(config)) {
  auto bad = [](const std::string& what) { throw InputError("bar target: " + what); };
  if (config_.num_points < 3)
    bad("needs at least 3 points (num_points = " + std::to_string(config_.num_points) + ")");
  if (!(std::isfinite(config_.spacing_mm) && config_.spacing_mm > 0))
    bad("spacing_mm must be positive (" + std::to_string(config_.spacing_mm) + ")");
  if (!(config_.diameter_mm > 0 && config_.diameter_mm < config_.spacing_mm))
    bad("diameter_mm must be positive and below the spacing (" +
        std::to_string(config_.diameter_mm) + ")");
  if (!config_.marker_ids.empty() &&
      !(config_.marker_diameter_mm > 0 && config_.marker_diameter_mm < config_.spacing_mm &&
        std::abs(config_.marker_diameter_mm - config_.diameter_mm) > 0.2 * config_.diameter_mm))
    bad("marker_diameter_mm must be positive, below the spacing and differ from diameter_mm by "
        "more than 20% so that blob areas tell markers apart");
  std::sort(config_.marker_ids.begin(), config_.marker_ids.end());
  for (size_t i = 0; i < config_.marker_ids.size(); ++i) {
    const int id = config_.marker_ids[i];
    if (id < 0 || id >= config_.num_points)
      bad("marker point " + std::to_string(id + 1) + " is not on the bar (points 1.." +
          std::to_string(config_.num_points) + ")");
    if (i > 0 && config_.marker_ids[i - 1] == id)
      bad("marker point " + std::to_string(id + 1) + " listed twice");
  }
  for (const auto& [cam, r] : config_.camera_ranges)
    if (r.first < 0 || r.last >= config_.num_points || r.size() < 3)
      bad("camera " + cam + ": range of points " + std::to_string(r.first + 1) + ".." +
          std::to_string(r.last + 1) + " must lie in 1.." + std::to_string(config_.num_points) +
          " and hold at least 3 points");
}

bool BarTarget::isMarker(int id) const {
  return std::binary_search(config_.marker_ids.begin(), config_.marker_ids.end(), id);
}

double BarTarget::diameter(int id) const {
  return isMarker(id) ? config_.marker_diameter_mm : config_.diameter_mm;
}

std::optional<BarIdRange> BarTarget::rangeOf(const std::string& camera) const {
  const auto it = config_.camera_ranges.find(camera);
  if (it == config_.camera_ranges.end()) return std::nullopt;
  return it->second;
}

}  // namespace spancal
