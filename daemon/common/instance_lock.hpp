#pragma once
// One service per output folder: a second spancald on the same configuration (or another one
// naming the same output.dir) must not repair, commit or prune beside the first. The lock is an
// exclusive flock(2) on OUTPUT/.spancald.lock, held for the service's life and released by the
// kernel however the process ends (kill -9 included, so no stale lock is ever left); the file
// carries the holder's pid, so a refused start can say which process holds it.
#include <filesystem>

namespace spancal::daemon {

inline constexpr const char* kInstanceLockFile = ".spancald.lock";

class InstanceLock {
 public:
  // Creates `dir` if needed and takes the lock. Throws InputError naming the folder, the
  // configuration key (`key`, e.g. "output.dir") and the pid that holds it.
  InstanceLock(const std::filesystem::path& dir, const char* key);
  ~InstanceLock();
  InstanceLock(const InstanceLock&) = delete;
  InstanceLock& operator=(const InstanceLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace spancal::daemon
