#include "acquire/known_cameras.hpp"

#include <algorithm>
#include <cctype>

namespace spancal::acquire {

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}
}  // namespace

KnownCameraDefaults known_camera_defaults(const std::string& vendor, const std::string& model,
                                          bool gige) {
  KnownCameraDefaults d;
  // ace GigE model names: "acA1300-60gm", "acA2440-20gc"; ace USB ones end in "um"/"uc".
  const std::string m = lower(model);
  if (gige && lower(vendor).rfind("basler", 0) == 0 && m.rfind("aca", 0) == 0) {
    d.family = "Basler ace GigE";
    d.trigger_line = "Line1";
    d.auto_exposure_off = true;
    d.negotiate_packet_size = true;
    // A 8192-byte packet takes ~66 us at 1 Gb/s: delaying each further camera on the link by
    // that much interleaves their packets instead of colliding them in the switch buffer.
    d.packet_delay_step_ns = 66'000;
  }
  return d;
}

std::string default_trigger_line(const KnownCameraDefaults& d) {
  return d.trigger_line.empty() ? "Line0" : d.trigger_line;
}

}  // namespace spancal::acquire
