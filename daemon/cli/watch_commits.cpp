// `spancal watch --commits`: one line per committed revision, read from the extrinsics folder
// itself (inotify on it, the `current` link resolved once per change). No control socket: the
// measurement software's read-only group (spancal-read) can read the folder, not talk to the
// service. docs/output-format.md, "Learning of a commit".
#include <poll.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "calib/core/error.hpp"
#include "daemon/cli/commands.hpp"
#include "daemon/common/commit_store.hpp"

namespace spancal::cli {

namespace fs = std::filesystem;

namespace {

// The revision `current` names now, -1 without one.
int currentRevision(const fs::path& dir) {
  std::error_code ec;
  const fs::path t = fs::read_symlink(dir / daemon::kCurrentLink, ec);
  if (ec || t.parent_path() != "history") return -1;
  return daemon::revisionOfDirName(t.filename().string());
}

}  // namespace

int watchCommits(const fs::path& dir, int count, bool as_json) {
  const int fd = ::inotify_init1(IN_CLOEXEC);
  if (fd < 0) throw InputError(std::string("inotify_init1: ") + std::strerror(errno));
  // Watch first, then look: a commit in between is seen either way.
  if (::inotify_add_watch(fd, dir.c_str(), IN_MOVED_TO | IN_CREATE) < 0) {
    const int e = errno;
    ::close(fd);
    throw InputError(dir.string() + ": cannot watch (" + std::strerror(e) +
                     "); is it spancald's [output] dir, and are you in its group (spancal-read)?");
  }
  int last = -1, printed = 0;
  auto report = [&] {
    const int r = currentRevision(dir);
    if (r < 0 || r == last) return;
    last = r;
    char name[16];
    std::snprintf(name, sizeof name, "r%06d", r);
    const fs::path rdir = dir / "history" / name;
    try {
      const daemon::CommitRecord c = daemon::verifyRevisionDir(rdir, r);
      if (as_json)
        std::printf("%s\n", nlohmann::json{{"event", "commit"},
                                           {"revision", r},
                                           {"session_id", c.session_id},
                                           {"created", c.created},
                                           {"method", c.method},
                                           {"dir", rdir.string()}}
                                .dump()
                                .c_str());
      else
        std::printf("revision %d  session %s  created %s  method %s  %s\n", r, c.session_id.c_str(),
                    c.created.c_str(), c.method.c_str(), rdir.c_str());
    } catch (const InputError& e) {
      std::fprintf(stderr, "spancal: revision %d does not verify: %s\n", r, e.what());
    }
    std::fflush(stdout);
    ++printed;
  };
  report();
  char buf[4096] __attribute__((aligned(__alignof__(inotify_event))));
  while (count <= 0 || printed < count) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    bool current_changed = false;
    for (ssize_t at = 0; at < n;) {
      const auto* ev = reinterpret_cast<const inotify_event*>(buf + at);
      if (ev->len > 0 && std::strcmp(ev->name, daemon::kCurrentLink) == 0) current_changed = true;
      if (ev->mask & IN_IGNORED) {  // the folder itself went away
        ::close(fd);
        throw InputError(dir.string() + ": removed while watched");
      }
      at += static_cast<ssize_t>(sizeof(inotify_event) + ev->len);
    }
    if (current_changed) report();
  }
  ::close(fd);
  return 0;
}

}  // namespace spancal::cli
