#pragma once
// A valid spancald configuration in a temporary folder (three cameras on a two-group rod),
// for tests to use as is or to break one key at a time.
#include <string>

#include "calib/io/intrinsics_file.hpp"
#include "support/temp_dir.hpp"

namespace spancal::testing {

inline CameraIntrinsics testIntrinsics() {
  CameraIntrinsics k;
  k.fx = k.fy = 2400;
  k.cx = 640.5;
  k.cy = 512.5;
  k.width = 1282;
  k.height = 1026;
  return k;
}

// The configuration text; `extra` is appended (to add tables) and `replace` pairs edit it.
inline std::string validConfigText(const TempDir& dir) {
  for (const char* n : {"cam1", "cam2", "cam3"})
    saveIntrinsics(dir.path() / (std::string(n) + ".yaml"), testIntrinsics());
  return R"([[camera]]
name = "cam1"
serial = "S1"
role = "base"
intrinsics = "cam1.yaml"

[[camera]]
name = "cam2"
serial = "S2"
intrinsics = "cam2.yaml"

[[camera]]
name = "cam3"
serial = "S3"
intrinsics = "cam3.yaml"

[trigger]
mode = "software"

[gpio]
backend = "pipe"
[[gpio.input]]
role = "foot_switch"
line = 3
[[gpio.input]]
role = "seated_A"
line = 4
[[gpio.output]]
role = "lamp_good"
line = 5

[method]
type = "R"
[method.target]
cols = 7
rows = 7
[method.rod]
direction_target = [1, 0, 0]
[[method.rod.group]]
name = "A"
offset_mm = 0
cameras = ["cam1"]
[[method.rod.group]]
name = "B"
offset_mm = 2340
cameras = ["cam2", "cam3"]

[plan]
placements = 4

[gates]
max_rms_px = 0.4

[control]
socket = "control.sock"
max_message_bytes = 4096

[output]
dir = "out"
mode = "0640"
history = 5

[sessions]
dir = "sessions"
keep = 3
)";
}

// The same rig calibrated by method L: a 21-point bar, the pairs (cam1, cam2), (cam1, cam3) in
// turn, a confirm input instead of the seated contact.
inline std::string methodLConfigText(const TempDir& dir) {
  std::string text = validConfigText(dir);
  const auto a = text.find("[method]"), b = text.find("[gates]");
  text.replace(a, b - a, R"([method]
type = "L"
[method.target]
type = "bar"
num_points = 21
spacing_mm = 15.84
marker_points = [1, 21]
[method.target.camera_ranges]
cam1 = [1, 10]
cam2 = [12, 21]
cam3 = [12, 21]

[plan]
placements = 5

)");
  const std::string seated = "role = \"seated_A\"";
  return text.replace(text.find(seated), seated.size(), "role = \"confirm\"");
}

}  // namespace spancal::testing
