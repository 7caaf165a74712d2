#pragma once
// `spancald --check` opens what a start opens (nginx -t does the same): the output and session
// folders, the GPIO chip and every configured line, each camera that can be reached, and says
// which of them would fail at start, with the start's own messages (the same code throws them).
// Nothing is changed: the folders are not created, the commit store is not repaired, and what is
// opened is closed again. While a spancald holds the output folder, its GPIO lines and cameras
// are busy by design and are not opened (the answer says so).
#include <string>
#include <vector>

#include "daemon/common/config.hpp"

namespace spancal::daemon {

struct StartProbe {
  std::vector<std::string> failures;  // each one a start failure, as the start words it
  std::vector<std::string> notes;     // what the start survives (a camera not reachable now)
  int running_pid = 0;                // a spancald holding output.dir (0: none)
};

// `gpio_fifo`: the pipe backend's FIFO as given to --gpio-fifo (empty: none).
StartProbe probeStart(const DaemonConfig& cfg, const std::string& gpio_fifo);

// The pid in OUTPUT/.spancald.lock while a process holds the lock; 0 when nobody does (or the
// folder or file does not exist). Only reads.
int instanceLockHolder(const std::filesystem::path& output_dir);

}  // namespace spancal::daemon
