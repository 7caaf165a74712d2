#pragma once
// One reader for the target and the rod, whichever file they come from: session.json (read
// through JsonNode) and spancald.toml (the daemon's TomlNode) both describe the same plate, bar
// and rod, so they are read — keys, ranges, messages — by the same code. A Node is any reader
// with this interface (both classes have it): has(key), at(key), at(index), size(), keys(),
// string(), number(), integer(), numberOr(key, v), onlyKeys({...}), fail(message) — every
// failure names the file, the line where the format has lines, and the key path.
#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <set>
#include <string>

#include "calib/core/error.hpp"
#include "calib/io/session.hpp"
#include "calib/line/bar_target.hpp"
#include "calib/target/circle_grid_target.hpp"

namespace spancal::spec {

// Answers whether a camera name is one of the file's cameras.
using KnownCamera = std::function<bool(const std::string&)>;

template <class Node>
Polarity readPolarity(const Node& n) {
  const std::string s = n.string();
  if (s == "white_on_black") return Polarity::WhiteOnBlack;
  if (s == "black_on_white") return Polarity::BlackOnWhite;
  n.fail("expected \"white_on_black\" or \"black_on_white\", got \"" + s + "\"");
}

// An integer key bounded to [lo, hi]: a count read from a file sizes allocations and loops.
template <class Node>
int readBoundedInt(const Node& t, const std::string& key, int fallback, int lo, int hi) {
  if (!t.has(key)) return fallback;
  const Node n = t.at(key);
  const auto v = n.integer();
  if (v < lo || v > hi)
    n.fail(std::to_string(v) + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
  return static_cast<int>(v);
}

// A length or size: finite and > 0.
template <class Node>
double readPositive(const Node& t, const std::string& key, double fallback) {
  if (!t.has(key)) return fallback;
  const double v = t.at(key).number();
  if (!(v > 0) || !std::isfinite(v)) t.at(key).fail("must be a finite number > 0");
  return v;
}

// Method R's plate; `type`, when given, must be "circle_grid". Defaults from `c`.
template <class Node>
CircleGridTargetConfig readCircleGridTarget(const Node& t, CircleGridTargetConfig c = {}) {
  t.onlyKeys({"type", "cols", "rows", "pitch_x_mm", "pitch_y_mm", "large_diameter_mm",
              "normal_diameter_mm", "small_diameter_mm", "polarity", "plate_margin_mm"});
  if (t.has("type") && t.at("type").string() != "circle_grid")
    t.at("type").fail("method R needs a \"circle_grid\" target");
  c.cols = readBoundedInt(t, "cols", c.cols, 3, kMaxGridSide);
  c.rows = readBoundedInt(t, "rows", c.rows, 3, kMaxGridSide);
  c.pitch_x_mm = readPositive(t, "pitch_x_mm", c.pitch_x_mm);
  c.pitch_y_mm = readPositive(t, "pitch_y_mm", c.pitch_y_mm);
  c.large_diameter_mm = readPositive(t, "large_diameter_mm", c.large_diameter_mm);
  c.normal_diameter_mm = readPositive(t, "normal_diameter_mm", c.normal_diameter_mm);
  c.small_diameter_mm = readPositive(t, "small_diameter_mm", c.small_diameter_mm);
  c.plate_margin_mm = readPositive(t, "plate_margin_mm", c.plate_margin_mm);
  if (t.has("polarity")) c.polarity = readPolarity(t.at("polarity"));
  try {
    CircleGridTarget check(c);
  } catch (const InputError& e) {
    t.fail(e.what());
  }
  return c;
}

// Method L's bar; point numbers 1-based as in the paper (ids in code are 0-based); `type`,
// when given, must be "bar". Every camera of `camera_ranges` must be `known`.
template <class Node>
BarTargetConfig readBarTarget(const Node& t, const KnownCamera& known, BarTargetConfig b = {}) {
  t.onlyKeys({"type", "num_points", "spacing_mm", "diameter_mm", "marker_points",
              "marker_diameter_mm", "polarity", "camera_ranges"});
  if (t.has("type") && t.at("type").string() != "bar")
    t.at("type").fail("method L needs a \"bar\" target");
  b.num_points = readBoundedInt(t, "num_points", b.num_points, 3, kMaxBarPoints);
  b.spacing_mm = readPositive(t, "spacing_mm", b.spacing_mm);
  b.diameter_mm = readPositive(t, "diameter_mm", b.diameter_mm);
  b.marker_diameter_mm = readPositive(t, "marker_diameter_mm", b.marker_diameter_mm);
  if (t.has("polarity")) b.polarity = readPolarity(t.at("polarity"));
  auto point = [&](const Node& n) {
    const auto v = n.integer();
    if (v < 1 || v > b.num_points)
      n.fail("point " + std::to_string(v) + " is not on the bar (1.." +
             std::to_string(b.num_points) + ")");
    return static_cast<int>(v - 1);
  };
  if (t.has("marker_points")) {
    const Node m = t.at("marker_points");
    b.marker_ids.clear();
    for (std::size_t i = 0; i < m.size(); ++i) b.marker_ids.push_back(point(m.at(i)));
  }
  if (t.has("camera_ranges")) {
    const Node r = t.at("camera_ranges");
    b.camera_ranges.clear();
    for (const auto& cam : r.keys()) {
      const Node range = r.at(cam);
      if (!known(cam)) range.fail("unknown camera '" + cam + "'");
      if (range.size() != 2) range.fail("expected [first, last] point numbers (1-based)");
      const int first = point(range.at(std::size_t{0})), last = point(range.at(std::size_t{1}));
      if (last - first < 2) range.fail("a camera needs a range of at least 3 points");
      b.camera_ranges[cam] = {first, last};
    }
  }
  try {
    BarTarget check(b);
  } catch (const InputError& e) {
    t.fail(e.what());
  }
  return b;
}

// Method R's rod: its direction in the target frame and its pin groups (name, offset along the
// rod, the cameras that see the target on it). The groups' key differs by format only:
// "groups" (a JSON array) in session.json, "group" (TOML's [[method.rod.group]]) in the config.
template <class Node>
RodSpec readRod(const Node& r, const char* groups_key, const KnownCamera& known) {
  r.onlyKeys({"direction_target", groups_key});
  RodSpec rod;
  if (r.has("direction_target")) {
    const Node d = r.at("direction_target");
    if (d.size() != 3) d.fail("expected 3 numbers");
    rod.direction_target =
        Eigen::Vector3d(d.at(std::size_t{0}).number(), d.at(std::size_t{1}).number(),
                        d.at(std::size_t{2}).number());
    if (!rod.direction_target.allFinite() || rod.direction_target.norm() < 1e-9)
      d.fail("direction must be finite and not zero");
    rod.direction_target.normalize();
  }
  const Node groups = r.at(groups_key);
  if (groups.size() < 2) groups.fail("a rod needs at least 2 pin groups");
  std::set<std::string> names;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const Node g = groups.at(i);
    g.onlyKeys({"name", "offset_mm", "cameras"});
    RodGroupSpec spec;
    spec.name = g.at("name").string();
    if (spec.name.empty()) g.at("name").fail("a pin group needs a name");
    if (!names.insert(spec.name).second) g.at("name").fail("duplicate group '" + spec.name + "'");
    spec.offset_mm = g.at("offset_mm").number();
    if (!std::isfinite(spec.offset_mm)) g.at("offset_mm").fail("must be a finite number");
    const Node cams = g.at("cameras");
    for (std::size_t k = 0; k < cams.size(); ++k) {
      const std::string cam = cams.at(k).string();
      if (!known(cam)) cams.at(k).fail("unknown camera '" + cam + "'");
      spec.cameras.push_back(cam);
    }
    rod.groups.push_back(spec);
  }
  return rod;
}

}  // namespace spancal::spec
