#pragma once
// One reader for the target, the rod and the input tolerances, whichever file they come from:
// session.json (read through JsonNode) and spancald.toml (the daemon's TomlNode) both describe
// the same plate, bar, rod and tolerances, so they are read — keys, ranges, messages — by the
// same code. A Node is any reader
// with this interface (both classes have it): has(key), at(key), at(index), size(), keys(),
// string(), number(), integer(), numberOr(key, v), onlyKeys({...}), fail(message) — every
// failure names the file, the line where the format has lines, and the key path.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <set>
#include <string>

#include "calib/core/error.hpp"
#include "calib/core/intrinsic_names.hpp"
#include "calib/core/method.hpp"
#include "calib/io/session.hpp"
#include "calib/target/bar_target.hpp"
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

// The names of SessionTolerances::intrinsics_sigma, in its order (the intrinsics covariance's).
inline constexpr const auto& kIntrinsicsSigmaKeys = kIntrinsicNames;

inline std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// A 1σ or coefficient: finite, >= 0 and at most `max` (`why` says what a larger value means).
template <class Node>
double readTolerance(const Node& t, const char* key, double fallback, double max, const char* why) {
  if (!t.has(key)) return fallback;
  const Node n = t.at(key);
  const double v = n.number();
  if (!(v >= 0) || !std::isfinite(v)) n.fail("must be a finite value >= 0");
  if (v > max) n.fail(shortNumber(v) + " is above " + shortNumber(max) + ": " + why);
  return v;
}

// The "tolerances" object of session.json and the [tolerances] table of spancald.toml
// (docs/session-format.md): what is known of the accuracy of the inputs of method `m`. Every key
// is optional (0: exact). A 1σ for what the method does not have (a rod or plate for L, a bar
// for R) is refused rather than ignored. The limits catch slips of unit, not rigs: no rig's
// honest 1σ comes near them.
template <class Node>
SessionTolerances readTolerances(const Node& t, Method m) {
  t.onlyKeys({"intrinsics_sigma", "rod_offset_sigma_mm", "plate_scale_sigma", "bar_scale_sigma",
              "temperature_difference_k", "temperature_sigma_k", "rod_expansion_per_k",
              "plate_expansion_per_k", "bar_expansion_per_k"});
  SessionTolerances r;
  r.given = true;
  if (t.has("intrinsics_sigma")) {
    const Node is = t.at("intrinsics_sigma");
    is.onlyKeys({"fx", "fy", "cx", "cy", "skew", "k1", "k2", "p1", "p2", "k3"});
    for (std::size_t i = 0; i < kIntrinsicsSigmaKeys.size(); ++i) {
      // px for fx fy cx cy skew; unitless distortion (p1 p2 tangential, k radial).
      const bool px = i < 5, tangential = i == 7 || i == 8;
      r.intrinsics_sigma[i] = readTolerance(
          is, kIntrinsicsSigmaKeys[i], 0,
          px           ? 1000.0
          : tangential ? 1.0
                       : 10.0,
          px ? "a 1σ of the focal length or principal point in pixels, not a relative value"
             : "no separate calibration leaves distortion that uncertain");
    }
  }
  r.rod_offset_sigma_mm = readTolerance(t, "rod_offset_sigma_mm", 0, 100.0,
                                        "the pin holes' 1σ in mm (a drilled hole: ~0.02)");
  r.plate_scale_sigma =
      readTolerance(t, "plate_scale_sigma", 0, 0.01, "relative (1e-4 is 0.01 %), not in percent");
  r.bar_scale_sigma =
      readTolerance(t, "bar_scale_sigma", 0, 0.01, "relative (1e-4 is 0.01 %), not in percent");
  if (t.has("temperature_difference_k")) {
    const Node n = t.at("temperature_difference_k");
    r.temperature_difference_k = n.number();
    if (!std::isfinite(r.temperature_difference_k) || std::abs(r.temperature_difference_k) > 100)
      n.fail("must be a finite value within ±100 K");
  }
  r.temperature_sigma_k = readTolerance(t, "temperature_sigma_k", 0, 100.0, "in kelvin");
  const char* per_k = "a coefficient per kelvin (steel 11.5e-6), not in 1e-6/K";
  r.rod_expansion_per_k =
      readTolerance(t, "rod_expansion_per_k", r.rod_expansion_per_k, 1e-3, per_k);
  r.plate_expansion_per_k =
      readTolerance(t, "plate_expansion_per_k", r.plate_expansion_per_k, 1e-3, per_k);
  r.bar_expansion_per_k =
      readTolerance(t, "bar_expansion_per_k", r.bar_expansion_per_k, 1e-3, per_k);
  const MethodTraits& method = methodTraits(m);
  for (const char* key : method.refused_tolerances)
    if (t.has(key) && t.at(key).number() > 0) t.at(key).fail(method.refused_tolerance_message);
  return r;
}

}  // namespace spancal::spec
