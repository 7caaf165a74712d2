#include "daemon/common/start_probe.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "acquire/camera.hpp"
#include "acquire/errors.hpp"
#include "acquire/gpio_libgpiod.hpp"
#include "daemon/common/instance_lock.hpp"

namespace spancal::daemon {

namespace fs = std::filesystem;

int instanceLockHolder(const fs::path& output_dir) {
  const fs::path file = output_dir / kInstanceLockFile;
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return 0;
  int pid = 0;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0 && errno == EWOULDBLOCK) {
    char buf[32] = {};
    if (::pread(fd, buf, sizeof buf - 1, 0) > 0) pid = std::atoi(buf);
    if (pid <= 0) pid = -1;  // held, pid not written yet
  }
  ::close(fd);
  return pid;
}

namespace {

// What the start does to `dir` (create it, write into it), asked without doing it: the nearest
// folder that exists must let this user create or write. Worded as InstanceLock and the
// session recorder word their failures.
void probeFolder(const fs::path& dir, const char* key, StartProbe& p) {
  std::error_code ec;
  fs::path existing = dir;
  while (!fs::exists(existing, ec) && existing.has_parent_path() &&
         existing != existing.parent_path())
    existing = existing.parent_path();
  if (existing == dir && !fs::is_directory(dir, ec)) {
    p.failures.push_back(dir.string() + " (" + key + "): cannot create: it exists and is not a " +
                         "folder");
    return;
  }
  if (existing != dir && !fs::is_directory(existing, ec)) {
    p.failures.push_back(dir.string() + " (" + key + "): cannot create: " + existing.string() +
                         " is not a folder");
    return;
  }
  if (::access(existing.c_str(), W_OK | X_OK) != 0) {
    const std::string why = std::strerror(errno);
    p.failures.push_back(existing == dir ? dir.string() + " (" + key + "): cannot write: " + why
                                         : dir.string() + " (" + key + "): cannot create: " + why +
                                               " (in " + existing.string() + ")");
  }
}

// The commit store gives output.dir the group output.group (set-gid): only root or a member of
// that group may (commit_store.cpp words the failure so).
void probeGroup(const DaemonConfig& cfg, StartProbe& p) {
  if (!cfg.output.gid || ::geteuid() == 0) return;
  const auto gid = static_cast<gid_t>(*cfg.output.gid);
  struct stat st {};
  if (::stat(cfg.output.dir.c_str(), &st) == 0 && st.st_gid == gid && (st.st_mode & S_ISGID))
    return;  // already so: the start leaves it
  std::vector<gid_t> groups(static_cast<std::size_t>(std::max(::getgroups(0, nullptr), 0)));
  const int n = ::getgroups(static_cast<int>(groups.size()), groups.data());
  groups.resize(static_cast<std::size_t>(std::max(n, 0)));
  if (::getegid() == gid || std::find(groups.begin(), groups.end(), gid) != groups.end()) return;
  p.failures.push_back(cfg.output.dir.string() + ": cannot give it group " + std::to_string(gid) +
                       " (is the service a member of that group?)");
}

// Every line alone, so that each failing one is named (a backend stops at its first).
void probeGpio(const DaemonConfig& cfg, const std::string& fifo, StartProbe& p) {
  if (cfg.gpio_backend == "pipe" && !fifo.empty()) {
    const int fd = ::open(fifo.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
      p.failures.push_back(fifo + ": cannot open the GPIO FIFO");
    else
      ::close(fd);
  }
  if (cfg.gpio_backend != "libgpiod") return;
  auto tryOpen = [&](const acquire::GpioConfig& one) {
    try {
      acquire::LibgpiodBackend backend(one);
    } catch (const std::exception& e) {
      p.failures.push_back(e.what());
    }
  };
  for (const auto& in : cfg.gpio.inputs) {
    acquire::GpioConfig one = cfg.gpio;
    one.inputs = {in};
    one.outputs.clear();
    tryOpen(one);
  }
  for (const auto& out : cfg.gpio.outputs) {
    acquire::GpioConfig one = cfg.gpio;
    one.inputs.clear();
    one.outputs = {out};
    tryOpen(one);
  }
}

// Each camera opened alone, as the start's rig does: a camera that cannot be reached now is
// a note (the service starts and refuses sessions naming it until it is back); one whose
// settings it refuses (the image size against the intrinsics, a trigger it lacks) is a failure.
void probeCameras(const DaemonConfig& cfg, StartProbe& p) {
  for (std::size_t i = 0; i < cfg.cameras.size(); ++i) {
    const CameraEntry& c = cfg.cameras[i];
    try {
      acquire::Camera cam(static_cast<int>(i), c.acquisition);
      cam.open(cfg.trigger);
      cam.close();
    } catch (const acquire::ConfigError& e) {
      p.failures.push_back("camera " + c.name + ": " + e.what());
    } catch (const std::exception& e) {
      p.notes.push_back("camera " + c.name + ": not reachable now (" + e.what() +
                        "); the service starts and refuses sessions until it is");
    }
  }
}

}  // namespace

StartProbe probeStart(const DaemonConfig& cfg, const std::string& gpio_fifo) {
  StartProbe p;
  probeFolder(cfg.output.dir, "output.dir", p);
  probeFolder(cfg.sessions.dir, "sessions.dir", p);
  probeGroup(cfg, p);
  p.running_pid = instanceLockHolder(cfg.output.dir);
  if (p.running_pid != 0) {
    p.notes.push_back(
        "spancald" +
        (p.running_pid > 0 ? " (pid " + std::to_string(p.running_pid) + ")" : std::string()) +
        " is running on " + cfg.output.dir.string() +
        ": the GPIO lines and cameras it holds were not opened by this check");
    return p;
  }
  probeGpio(cfg, gpio_fifo, p);
  probeCameras(cfg, p);
  return p;
}

}  // namespace spancal::daemon
