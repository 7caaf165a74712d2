#pragma once
// The input mistakes of issue 24 (item 4) for method L, made on a written session, and two rigs
// unlike the project's default L session (the paper's two cameras, calib/sim/line_session.hpp)
// to make them on: what the model-fit gate (calib/line/line_gate.hpp) must refuse and name right.
// Used by tests/calib/pipeline/test_line_gate_rigs.cpp and bench/pipeline/study_line_mistakes
// (docs/accuracy.md, "Input mistakes on method-L sessions unlike the default"). Method R's are in
// rod_mistakes.hpp.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "calib/io/session.hpp"
#include "calib/line/line_simulation.hpp"
#include "calib/optim/model_fit_gate.hpp"
#include "calib/render/render.hpp"
#include "calib/sim/session_mistakes.hpp"

namespace spancal {

enum class LineMistake {
  None,
  Spacing,            // the bar's spacing typed 2 % off, its circle diameters right
  SwappedIntrinsics,  // the intrinsics files of two cameras exchanged
  SwappedImages,      // two cameras' images exchanged within one placement
  FocalLength,        // one camera's focal length 2 % off
};
const char* lineMistakeName(LineMistake m);
inline constexpr LineMistake kLineMistakes[] = {
    LineMistake::Spacing, LineMistake::SwappedIntrinsics, LineMistake::SwappedImages,
    LineMistake::FocalLength};

// A rig and where each mistake is made on it.
struct LineMistakeRig : MistakeSite {  // swap, focal_camera: session_mistakes.hpp
  std::string name;
  LineSimConfig config;         // render_options.seed: the images' noise
  double typed_spacing_mm = 0;  // for the bar's true spacing
};

// Two rigs unlike the default (no camera ranges: every camera uses every point, the ids from an
// asymmetric marker pattern): three cameras of two image sizes and focal lengths (2100–2750 px,
// 1.1–1.3 m) with a 17-point bar of 20 mm spacing, displays rolled up to ±25°; and two
// cameras 0.6 m apart converging on a 25-point bar of 14 mm spacing, 6 mm circles, at
// 1.25–1.4 m, rolled up to ±35°. `seed` draws the placements and the images' noise.
std::vector<LineMistakeRig> unlikeLineRigs(std::uint64_t seed);

// The tolerances of a good separate calibration (rod_mistakes.hpp's) and the display's pitch
// 1e-4, stated in the session as the gate tests do.
SessionTolerances goodLineTolerances();

// Renders `rig` into dir/base (once) and writes a copy with `mistake` made and the tolerances
// stated into dir/<name>; returns the copy, loaded.
Session writeLineMistakeSession(const std::filesystem::path& dir, const std::string& name,
                                const LineMistakeRig& rig, LineMistake mistake);

// Whether the gate refused `mistake` on `rig` and named it right in its first finding (the bar
// spacing for a spacing; the two cameras, or the two images and their placement, for an
// exchange; the camera and its focal length); for None, whether it passed. `why`: what was
// wrong.
bool lineGateNamedRight(const LineMistakeRig& rig, LineMistake mistake, const ModelFitGate& gate,
                        std::string* why = nullptr);

}  // namespace spancal
