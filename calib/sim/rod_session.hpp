#pragma once
// Writes a simulated rig as a session directory (docs/session-format.md) with rendered images
// and its ground truth (ground_truth.json), so that `spancal solve DIR` can be checked.
#include <filesystem>

#include "calib/io/session.hpp"
#include "calib/render/render.hpp"
#include "calib/rod/rod_simulation.hpp"

namespace spancal {

inline constexpr const char* kGroundTruthFile = "ground_truth.json";

// Renders every camera's view of every placement and writes the session into `dir` (which
// must not exist or be empty). Seeds of the images derive from options.seed.
// The rig comes from simulateRodRig() (calib/rod/rod_simulation.hpp); its views say which
// camera sees which group in which placement.
Session writeSimulatedRodSession(const std::filesystem::path& dir, const RodSimulation& sim,
                                 const RenderOptions& render_options);

// Ground truth: T_base_cam per camera (and T_base_rod per placement for method R).
struct GroundTruth {
  std::vector<std::string> cameras;
  std::vector<Pose> T_base_cam;
  std::vector<Pose> T_base_rod;
  nlohmann::json extra;  // render settings etc., kept for the record
};
void writeGroundTruth(const std::filesystem::path& file, const GroundTruth& truth);
GroundTruth readGroundTruth(const std::filesystem::path& file);

}  // namespace spancal
