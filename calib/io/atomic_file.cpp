#include "calib/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <random>
#include <string>
#include <utility>

#include "calib/core/error.hpp"

namespace spancal {

namespace {

[[noreturn]] void failErrno(const std::filesystem::path& file, const char* call) {
  throw InputError(file.string() + ": " + call + " failed: " + std::strerror(errno));
}

// Owns a file descriptor; closes it on every path out.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

}  // namespace

void writeFileAtomically(const std::filesystem::path& target, std::string_view content,
                         unsigned mode) {
  const std::filesystem::path dir =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::random_device rd;
  const std::filesystem::path tmp = dir / (std::string(kAtomicTempPrefix) +
                                           target.filename().string() + "-" + std::to_string(rd()));
  {
    Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode));
    if (fd.get() < 0) failErrno(tmp, "open");
    size_t done = 0;
    while (done < content.size()) {
      const ssize_t n = ::write(fd.get(), content.data() + done, content.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        const int saved = errno;
        ::unlink(tmp.c_str());
        errno = saved;
        failErrno(tmp, "write");
      }
      done += static_cast<size_t>(n);
    }
    // The umask may have narrowed the mode; the caller's mode is what the reader needs.
    if (::fchmod(fd.get(), mode) != 0 || ::fsync(fd.get()) != 0) {
      const int saved = errno;
      ::unlink(tmp.c_str());
      errno = saved;
      failErrno(tmp, "fchmod/fsync");
    }
    if (::close(fd.release()) != 0) {
      ::unlink(tmp.c_str());
      failErrno(tmp, "close");
    }
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    failErrno(target, "rename");
  }
  Fd dfd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (dfd.get() < 0 || ::fsync(dfd.get()) != 0) failErrno(dir, "fsync of directory");
}

int removeStaleTemporaries(const std::filesystem::path& dir) {
  int removed = 0;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(kAtomicTempPrefix, 0) == 0 && entry.is_regular_file()) {
      std::filesystem::remove(entry.path(), ec);
      if (!ec) ++removed;
    }
  }
  return removed;
}

}  // namespace spancal
