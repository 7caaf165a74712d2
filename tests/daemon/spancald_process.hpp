#pragma once
// The real spancald binary as a child process for tests that need the whole program (its
// main(): the instance lock, the socket checks, the control server under load): a
// configuration whose cameras are absent (the service starts and stays up, refusing sessions)
// and no GPIO, so no namespace, camera or root is needed.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "control_client.hpp"
#include "daemon_fixture.hpp"

namespace spancal::testing {

// validConfigText with serials no camera has, no [gpio], and the socket at `socket`.
inline std::string absentCamerasConfig(const TempDir& dir, const std::string& socket) {
  std::string t = validConfigText(dir);
  auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
  };
  for (const char* s : {"S1", "S2", "S3"})
    replace(std::string("serial = \"") + s + "\"", std::string("serial = \"ABSENT-") + s + "\"");
  const auto gpio = t.find("[gpio]");
  t.erase(gpio, t.find("[method]") - gpio);
  replace("socket = \"control.sock\"", "socket = \"" + socket + "\"");
  return t;
}

inline std::string readWhole(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class SpancaldChild {
 public:
  // Starts `binary --config config`; output into `log`.
  SpancaldChild(const std::string& binary, const std::filesystem::path& config,
                const std::filesystem::path& log)
      : log_(log) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::execl(binary.c_str(), "spancald", "--config", config.c_str(), "--log-level", "info",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~SpancaldChild() {
    if (alive()) {
      ::kill(pid_, SIGTERM);
      for (int i = 0; i < 200 && alive(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (alive()) ::kill(pid_, SIGKILL);
    }
    if (status_ < 0) ::waitpid(pid_, &status_, 0);
  }
  SpancaldChild(const SpancaldChild&) = delete;
  SpancaldChild& operator=(const SpancaldChild&) = delete;

  pid_t pid() const { return pid_; }
  bool alive() {
    if (status_ >= 0 || pid_ <= 0) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) status_ = st;
    return status_ < 0;
  }
  // Waits for the process to end on its own; its exit code, or -1 if still running.
  int exitCode(std::chrono::seconds limit) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (alive() && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (alive()) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  }
  // True once `socket` answers a ping (discovery of the absent cameras takes a few seconds).
  bool answers(const std::string& socket, std::chrono::seconds limit = std::chrono::seconds(60)) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < end && alive()) {
      ControlClient c(socket);
      if (c.connected() && c.request(R"({"cmd":"ping"})", 2000)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  }
  std::string log() const { return readWhole(log_); }

 private:
  std::filesystem::path log_;
  pid_t pid_ = -1;
  int status_ = -1;
};

}  // namespace spancal::testing
