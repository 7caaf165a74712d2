#pragma once
// Runs a scenario in a forked child inside a fresh network namespace with extra loopback
// addresses, so several Aravis GV fake cameras (one per address) talk real GVCP/GVSP without
// touching the host's interfaces. The child reports failures as text through a pipe; the
// parent turns them into test failures. Where no namespace can be made (no CAP_SYS_ADMIN and
// no user namespaces, or a seccomp profile that forbids unshare) the result is `skipped` with
// the reason: callers hand it to SPANCAL_CANNOT_RUN, which fails under CI and skips elsewhere.
#include <fcntl.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>

#include "../support/cannot_run.hpp"

namespace spancal::acquire::testing {

struct NetnsResult {
  bool skipped = false;
  std::string text;  // skip reason, or failures (empty = passed)
};

inline bool write_file(const char* path, const std::string& s) {
  const int fd = open(path, O_WRONLY);
  if (fd < 0) return false;
  const bool ok = write(fd, s.data(), s.size()) == ssize_t(s.size());
  close(fd);
  return ok;
}

// scenario returns "" on success or a description of what failed.
inline NetnsResult run_in_netns(int n_addresses, const std::function<std::string()>& scenario,
                                int timeout_s = 50) {
  int p[2];
  // Not a missing capability: a failure of the test itself.
  if (pipe(p) != 0) return {false, std::string("pipe() failed: ") + std::strerror(errno)};
  const pid_t pid = fork();
  if (pid < 0) {
    const std::string why = std::string("fork() failed: ") + std::strerror(errno);
    close(p[0]);
    close(p[1]);
    return {false, why};
  }
  if (pid == 0) {
    close(p[0]);
    auto say = [&](const std::string& s) {
      [[maybe_unused]] auto n = write(p[1], s.data(), s.size());
    };
    const uid_t uid = getuid();
    const gid_t gid = getgid();
    if (unshare(CLONE_NEWNET) != 0) {
      const std::string net = std::strerror(errno);
      if (unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0) {
        const std::string user = std::strerror(errno);
        say("SKIP: cannot create a network namespace: unshare(CLONE_NEWNET): " + net +
            ", unshare(CLONE_NEWUSER|CLONE_NEWNET): " + user +
            ". The test gives each GigE Vision fake camera its own 127.0.0.x inside one; run it "
            "as root, or where user namespaces are allowed (sysctl "
            "kernel.unprivileged_userns_clone=1, a container without a seccomp profile that "
            "forbids unshare)");
        _exit(0);
      }
      write_file("/proc/self/setgroups", "deny");
      write_file("/proc/self/uid_map", "0 " + std::to_string(uid) + " 1");
      write_file("/proc/self/gid_map", "0 " + std::to_string(gid) + " 1");
    }
    if (std::system("command -v ip >/dev/null 2>&1") != 0) {
      say("SKIP: the `ip` program (Debian package iproute2) is not installed; the test needs it "
          "to add loopback addresses in its network namespace");
      _exit(0);
    }
    std::string cmd = "ip link set lo up";
    for (int i = 0; i < n_addresses; ++i) {
      cmd += " && ip addr add 127.0.0." + std::to_string(2 + i) + "/8 dev lo";
    }
    if (std::system((cmd + " >/dev/null 2>&1").c_str()) != 0) {
      say("SKIP: in the network namespace `" + cmd + "` failed (netlink refused?)");
      _exit(0);
    }
    alarm(unsigned(timeout_s));
    say(scenario());
    _exit(0);
  }
  close(p[1]);
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = read(p[0], buf, sizeof buf)) > 0) out.append(buf, std::size_t(n));
  close(p[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (out.rfind("SKIP: ", 0) == 0) return {true, out.substr(6)};
  if (!WIFEXITED(status)) out += " (child died: signal " + std::to_string(WTERMSIG(status)) + ")";
  return {false, out};
}

}  // namespace spancal::acquire::testing
