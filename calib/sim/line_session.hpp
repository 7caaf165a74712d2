#pragma once
// Writes a simulated method-L session (the bar target, Liu et al. 2008) as a session directory
// with rendered images and ground truth, like rod_session.hpp does for method R.
#include <filesystem>

#include "calib/io/session.hpp"
#include "calib/line/line_simulation.hpp"

namespace spancal {

// Renders every view of config (config.render is forced on) and writes the session into `dir`
// (which must not exist or be empty), with ground_truth.json. The evaluation placements of the
// simulation (the paper's check) are not part of the session.
Session writeSimulatedLineSession(const std::filesystem::path& dir, LineSimConfig config);

}  // namespace spancal
