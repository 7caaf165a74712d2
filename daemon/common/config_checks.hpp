#pragma once
// Checks of a configuration that look at paths and at the machine (docs/reliability.md), kept
// apart from the key-by-key parsing of config.cpp.
#include <string>
#include <vector>

#include "daemon/common/config.hpp"
#include "daemon/common/toml_node.hpp"

namespace spancal::daemon {

// At load, from the text alone: the output and session folders are not under /proc, /sys or
// /dev, and neither is inside the other (pruning old sessions must never reach the
// extrinsics); the control socket's path fits sockaddr_un (107 bytes), is not under /proc or
// /sys and not inside the output or sessions folder (its start must never have to replace a
// file there). Throws InputError at the key.
void checkConfigPaths(const TomlNode& root, const DaemonConfig& cfg);

// At load: what the target and the plan make impossible. gates.min_points_per_view and
// check.min_points / min_bar_points at most the points a camera's view can hold (the grid's
// circles, the bar points of the camera's range); no two rod groups at one offset (the rod's
// scale comes from their distance); an explicit gates.min_views_per_camera at most the views
// the plan gives that camera. Throws InputError at the key, saying what is accepted.
void checkAgainstTargetAndPlan(const TomlNode& root, const DaemonConfig& cfg);

// What must hold on this machine for the service to start (`spancald --check` and the start
// itself): the control socket's folder exists and its path names nothing or a socket (the
// start removes only a stale socket). Returns the problems, each naming the key.
std::vector<std::string> checkEnvironment(const DaemonConfig& cfg);

// Where the solve's 1σ for each input will come from (`spancald --check` prints it, the start
// logs it): per camera its intrinsics file's covariance, [tolerances] intrinsics_sigma or
// nothing (held exact); the rod and plate (R) or the bar (L) and the temperature. `exact` marks
// an input taken as exact, whose error the calibration's 1σ then leaves out.
struct InputUncertaintyNote {
  bool exact = false;
  std::string text;
};
std::vector<InputUncertaintyNote> describeInputUncertainty(const DaemonConfig& cfg);

}  // namespace spancal::daemon
