// Action-command triggering end to end: fake cameras given ActionDeviceKey/GroupKey/GroupMask
// and TriggerSource Action1 by a custom GenICam XML (the stock fake has none), a UDP listener
// standing in for the cameras' GVCP port that decodes each ACTION_CMD and fires every camera
// whose keys match (as GigE Vision 2.0 says a camera must), and CameraRig in action mode.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <thread>

#include "acquire/action_command.hpp"
#include "acquire/fake_camera.hpp"
#include "acquire/rig.hpp"

namespace spancal::acquire {
namespace {

using namespace std::chrono_literals;
constexpr std::uint32_t kDeviceKeyReg = 0x400, kGroupKeyReg = 0x404, kGroupMaskReg = 0x408;

std::string int_reg(const char* name, std::uint32_t address) {
  char b[512];
  std::snprintf(
      b, sizeof b,
      "\t<IntReg Name=\"%s\" NameSpace=\"Standard\">\n\t\t<Address>0x%x</Address>\n"
      "\t\t<Length>4</Length>\n\t\t<AccessMode>RW</AccessMode>\n\t\t<pPort>Device</pPort>\n"
      "\t\t<Sign>Unsigned</Sign>\n\t\t<Endianess>BigEndian</Endianess>\n\t</IntReg>\n",
      name, address);
  return b;
}

// The stock fake XML plus Action features on spare registers.
std::string action_xml() {
  ArvFakeCamera* f = arv_fake_camera_new("XML");
  size_t n = 0;
  const char* text = arv_fake_camera_get_genicam_xml(f, &n);  // sets n: call it first
  std::string xml(text, n);
  g_object_unref(f);
  const std::string src = "<pValue>TriggerSourceRegister</pValue>";
  const auto at = xml.find(src);
  if (at == std::string::npos) {
    std::fprintf(stderr, "fake XML (%zu bytes) starts: %.200s\n", xml.size(), xml.c_str());
    return "";
  }
  xml.insert(at,
             "\t\t<EnumEntry Name=\"Action1\" NameSpace=\"Standard\">\n\t\t\t<Value>2</Value>\n"
             "\t\t</EnumEntry>\n");
  const auto end = xml.rfind("</RegisterDescription>");
  xml.insert(end, int_reg("ActionDeviceKey", kDeviceKeyReg) +
                      int_reg("ActionGroupKey", kGroupKeyReg) +
                      int_reg("ActionGroupMask", kGroupMaskReg));
  return xml;
}

TEST(ActionRig, ActionCommandsTriggerEveryCameraWithMatchingKeys) {
  const std::string xml = action_xml();
  ASSERT_FALSE(xml.empty()) << "the fake's XML changed shape: no TriggerSourceRegister";
  char path[] = "/tmp/spancal-action-XXXXXX.xml";
  const int xfd = mkstemps(path, 4);
  ASSERT_GE(xfd, 0);
  ASSERT_EQ(write(xfd, xml.data(), xml.size()), ssize_t(xml.size()));
  close(xfd);
  arv_set_fake_camera_genicam_filename(path);

  // The "cameras' GVCP port".
  const int sock = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  getsockname(sock, reinterpret_cast<sockaddr*>(&addr), &len);

  constexpr int kCams = 3;
  std::vector<std::unique_ptr<fake::FakeCameraControl>> ctl;
  RigConfig cfg;
  std::vector<CameraOpener> openers;
  for (int i = 0; i < kCams; ++i) {
    ctl.push_back(std::make_unique<fake::FakeCameraControl>());
    ctl.back()->camera = i;
    ctl.back()->width = 160;
    ctl.back()->height = 120;
    CameraConfig cc;
    cc.label = "act" + std::to_string(i);
    cc.roi = Roi{0, 0, 160, 120};
    cfg.cameras.push_back(cc);
    openers.push_back(fake::fake_opener("ACT" + std::to_string(i), ctl.back().get()));
  }
  cfg.trigger.mode = TriggerMode::Action;
  cfg.trigger.action_device_key = 0x5a17ca1;
  cfg.trigger.action_group_key = 3;
  cfg.trigger.action_group_mask = 0x4;
  cfg.action_destinations = {"127.0.0.1"};
  cfg.action_port = ntohs(addr.sin_port);
  cfg.sets.window_ns = 250'000'000;
  cfg.sets.timeout_ns = 1'000'000'000;

  std::atomic<bool> stop{false};
  std::atomic<int> datagrams{0}, fired{0};
  std::thread port([&] {
    while (!stop) {
      pollfd p{sock, POLLIN, 0};
      if (poll(&p, 1, 20) <= 0) continue;
      std::uint8_t b[64];
      const ssize_t n = recv(sock, b, sizeof b, 0);
      if (n != 20 || b[0] != kGvcpKey || b[2] != 0x01 || b[3] != 0x00) continue;
      datagrams++;
      auto be32 = [&](int at) {
        return std::uint32_t(b[at]) << 24 | std::uint32_t(b[at + 1]) << 16 |
               std::uint32_t(b[at + 2]) << 8 | std::uint32_t(b[at + 3]);
      };
      for (auto& c : ctl) {
        std::lock_guard lock(c->mutex);
        guint32 dk = 0, gk = 0, gm = 0;
        arv_fake_camera_read_register(c->fake, kDeviceKeyReg, &dk);
        arv_fake_camera_read_register(c->fake, kGroupKeyReg, &gk);
        arv_fake_camera_read_register(c->fake, kGroupMaskReg, &gm);
        if (be32(8) == dk && be32(12) == gk && (be32(16) & gm) != 0) {
          c->line_edges++;
          fired++;
        }
      }
    }
  });

  {
    CameraRig rig(cfg, openers);
    rig.start();
    for (int c = 0; c < kCams; ++c) {
      EXPECT_EQ(rig.camera(c).accepted().trigger, "Action1");
      std::lock_guard lock(ctl[std::size_t(c)]->mutex);
      guint32 dk = 0;
      arv_fake_camera_read_register(ctl[std::size_t(c)]->fake, kDeviceKeyReg, &dk);
      EXPECT_EQ(dk, 0x5a17ca1u) << "ActionDeviceKey written to camera " << c;
    }
    for (int k = 0; k < 5; ++k) {
      rig.trigger();
      auto s = rig.next_set(2s);
      ASSERT_TRUE(s);
      EXPECT_TRUE(s->complete) << (s->missing.empty() ? "" : s->missing[0].reason);
    }
  }
  stop = true;
  port.join();
  close(sock);
  arv_set_fake_camera_genicam_filename(nullptr);
  unlink(path);
  EXPECT_EQ(datagrams.load(), 5);
  EXPECT_EQ(fired.load(), 5 * kCams);
}

}  // namespace
}  // namespace spancal::acquire
