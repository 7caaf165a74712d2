#pragma once
// The calibration methods: their names and what generic code may ask of a method without asking
// which method it holds (docs/design.md "One face"). This is the lowest of the three method
// tables; the code around the methods reads these facts and never switches on a Method:
//   calib/core/method.hpp         names and facts (data), used by every layer;
//   calib/io/method_parts.hpp     what a method's part of session.json / spancald.toml holds
//                                 (target, rod, views' groups, plan shots), over both node types;
//   calib/controller/calibration_method.hpp  what a method computes (detect, solve, check,
//                                 report, simulate).
#include <string>
#include <string_view>
#include <vector>

namespace spancal {

enum class Method { R, L };

// A [tolerances] input whose scale has a stated 1σ (docs/session-format.md "tolerances").
struct ScaleTolerance {
  const char* label;  // "rod offsets": how the daemon's start-up notes name the input
  const char* key;    // "rod_offset_sigma_mm": the key in session.json and spancald.toml
};

struct MethodTraits {
  Method method;
  const char* name;         // as session.json's "method" and spancald.toml's [method] type write it
  const char* description;  // "circle grid on a rod": for help texts
  // The method's own keys of "tolerances" (besides the intrinsics' and the temperature's);
  // session.json carries only these.
  std::vector<const char*> tolerance_keys;
  std::vector<ScaleTolerance> scale_tolerances;
  // A 1σ > 0 for one of these is refused with `refused_tolerance_message`: the method has no
  // such input (a bar for R; a rod or plate for L).
  std::vector<const char*> refused_tolerances;
  const char* refused_tolerance_message;
  // Guidance with refined intrinsics (docs/daemon.md "Guidance"): the turn about the rod that
  // makes them observable (R), the bar's turn in the image (L).
  bool roll_about_rod_rule;
  bool bar_turn_rule;
  // A placement is seen by some cameras only (L: where a pair sees the bar), so a check session
  // takes the first placements of each set of cameras rather than the plan's first placements.
  bool placement_per_camera_set;
  // The residual scale's dof split (calib/core/residual_scale.hpp): whether a solution of this
  // method ("R-joint", "L-bundle", …) shares parameters among a placement's views, and how many
  // per placement (0: what the solution's dof leaves after the cameras' poses, 5 or 6).
  bool (*shares_placement_parameters)(std::string_view solution);
  int placement_parameters;
  // spancald-demo's rendered rig when the command line does not say (docs/daemon.md "Demo").
  int demo_placements;
  unsigned demo_seed;
};

// One shot of a placement: the target where `cameras` see it — method R: seated on pin group
// `group`; method L: the bar placed freely where the cameras (a pair) see it, group empty.
struct PlacementShot {
  std::string group;
  std::vector<std::string> cameras;
};

// Every method, in the order of the registries.
const std::vector<MethodTraits>& allMethodTraits();
const MethodTraits& methodTraits(Method m);
// The method a file names ("R", "L"); nullptr for another string.
const MethodTraits* methodByName(std::string_view name);
// The method whose solution `solution` names ("R-joint": R); nullptr when none does.
const MethodTraits* methodOfSolution(std::string_view solution);
std::string methodName(Method m);
std::vector<std::string> methodNames();  // {"R", "L"}
// "\"R\" or \"L\"": the choices, as messages list them.
std::string methodChoices();

}  // namespace spancal
