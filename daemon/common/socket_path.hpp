#pragma once
// The control socket's path before the service binds it: what is there now, and removing it
// only when it is a stale socket of a previous run. Shared by the service's start and by
// `spancald --check` (config_checks.cpp), which must refuse the same paths without binding.
#include <optional>
#include <string>

namespace spancal::daemon {

// Before binding `path`: nothing there, or a socket nobody answers on (a previous run's,
// removed). Anything else is refused with an InputError naming the path and what it is: a
// regular file, a directory, a FIFO, a symbolic link… is never removed, and a socket a process
// answers on (another spancald) is never taken over — the message names that process's pid.
void clearStaleSocket(const std::string& path);

// What `path` names now if that is not a socket or nothing ("a regular file", "a directory",
// "a symbolic link to …"): what clearStaleSocket would refuse without connecting (--check).
std::optional<std::string> nonSocketAt(const std::string& path);

}  // namespace spancal::daemon
