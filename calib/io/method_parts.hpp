#pragma once
// Each method's part of session.json and spancald.toml (docs/session-format.md,
// docs/examples/spancald.toml): its target, method R's rod and the pin group a view names, the
// shots of a placement in a plan. Read over both node types (JsonNode, the daemon's TomlNode),
// hence templates; the readers around them — loadSession(), the daemon's parseConfig() — call
// visitMethod(m, f) and never ask which method they hold. visitMethod() is the one switch on a
// Method of the file layer (docs/design.md "One face").
//
// `Parts` is whatever holds a method's inputs — Session or the daemon's DaemonConfig — with
// members grid (CircleGridTargetConfig), rod (RodSpec) and bar (BarTargetConfig).
#include <algorithm>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/core/method.hpp"
#include "calib/io/session.hpp"
#include "calib/io/spec_reader.hpp"

namespace spancal::spec {

// Where a file keeps a method's parts.
struct PartsFormat {
  // session.json: "target" is required, with its "type"; spancald.toml: [method.target] is
  // optional (defaults) and so is its type.
  bool target_required = true;
  const char* groups_key = "groups";  // the rod's groups: "groups" (JSON), "group" (TOML)
  // Method R's rod may be absent from a session of free views only (it has no placements).
  bool rod_required = true;
};

// Method R: the circle-grid plate seated on a rod's pin groups.
struct RodParts {
  static constexpr Method method = Method::R;
  static constexpr const char* kTooManyViews = "more views than cameras times pin groups";
  static constexpr const char* kDefaultPrompt =
      "Set the rod to attitude {k} of {n} and seat the target on each group";

  template <class Node, class Parts>
  static void read(const Node& owner, Parts& p, const PartsFormat& f, const KnownCamera& known) {
    if (f.target_required || owner.has("target")) {
      const Node t = owner.at("target");
      if (f.target_required && t.at("type").string() != "circle_grid")
        t.at("type").fail("method R needs a \"circle_grid\" target");
      p.grid = readCircleGridTarget(t, p.grid);
    }
    if (f.rod_required || owner.has("rod")) p.rod = readRod(owner.at("rod"), f.groups_key, known);
  }
  // Why a session of this method cannot hold free views (issue 24); none: it can.
  static constexpr const char* kNoFreeViews = nullptr;

  // Every camera must be seen from some pin group, or it cannot be calibrated.
  template <class Node, class Parts>
  static void requireEveryCameraSeen(const Node& owner, const Parts& p,
                                     const std::vector<std::string>& cameras) {
    for (const auto& c : cameras) {
      bool seen = false;
      for (const auto& g : p.rod.groups)
        seen = seen || std::find(g.cameras.begin(), g.cameras.end(), c) != g.cameras.end();
      if (!seen) owner.at("rod").fail("camera '" + c + "' is in no pin group's cameras");
    }
  }

  // A view's pin group (session.json "group"), one of the rod's.
  template <class Node>
  static std::string readViewGroup(const Node& v, const RodSpec& rod) {
    std::string group = v.at("group").string();
    bool known = false;
    for (const auto& g : rod.groups) known = known || g.name == group;
    if (!known) v.at("group").fail("unknown rod group '" + group + "'");
    return group;
  }
  static void writeViewGroup(const SessionView& v, nlohmann::json& j) { j["group"] = v.group; }
  static void write(const Session& s, nlohmann::json& j);  // "target" and "rod"
  // spancald.toml's [method] (besides its type) and [plan] for a rig that shows the recorded
  // session `s` (the daemon's demo rig), as JSON with the TOML's keys: the rod, and a plan of
  // as many placements, each visiting every pin group.
  static nlohmann::json configOf(const Session& s);

