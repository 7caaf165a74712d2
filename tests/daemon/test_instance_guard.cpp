// The control socket's path and the output folder's lock, in process (the real binary:
// tests/process/test_instance_guard.cpp). Only a stale socket is ever removed before binding:
// a regular file, a directory, a FIFO, a symlink (to a file or to a socket) and a socket that
// answers are refused naming the path and what it is, and left as they were. A second lock on
// one output folder is refused naming the holder's pid, and released when the first ends.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "calib/core/error.hpp"
#include "control_client.hpp"
#include "daemon/common/config.hpp"
#include "daemon/common/instance_lock.hpp"
#include "daemon/common/socket_path.hpp"
#include "daemon/spancald/control_server.hpp"
#include "spancald_process.hpp"

namespace spancal::daemon {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using spancal::testing::readWhole;
using spancal::testing::TempDir;

ControlServer::Handler echo() {
  return [](const json&, const PeerCredentials&) { return json{{"ok", true}}; };
}

std::string startError(const fs::path& socket) {
  ControlConfig cfg;
  cfg.socket = socket;
  try {
    ControlServer s(cfg, echo());
  } catch (const InputError& e) {
    return e.what();
  }
  return "(started)";
}

void has(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

TEST(SocketPath, AnythingButAStaleSocketIsRefusedAndLeftAsItWas) {
  TempDir dir;
  const fs::path file = dir.write("extrinsics.yaml", "revision: 3\n");
  has(startError(file), file.string() + ": is a regular file, not a socket");
  EXPECT_EQ(readWhole(file), "revision: 3\n");

  const fs::path folder = dir.path() / "folder";
  fs::create_directories(folder / "inside");
  has(startError(folder), folder.string() + ": is a directory");
  EXPECT_TRUE(fs::is_directory(folder / "inside"));

  const fs::path fifo = dir.path() / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  has(startError(fifo), fifo.string() + ": is a FIFO");
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));

  const fs::path link = dir.path() / "link.sock";
  fs::create_symlink(file, link);
  has(startError(link), link.string() + ": is a symbolic link to " + file.string());
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  EXPECT_EQ(readWhole(file), "revision: 3\n");

  // And `--check`'s view of the same paths (no connect).
  EXPECT_EQ(nonSocketAt(file.string()).value_or(""), "a regular file");
  EXPECT_EQ(nonSocketAt(fifo.string()).value_or(""), "a FIFO");
  EXPECT_FALSE(nonSocketAt((dir.path() / "nothing").string()).has_value());
}

TEST(SocketPath, ALiveSocketIsNotTakenOverAStaleOneIsReplaced) {
  TempDir dir;
  const fs::path path = dir.path() / "control.sock";
  {
    ControlConfig cfg;
    cfg.socket = path;
    ControlServer first(cfg, echo());
    has(startError(path), path.string() + ": another process (pid " + std::to_string(::getpid()) +
                              ") answers on this socket");
    spancal::testing::ControlClient c(path.string());
    EXPECT_TRUE(c.request(R"({"cmd":"ping"})").has_value()) << "the first still answers";
  }
  EXPECT_FALSE(fs::exists(fs::symlink_status(path))) << "removed at the end";

  // A socket nobody listens on (as kill -9 leaves one): replaced.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ::close(fd);
  ASSERT_TRUE(fs::is_socket(fs::symlink_status(path)));
  EXPECT_EQ(startError(path), "(started)");
}

TEST(SocketPath, TheEndRemovesOnlyTheSocketItBound) {
  TempDir dir;
  const fs::path path = dir.path() / "control.sock";
  ControlConfig cfg;
  cfg.socket = path;
  {
    ControlServer s(cfg, echo());
    fs::remove(path);  // someone replaces the socket by a file while the server runs
    std::ofstream(path) << "keep me";
  }
  EXPECT_EQ(readWhole(path), "keep me");
}

TEST(InstanceLockTest, ASecondLockOnOneFolderIsRefusedNamingThePid) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  {
    InstanceLock first(out, "output.dir");
    EXPECT_EQ(readWhole(out / kInstanceLockFile), std::to_string(::getpid()) + "\n");
    try {
      InstanceLock second(out, "output.dir");
      ADD_FAILURE() << "a second lock was granted";
    } catch (const InputError& e) {
      has(e.what(), out.string() + " (output.dir) is in use by another spancald (pid " +
                        std::to_string(::getpid()) + ")");
    }
  }
  EXPECT_NO_THROW(InstanceLock again(out, "output.dir")) << "released with the first";
}

}  // namespace
}  // namespace spancal::daemon
