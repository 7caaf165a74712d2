#include "daemon/common/socket_path.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <spdlog/spdlog.h>

#include "calib/core/error.hpp"

namespace spancal::daemon {

namespace {

std::string kindOf(const std::string& path, const struct stat& st) {
  if (S_ISREG(st.st_mode)) return "a regular file";
  if (S_ISDIR(st.st_mode)) return "a directory";
  if (S_ISFIFO(st.st_mode)) return "a FIFO";
  if (S_ISCHR(st.st_mode)) return "a character device";
  if (S_ISBLK(st.st_mode)) return "a block device";
  if (S_ISLNK(st.st_mode)) {
    std::string target(4096, '\0');
    const ssize_t n = ::readlink(path.c_str(), target.data(), target.size());
    return "a symbolic link" +
           (n > 0 ? " to " + target.substr(0, static_cast<std::size_t>(n)) : "");
  }
  return "not a socket";
}

}  // namespace

std::optional<std::string> nonSocketAt(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0 || S_ISSOCK(st.st_mode)) return std::nullopt;
  return kindOf(path, st);
}

void clearStaleSocket(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw InputError(path + ": cannot inspect the socket path: " + std::strerror(errno));
  }
  if (!S_ISSOCK(st.st_mode))
    throw InputError(path + ": is " + kindOf(path, st) +
                     ", not a socket; spancald replaces only a stale socket of its own, never "
                     "another file: move it away or set [control] socket to another path");
  // A socket: stale unless someone answers. Non-blocking, so a full listen backlog (EAGAIN)
  // reads as "answers" instead of blocking the start.
  sockaddr_un addr{};
  if (path.size() >= sizeof addr.sun_path)
    throw InputError(path + ": socket path too long (max " +
                     std::to_string(sizeof addr.sun_path - 1) + ")");
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) throw InputError(path + ": socket: " + std::strerror(errno));
  const int r = ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  const int err = errno;
  if (r == 0 || err == EAGAIN || err == EINPROGRESS) {
    ucred cred{};
    socklen_t len = sizeof cred;
    const bool known = r == 0 && ::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0;
    ::close(fd);
    throw InputError(path + ": another process " +
                     (known ? "(pid " + std::to_string(cred.pid) + ") " : std::string()) +
                     "answers on this socket: is spancald already running? Not taking it over "
                     "(stop the other one, or set [control] socket to another path)");
  }
  ::close(fd);
  if (err != ECONNREFUSED)
    throw InputError(path + ": cannot tell whether the socket is in use: " + std::strerror(err));
  if (::unlink(path.c_str()) != 0 && errno != ENOENT)
    throw InputError(path + ": cannot remove the stale socket: " + std::strerror(errno));
  spdlog::info("control: removed the stale socket {} (nobody answered on it)", path);
}

}  // namespace spancal::daemon
