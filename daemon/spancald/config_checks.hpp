#pragma once
// Checks of a configuration that look at paths and at the machine (docs/reliability.md), kept
// apart from the key-by-key parsing of config.cpp.
#include <string>
#include <vector>

#include "daemon/spancald/config.hpp"
#include "daemon/spancald/toml_node.hpp"

namespace spancal::daemon {

// At load, from the text alone: the output and session folders are not under /proc, /sys or
// /dev, and neither is inside the other (pruning old sessions must never reach the
// extrinsics); the control socket's path fits sockaddr_un (107 bytes). Throws InputError at
// the key.
void checkConfigPaths(const TomlNode& root, const DaemonConfig& cfg);

// What must hold on this machine for the service to start (`spancald --check` and the start
// itself): the control socket's folder exists. Returns the problems, each naming the key.
std::vector<std::string> checkEnvironment(const DaemonConfig& cfg);

}  // namespace spancal::daemon
