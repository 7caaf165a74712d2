#pragma once
// Defaults for camera models whose wiring and streaming we know, applied where the
// configuration says nothing. Pure: the model's identity in, settings out.
//
// Basler ace GigE (acA…-…gm/gc, "Basler" vendor over GigE Vision): the opto-coupled input is
// Line1 (the other lines differ between models: the I/O pages of each model's manual), the
// factory user set may run ExposureAuto/GainAuto
// continuously, which would change the images between shots of one calibration, and the
// factory packet size is 1500 B: the stream should use the largest size the link passes.
#include <optional>
#include <string>

namespace spancal::acquire {

struct KnownCameraDefaults {
  std::string family;                  // "Basler ace GigE"; empty: no known defaults
  std::string trigger_line;            // hardware trigger source where the configuration gives none
  bool auto_exposure_off = false;      // ExposureAuto = Off and GainAuto = Off
  bool negotiate_packet_size = false;  // GigE: largest packet the link passes (auto packet size)
  // Inter-packet delay per camera sharing one link (ns), used by `spancal config init` to
  // stagger them; one camera per link needs none.
  std::int64_t packet_delay_step_ns = 0;
};

// vendor and model as the camera reports them (DeviceVendorName, DeviceModelName).
KnownCameraDefaults known_camera_defaults(const std::string& vendor, const std::string& model,
                                          bool gige);

// The trigger line when the configuration names none: the known default, else "Line0".
std::string default_trigger_line(const KnownCameraDefaults& d);

}  // namespace spancal::acquire
