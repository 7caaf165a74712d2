#pragma once
// What is on the camera network: Aravis discovery (GigE Vision broadcast on every interface,
// USB3 Vision), each device described with what an installer needs to find and fix a camera
// that does not answer — identity, address, the host interface it is reached through (MTU,
// link speed) and whether it can be opened, with the reason when not. `spancal cameras` and
// `spancal config init` print it.
#include <string>
#include <vector>

#include "acquire/known_cameras.hpp"

namespace spancal::acquire {

struct DiscoveredCamera {
  std::string device_id;  // Aravis id ("Basler-21234567"): `id:` selector
  std::string vendor, model, serial, protocol;
  std::string address;            // IPv4 (GigE), empty otherwise
  std::string mac;                // GigE: the physical id
  std::string interface;          // host interface on the camera's subnet, empty when none is
  std::string interface_address;  // its address/prefix
  int interface_mtu = 0;          // bytes; 0 unknown
  int link_speed_mbps = 0;        // 0 unknown (virtual links report none)
  // After opening it (reachable):
  bool reachable = false;
  std::string why;      // when not reachable: what failed and what to check
  std::string user_id;  // DeviceUserID
  int packet_size = 0;  // current GevSCPSPacketSize
  int sensor_width = 0, sensor_height = 0;
  KnownCameraDefaults known;
};

// Runs discovery (~1 s for GigE) and opens each device unless `open` is false.
std::vector<DiscoveredCamera> discover_cameras(bool open = true);

// The host interface whose IPv4 subnet holds `address`: name, "a.b.c.d/prefix", MTU, speed.
struct HostInterface {
  std::string name, address;
  int mtu = 0, speed_mbps = 0;
};
std::vector<HostInterface> host_interfaces();
const HostInterface* interface_for(const std::vector<HostInterface>& interfaces,
                                   const std::string& address);

}  // namespace spancal::acquire
