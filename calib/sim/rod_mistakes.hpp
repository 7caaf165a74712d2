#pragma once
// The input mistakes of issue 24 (item 4), made on a written method-R session, and rigs unlike
// the project's default (simulateRodRig(RodSimOptions)) to make them on: what the model-fit gate
// (calib/rod/rod_gate.hpp) must refuse and name right. Used by tests/calib/pipeline and
// bench/pipeline/study_rod_mistakes (docs/accuracy.md, "Input mistakes on sessions unlike the
// default").
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "calib/io/session.hpp"
#include "calib/optim/model_fit_gate.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_simulation.hpp"
#include "calib/sim/session_mistakes.hpp"

namespace spancal {

enum class RodMistake {
  None,
  Pitch,              // the plate's pitch typed wrong, its circle diameters right
  SwappedIntrinsics,  // the intrinsics files of two cameras exchanged
  SwappedImages,      // two cameras' images exchanged within one placement
  FocalLength,        // one camera's focal length 2 % off
  RodOffset,          // one pin group's offset typed wrong
};
const char* rodMistakeName(RodMistake m);
inline constexpr RodMistake kRodMistakes[] = {RodMistake::Pitch, RodMistake::SwappedIntrinsics,
                                              RodMistake::SwappedImages, RodMistake::FocalLength,
                                              RodMistake::RodOffset};

// A rig and where each mistake is made on it.
struct RodMistakeRig : MistakeSite {  // swap, focal_camera: session_mistakes.hpp
  std::string name;
  RodRigSpec spec;
  int typo_group = 1;
  double typo_offset_mm = 0;
  double typed_pitch_mm = 0;  // for the plate's true pitch
};

// Two rigs unlike the default: three cameras of two image sizes and focal lengths at three pin
// groups 1500 and 1800 mm apart, a 9×7 plate of 40 mm pitch, rolls 0…+36° (one sign); and two
// cameras at 1.1–1.2 m with the rod along the plate's Y axis, the first group 400 mm along it,
// rolls −40…+18°. `seed` draws the placements' tilts and shifts.
std::vector<RodMistakeRig> unlikeRodRigs(std::uint64_t seed);

// The tolerances of a good separate calibration (intrinsics 1σ 0.3 px, k1 0.001, p 0.0002; rod
// pins 0.02 mm; plate 1e-4), stated in the session as the gate tests do.
SessionTolerances goodCalibrationTolerances();

// Renders `rig` into dir/base (once; render_options.seed for the images) and writes a copy with
// `mistake` made and the tolerances stated into dir/<name>; returns the copy, loaded.
Session writeRodMistakeSession(const std::filesystem::path& dir, const std::string& name,
                               const RodMistakeRig& rig, RodMistake mistake,
                               const RenderOptions& render_options);

// Whether the gate refused `mistake` on `rig` and named it right (the first finding: the pitch,
// never a rod group, for a pitch; the two cameras, or the two images and their placement, for
// an exchange; the camera and its focal length; the pin group, and with two groups the plate of
// another size as fitting as well); for None, whether it passed. `why`: what was wrong.
bool rodGateNamedRight(const RodMistakeRig& rig, RodMistake mistake, const ModelFitGate& gate,
                       std::string* why = nullptr);

}  // namespace spancal
