#include "calib/io/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "calib/core/error.hpp"

namespace spancal {

namespace {

const char* kindOf(mode_t m) {
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISDIR(m)) return "a directory";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

// Closes the descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string readInputFile(const std::filesystem::path& file, std::size_t max_bytes,
                          const std::string& what) {
  const std::string name = file.string();
  // O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then refuses it.
  Fd f{::open(name.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY)};
  if (f.fd < 0) {
    const int e = errno;
    if (e == ELOOP) throw InputError(name + ": " + what + ": too many levels of symbolic links");
    if (e == ENOENT) throw InputError(name + ": " + what + " not found");
    throw InputError(name + ": " + what + ": cannot open: " + std::strerror(e));
  }
  struct stat st {};
  if (::fstat(f.fd, &st) != 0)
    throw InputError(name + ": " + what + ": cannot stat: " + std::strerror(errno));
  if (!S_ISREG(st.st_mode))
    throw InputError(name + ": " + what + " is " + kindOf(st.st_mode) + ", not a regular file");
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes)
    throw InputError(name + ": " + what + " is " + std::to_string(st.st_size) +
                     " bytes; more than the limit of " + std::to_string(max_bytes));
  // O_NONBLOCK has no effect on a regular file: these reads are ordinary blocking ones.
  std::string out(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t got = 0;
  while (got < out.size()) {
    const ssize_t n = ::read(f.fd, out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(name + ": " + what + ": read failed: " + std::strerror(errno));
    if (n == 0) break;  // shrank while we read: take what is there
    got += static_cast<std::size_t>(n);
  }
  out.resize(got);
  // Grown while we read (or a /proc-like file reporting size 0): read on up to the limit.
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(f.fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    if (out.size() + static_cast<std::size_t>(n) > max_bytes)
      throw InputError(name + ": " + what + " is larger than the limit of " +
                       std::to_string(max_bytes) + " bytes");
    out.append(buf, static_cast<std::size_t>(n));
  }
  return out;
}

}  // namespace spancal
