#pragma once
// What both methods' input-mistake sessions share (rod_mistakes.hpp, line_mistakes.hpp): the
// copy of a rendered session a mistake is made on, the mistakes made the same way in either
// method's session, and the check that the model-fit gate named them right (the findings' names
// from the gates' shared core, calib/optim/model_fit_gate.hpp).
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include "calib/io/session.hpp"
#include "calib/optim/model_fit_gate.hpp"

namespace spancal {

// dir/base copied to dir/name (replacing it), loaded, with `tolerances` stated.
Session copyForMistake(const std::filesystem::path& dir, const std::string& name,
                       const SessionTolerances& tolerances);

// The mistakes both methods' operators can make, and where on a rig they are made.
enum class SharedMistake { None, SwappedIntrinsics, SwappedImages, FocalLength, Own };
struct MistakeSite {
  std::pair<std::string, std::string> swap;  // two cameras of the same image size
  int swap_placement = 1;                    // 0-based; both cameras see it
  std::string focal_camera;
  double focal_factor = 1.02;
};

// Makes `m` on `s` (nothing for None and Own: the method makes its own). Throws InputError for
// an unknown camera or a placement without a view of it.
void makeSharedMistake(Session& s, SharedMistake m, const MistakeSite& site);

// Whether the gate named `m` right in its first finding: passed for None; the two cameras, or
// the two images and their placement, for an exchange; the camera and its focal length. Own:
// nullopt (the method checks its own). `why`: what was wrong.
std::optional<bool> sharedNamedRight(const ModelFitGate& g, SharedMistake m,
                                     const MistakeSite& site, std::string* why);

}  // namespace spancal
