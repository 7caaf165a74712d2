#include "daemon/common/instance_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "calib/core/error.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

InstanceLock::InstanceLock(const fs::path& dir, const char* key) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir.string() + " (" + key + "): cannot create: " + ec.message());
  const fs::path file = dir / kInstanceLockFile;
  // O_NOFOLLOW: a symlink planted at the lock's name is refused, not followed.
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0640);
  if (fd_ < 0)
    throw InputError(file.string() + " (" + key +
                     "): cannot open the instance lock: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK)
      throw InputError(file.string() + ": cannot lock: " + std::strerror(err));
    throw InputError(dir.string() + " (" + key + ") is in use by another spancald" +
                     (holder.empty() ? std::string() : " (pid " + holder + ")") + ", which holds " +
                     file.string() +
                     "; not starting a second one on it (stop the other, or give this "
                     "configuration its own " +
                     key + ")");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    // The lock holds without the pid; only a refused second start's message is poorer.
  }
}

InstanceLock::~InstanceLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace spancal::daemon
