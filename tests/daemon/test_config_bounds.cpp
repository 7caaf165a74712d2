// What `spancald --check` used to accept although it cannot calibrate or is absurd (issue 21):
// each is now refused with FILE:LINE: key: and what is accepted. The fuzz
// (test_config_fuzz.cpp) generates variants of every kind here through all seeds.
#include <gtest/gtest.h>

#include <regex>

#include "calib/core/error.hpp"
#include "daemon/common/config.hpp"
#include "daemon_fixture.hpp"

namespace spancal::daemon {
namespace {

using spancal::testing::TempDir;

std::string errorOf(const TempDir& dir, const std::string& text) {
  try {
    parseConfig(text, dir.path() / "spancald.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

struct Case {
  const char* what;
  const char* from;
  const char* to;
  const char* expect;  // regex
};

void expectAll(const std::vector<Case>& cases, bool method_l = false) {
  for (const Case& c : cases) {
    TempDir dir;
    const std::string seed = method_l ? spancal::testing::methodLConfigText(dir)
                                      : spancal::testing::validConfigText(dir);
    const std::string msg = errorOf(dir, replaced(seed, c.from, c.to));
    EXPECT_TRUE(std::regex_search(msg, std::regex(c.expect))) << c.what << ": " << msg;
  }
}

const char* kGates = "[gates]\nmax_rms_px = 0.4";
const char* kCam2 = "intrinsics = \"cam2.yaml\"";
const char* kSocket = "socket = \"control.sock\"";
const char* kSessions = "dir = \"sessions\"";

TEST(ConfigBounds, WhatTheTargetOrThePlanMakesImpossible) {
  expectAll({
      {"more points than the grid", kGates, "[gates]\nmax_rms_px = 0.4\nmin_points_per_view = 50",
       R"(^.*spancald\.toml:\d+: gates\.min_points_per_view: gates\.min_points_per_view = 50 can )"
       R"(never be met: the 7x7 grid has 49 circles; accepted: 4\.\.49$)"},
      {"check needs more than the grid", "[sessions]", "[check]\nmin_points = 50\n[sessions]",
       R"(spancald\.toml:\d+: check\.min_points: .*the 7x7 grid has 49 circles; accepted: 1\.\.49)"},
      {"two groups at one offset", "offset_mm = 2340", "offset_mm = 0",
       R"(spancald\.toml:\d+: method\.rod\.group\[1\]\.offset_mm: groups 'A' and 'B' are both at )"
       R"(0 mm: each pin group needs an offset of its own)"},
      {"more views than the plan gives", kGates,
       "[gates]\nmax_rms_px = 0.4\nmin_views_per_camera = 5",
       R"(spancald\.toml:\d+: gates\.min_views_per_camera: 5 can never be met: the plan gives )"
       R"(camera cam1 4 view\(s\); accepted: 1\.\.4)"},
  });
  expectAll({{"more points than a camera's range", "[gates]\nmax_rms_px = 0.4",
              "[gates]\nmax_rms_px = 0.4\nmin_points_per_view = 11",
              R"(gates\.min_points_per_view: .*camera cam1 sees at most 10 of the bar's 21 points )"
              R"(\(method\.target\.camera_ranges\); accepted: 4\.\.10)"}},
            true);
}

TEST(ConfigBounds, AbsurdValuesAndUnboundedCounts) {
  expectAll({
      {"exposure 1e12 us", kCam2, "intrinsics = \"cam2.yaml\"\nexposure_us = 1e12",
       R"(spancald\.toml:\d+: camera\[1\]\.exposure_us: must be > 0 and at most 10000000 µs \(10 s\), )"
       R"(got 1e\+12)"},
      {"packet size 1000000", kCam2, "intrinsics = \"cam2.yaml\"\npacket_size = 1000000",
       R"(spancald\.toml:\d+: camera\[1\]\.packet_size: must be between 576 and 9216)"},
      {"buffers 1000", kCam2, "intrinsics = \"cam2.yaml\"\nbuffer_count = 1000",
       R"(camera\[1\]\.buffer_count: must be between 2 and 64)"},
      {"history 1000000", "history = 5", "history = 1000000",
       R"(spancald\.toml:\d+: output\.history: must be between 0 and 1000)"},
      {"keep 1000000", "keep = 3", "keep = 1000000",
       R"(spancald\.toml:\d+: sessions\.keep: must be between 1 and 1000)"},
      {"frame timeout 1000 s", "[sessions]", "[session]\nframe_timeout_ms = 1000000\n[sessions]",
       R"(session\.frame_timeout_ms: must be between 1 and 60000)"},
      {"set window 1000 s", "mode = \"software\"", "mode = \"software\"\nset_window_ms = 1000000",
       R"(trigger\.set_window_ms: must be between 1 and 60000)"},
      {"free run 1e6 fps", "mode = \"software\"", "mode = \"software\"\nfree_run_fps = 1e6",
       R"(trigger\.free_run_fps: must be > 0 and at most 1000 frames/s)"},
      {"action key beyond 32 bits", "mode = \"software\"",
       "mode = \"software\"\naction_device_key = 4294967296",
       R"(trigger\.action_device_key: must be between 0 and 4294967295)"},
      {"idle timeout 1e6 s", kSocket, "socket = \"control.sock\"\nidle_timeout_s = 1000000",
       R"(control\.idle_timeout_s: must be between 1 and 86400)"},
      {"watchers take every slot", kSocket, "socket = \"control.sock\"\nmax_watchers = 64",
       R"(spancald\.toml:\d+: control\.max_watchers: must be between 0 and 63)"},
      {"uid beyond 32 bits", kSocket, "socket = \"control.sock\"\nallowed_users = [4294967296]",
       R"(control\.allowed_users\[0\]: must be between 0 and 4294967294)"},
  });
}

TEST(ConfigBounds, SocketPathsThatAreNoPlaceForASocket) {
  expectAll({
      {"under /proc", kSocket, "socket = \"/proc/c.sock\"",
       R"(spancald\.toml:\d+: control\.socket: /proc/c\.sock is under /proc, not a place for a )"
       R"(socket)"},
      {"under /sys", kSocket, "socket = \"/sys/fs/c.sock\"",
       R"(control\.socket: .* is under /sys)"},
  });
  // Inside the folders the service keeps (the issue's case: the committed extrinsics.yaml).
  TempDir dir;
  const std::string seed = spancal::testing::validConfigText(dir);
  for (const auto& [where, key] : {std::pair{"out/extrinsics.yaml", "output"},
                                   {"out/history/c.sock", "output"},
                                   {"sessions/c.sock", "sessions"},
                                   {"sessions", "sessions"}}) {
    const std::string path = (dir.path() / where).string();
    const std::string msg = errorOf(dir, replaced(seed, kSocket, "socket = \"" + path + "\""));
    EXPECT_TRUE(std::regex_search(
        msg, std::regex(R"(spancald\.toml:\d+: control\.socket: .* is inside )" + std::string(key) +
                        R"(\.dir \(.*\): the socket must not share a folder)")))
        << where << ": " << msg;
  }
}

TEST(ConfigBounds, ANulByteInAnyStringIsRefused) {
  expectAll({
      {"NUL in the socket", kSocket, "socket = \"a\\u0000b\"",
       R"(spancald\.toml:\d+: control\.socket: contains a NUL byte \(\\u0000, character 2\); no )"
       R"(setting takes one)"},
      {"NUL in sessions.dir", kSessions, "dir = \"sess\\u0000ions\"",
       R"(spancald\.toml:\d+: sessions\.dir: contains a NUL byte)"},
      {"NUL in output.dir", "dir = \"out\"", "dir = \"\\u0000\"",
       R"(spancald\.toml:\d+: output\.dir: contains a NUL byte \(\\u0000, character 1\))"},
      {"NUL in an intrinsics path", kCam2, "intrinsics = \"cam2.yaml\\u0000.txt\"",
       R"(spancald\.toml:\d+: camera\[1\]\.intrinsics: contains a NUL byte)"},
      {"NUL in a camera name", "name = \"cam3\"", "name = \"cam\\u00003\"",
       R"(camera\[2\]\.name: contains a NUL byte)"},
  });
}

// The bounds leave every real value in: the fixture's, the example's and the limits themselves.
TEST(ConfigBounds, TheLimitsThemselvesAreAccepted) {
  TempDir dir;
  std::string t = spancal::testing::validConfigText(dir);
  t = replaced(t, kCam2,
               "intrinsics = \"cam2.yaml\"\nexposure_us = 10000000\npacket_size = 9216\n"
               "buffer_count = 64");
  t = replaced(t, "history = 5", "history = 1000");
  t = replaced(t, "keep = 3", "keep = 1000");
  t = replaced(t, kSocket, "socket = \"control.sock\"\nmax_watchers = 63\nidle_timeout_s = 86400");
  t = replaced(t, kGates,
               "[gates]\nmax_rms_px = 0.4\nmin_points_per_view = 49\nmin_views_per_camera = 4");
  t = replaced(t, "[sessions]", "[check]\nmin_points = 49\n[sessions]");
  const DaemonConfig c = parseConfig(t, dir.path() / "spancald.toml");
  EXPECT_EQ(c.control.max_watchers, 63u);
  EXPECT_EQ(c.gates.min_points_per_view, 49);
  EXPECT_EQ(c.output.history, 1000);
  // Without the key the watcher cap follows a small max_connections (one slot stays).
  const DaemonConfig small = parseConfig(replaced(spancal::testing::validConfigText(dir), kSocket,
                                                  "socket = \"control.sock\"\nmax_connections = 4"),
                                         dir.path() / "spancald.toml");
  EXPECT_EQ(small.control.max_watchers, 3u);
}

}  // namespace
}  // namespace spancal::daemon
