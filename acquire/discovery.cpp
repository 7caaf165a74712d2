#include "acquire/discovery.hpp"

#include <arpa/inet.h>
#include <arv.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <memory>

namespace spancal::acquire {

namespace {

std::string text(const char* s) { return s ? s : ""; }

int prefixLength(std::uint32_t mask_host_order) {
  int n = 0;
  while (mask_host_order & 0x80000000u) {
    ++n;
    mask_host_order <<= 1;
  }
  return n;
}

struct Inet4 {
  std::uint32_t addr = 0, mask = 0;  // host order
};

int interfaceMtu(const std::string& name) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return 0;
  ifreq req{};
  std::strncpy(req.ifr_name, name.c_str(), IFNAMSIZ - 1);
  const int mtu = ::ioctl(fd, SIOCGIFMTU, &req) == 0 ? req.ifr_mtu : 0;
  ::close(fd);
  return mtu;
}

int linkSpeed(const std::string& name) {
  std::ifstream in("/sys/class/net/" + name + "/speed");
  int speed = 0;
  if (!(in >> speed) || speed < 0) return 0;  // virtual links: -1 or EINVAL
  return speed;
}

std::vector<std::pair<HostInterface, Inet4>> interfacesWithMasks() {
  std::vector<std::pair<HostInterface, Inet4>> out;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return out;
  for (ifaddrs* a = list; a != nullptr; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET || !a->ifa_netmask) continue;
    if (!(a->ifa_flags & IFF_UP)) continue;
    Inet4 n;
    n.addr = ntohl(reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr.s_addr);
    n.mask = ntohl(reinterpret_cast<const sockaddr_in*>(a->ifa_netmask)->sin_addr.s_addr);
    char buf[INET_ADDRSTRLEN] = {};
    const in_addr ia{htonl(n.addr)};
    ::inet_ntop(AF_INET, &ia, buf, sizeof buf);
    HostInterface h;
    h.name = a->ifa_name;
    h.address = std::string(buf) + "/" + std::to_string(prefixLength(n.mask));
    h.mtu = interfaceMtu(h.name);
    h.speed_mbps = linkSpeed(h.name);
    out.emplace_back(h, n);
  }
  ::freeifaddrs(list);
  return out;
}

}  // namespace

std::vector<HostInterface> host_interfaces() {
  std::vector<HostInterface> out;
  for (auto& [h, n] : interfacesWithMasks()) out.push_back(h);
  return out;
}

const HostInterface* interface_for(const std::vector<HostInterface>& interfaces,
                                   const std::string& address) {
  in_addr ia{};
  if (::inet_pton(AF_INET, address.c_str(), &ia) != 1) return nullptr;
  const std::uint32_t a = ntohl(ia.s_addr);
  const HostInterface* best = nullptr;
  int best_prefix = -1;
  for (const auto& h : interfaces) {
    const auto slash = h.address.find('/');
    in_addr ha{};
    if (slash == std::string::npos ||
        ::inet_pton(AF_INET, h.address.substr(0, slash).c_str(), &ha) != 1)
      continue;
    const int prefix = std::stoi(h.address.substr(slash + 1));
    const std::uint32_t mask = prefix == 0 ? 0 : ~std::uint32_t(0) << (32 - prefix);
    if ((ntohl(ha.s_addr) & mask) == (a & mask) && prefix > best_prefix) {
      best = &h;
      best_prefix = prefix;
    }
  }
  return best;
}

std::vector<DiscoveredCamera> discover_cameras(bool open) {
  arv_update_device_list();
  const std::vector<HostInterface> interfaces = host_interfaces();
  std::vector<DiscoveredCamera> out;
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
    DiscoveredCamera d;
    d.device_id = text(arv_get_device_id(i));
    d.vendor = text(arv_get_device_vendor(i));
    d.model = text(arv_get_device_model(i));
    d.serial = text(arv_get_device_serial_nbr(i));
    d.protocol = text(arv_get_device_protocol(i));
    d.address = text(arv_get_device_address(i));
    const bool gige = d.protocol == "GigEVision";
    if (gige) d.mac = text(arv_get_device_physical_id(i));
    if (!d.address.empty()) {
      if (const HostInterface* h = interface_for(interfaces, d.address)) {
        d.interface = h->name;
        d.interface_address = h->address;
        d.interface_mtu = h->mtu;
        d.link_speed_mbps = h->speed_mbps;
      }
    }
    d.known = known_camera_defaults(d.vendor, d.model, gige);
    if (gige && !d.address.empty() && d.interface.empty()) {
      std::string have;
      for (const auto& h : interfaces)
        have += (have.empty() ? "" : ", ") + h.name + " " + h.address;
      d.why = "no interface of this PC is on the camera's subnet (" + d.address +
              "; interfaces: " + have +
              "): give the camera an address there (arv-tool-0.8 ... control "
              "GevPersistentIPAddress) or the interface one on the camera's subnet";
    }
    if (open) {
      GError* err = nullptr;
      ArvCamera* cam = arv_camera_new(d.device_id.c_str(), &err);
      if (cam == nullptr) {
        const std::string msg = err ? err->message : "unknown error";
        g_clear_error(&err);
        d.why =
            "cannot be opened: " + msg +
            (d.why.empty() ? " (another program may control it: close arv-viewer or the service)"
                           : "; " + d.why);
      } else {
        d.reachable = true;
        d.why.clear();
        d.user_id = text(arv_camera_get_string(cam, "DeviceUserID", &err));
        g_clear_error(&err);
        arv_camera_get_sensor_size(cam, &d.sensor_width, &d.sensor_height, &err);
        g_clear_error(&err);
        if (arv_camera_is_gv_device(cam)) {
          d.packet_size = static_cast<int>(arv_camera_gv_get_packet_size(cam, &err));
          g_clear_error(&err);
        }
        g_object_unref(cam);
      }
    }
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace spancal::acquire