  // A placement of a plan given as a count: every pin group, in rod order.
  // `pairs`: the base camera with each other camera, in the configuration's order.
  template <class Parts>
  static std::vector<PlacementShot> defaultShots(const Parts& p,
                                                 const std::vector<PlacementShot>& /*pairs*/,
                                                 int /*k*/) {
    return allGroups(p.rod);
  }
  // A [[plan.placement]] entry: the pin groups it visits ('groups'; default every group).
  template <class Node, class Parts>
  static std::vector<PlacementShot> readShots(const Node& e, const Parts& p,
                                              const KnownCamera& /*known*/) {
    if (e.has("cameras"))
      e.at("cameras").fail("method R: a placement names pin groups ('groups'), not cameras");
    if (!e.has("groups")) return allGroups(p.rod);
    std::vector<PlacementShot> shots;
    const auto names = e.at("groups").strings();
    for (std::size_t k = 0; k < names.size(); ++k) {
      const auto it = std::find_if(p.rod.groups.begin(), p.rod.groups.end(),
                                   [&](const RodGroupSpec& g) { return g.name == names[k]; });
      if (it == p.rod.groups.end())
        e.at("groups").at(k).fail("unknown pin group '" + names[k] + "'");
      shots.push_back({it->name, it->cameras});
    }
    return shots;
  }

 private:
  static std::vector<PlacementShot> allGroups(const RodSpec& rod) {
    std::vector<PlacementShot> shots;
    for (const auto& g : rod.groups) shots.push_back({g.name, g.cameras});
    return shots;
  }
};

// Method L: the bar placed freely; no rod, no pin groups.
struct BarParts {
  static constexpr Method method = Method::L;
  static constexpr const char* kTooManyViews = "more views than cameras";
  static constexpr const char* kDefaultPrompt =
      "Place the bar freely in a new attitude ({k} of {n})";
  // Method L's solver takes the bar placements only, so far (issue 24 item 1 is method R's).
  static constexpr const char* kNoFreeViews =
      "method L does not take free views yet (its solver uses the bar placements only); "
      "calibrate the intrinsics apart (spancal intrinsics) and list no free views";

  template <class Node, class Parts>
  static void read(const Node& owner, Parts& p, const PartsFormat& f, const KnownCamera& known) {
    if (f.target_required && owner.at("target").at("type").string() != "bar")
      owner.at("target").at("type").fail("method L needs a \"bar\" target");
    if (owner.has("rod")) owner.at("rod").fail("method L has no rod (the bar is placed freely)");
    if (f.target_required || owner.has("target"))
      p.bar = readBarTarget(owner.at("target"), known, p.bar);
  }

  template <class Node, class Parts>
  static void requireEveryCameraSeen(const Node&, const Parts&, const std::vector<std::string>&) {
    // Which cameras see the bar is the plan's to say (parseConfig checks the plan covers all).
  }

  template <class Node>
  static std::string readViewGroup(const Node& v, const RodSpec& /*rod*/) {
    if (v.has("group")) v.at("group").fail("method L has no pin groups");
    return {};
  }
  static void writeViewGroup(const SessionView&, nlohmann::json&) {}
  static void write(const Session& s, nlohmann::json& j);  // "target"
  // As RodParts::configOf: the bar, and each placement seen by the cameras with a view of it.
  static nlohmann::json configOf(const Session& s);

  // A placement of a plan given as a count: the pairs (base camera and one other) in turn.
  template <class Parts>
  static std::vector<PlacementShot> defaultShots(const Parts& /*p*/,
                                                 const std::vector<PlacementShot>& pairs, int k) {
    return {pairs[static_cast<std::size_t>(k) % pairs.size()]};
  }
  // A [[plan.placement]] entry: the cameras that see the bar at once ('cameras').
  template <class Node, class Parts>
  static std::vector<PlacementShot> readShots(const Node& e, const Parts& /*p*/,
                                              const KnownCamera& known) {
    if (e.has("groups")) e.at("groups").fail("method L has no pin groups; give 'cameras'");
    const Node cams = e.at("cameras");
    const auto names = cams.strings();
    if (names.size() < 2) cams.fail("the bar must be seen by at least 2 cameras at once");
    std::set<std::string> seen;
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (!known(names[k]))
        cams.at(k).fail("unknown camera '" + names[k] + "' (not in [[camera]])");
      if (!seen.insert(names[k]).second) cams.at(k).fail("camera '" + names[k] + "' twice");
    }
    return {{"", names}};
  }
};

// Calls f(RodParts{}) or f(BarParts{}): the method's parts, for code written once over both.
template <class F>
decltype(auto) visitMethod(Method m, F&& f) {
  switch (m) {
    case Method::R:
      return f(RodParts{});
    case Method::L:
      return f(BarParts{});
  }
  throw std::logic_error("calibration method " + std::to_string(static_cast<int>(m)) +
                         " has no file parts");
}

}  // namespace spancal::spec
