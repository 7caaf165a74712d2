#pragma once
// Method L's one-dimensional target (Liu, Zhang, Wei 2008, section 3, Fig. 4): n collinear
// circles at a constant spacing (their LCD bar: 21 points, 15.84 mm, 316.8 mm long).
//
// Conventions (docs/conventions.md): points 1..n in documents and messages, ids 0..n-1 in code;
// point id k sits at k * spacing along the bar from point id 0 (the bar origin).
//
// How an image tells the indices apart: marker points (circles of another diameter at known
// ids) and/or a configured id range per camera (the paper: camera 1 uses points 1-10,
// camera 2 points 12-21). The detector (line_detector.hpp) uses both.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "calib/target/circle_grid_target.hpp"  // Polarity

namespace spancal {

// Closed range of point ids, 0-based.
struct BarIdRange {
  int first = 0;
  int last = 0;
  bool contains(int id) const { return id >= first && id <= last; }
  int size() const { return last - first + 1; }
};

struct BarTargetConfig {
  int num_points = 21;
  double spacing_mm = 15.84;
  double diameter_mm = 6.0;            // normal circles
  std::vector<int> marker_ids{0, 20};  // 0-based ids drawn with marker_diameter_mm
  double marker_diameter_mm = 9.0;
  Polarity polarity = Polarity::WhiteOnBlack;
  // Per camera name: the ids that camera uses (paper: cam1 0..9, cam2 11..20). A camera
  // without an entry uses every point it sees.
  std::map<std::string, BarIdRange> camera_ranges;
};

// The paper's bar: 21 points, 15.84 mm, cam1 uses points 1-10, cam2 points 12-21.
BarTargetConfig paperBarConfig();

class BarTarget {
 public:
  // Throws InputError naming the offending value.
  explicit BarTarget(BarTargetConfig config);

  const BarTargetConfig& config() const { return config_; }
  int size() const { return config_.num_points; }
  double length() const { return (config_.num_points - 1) * config_.spacing_mm; }
  // Distance of point `id` from point 0 along the bar, mm (the paper's L_k1).
  double position(int id) const { return id * config_.spacing_mm; }
  bool isMarker(int id) const;
  double diameter(int id) const;
  // The configured range of a camera, or nullopt when it uses every point it sees.
  std::optional<BarIdRange> rangeOf(const std::string& camera) const;

 private:
  BarTargetConfig config_;
};

}  // namespace spancal
