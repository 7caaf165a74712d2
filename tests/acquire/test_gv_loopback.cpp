// Real GVCP/GVSP: Aravis GV fake cameras in this process, each on its own loopback address
// inside a network namespace the test creates, driven through CameraRig.
#include <arv.h>
#include <gtest/gtest.h>

#include <sstream>
#include <thread>

#include "acquire/clock.hpp"
#include "acquire/fake_camera.hpp"
#include "acquire/rig.hpp"
#include "tests/acquire/netns.hpp"

namespace spancal::acquire {
namespace {

using namespace std::chrono_literals;
// 320x240 (77 kB) stays below the default socket buffer: see Camera on first-frame bursts.
constexpr int kW = 320, kH = 240;

struct GvFill {
  int camera;
  std::atomic<std::uint64_t> fills{0};
};

void gv_fill(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat) {
  auto* f = static_cast<GvFill*>(data);
  size_t size = 0;
  auto* p = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const std::uint64_t n = f->fills++;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) p[y * kW + x] = fake::pattern_pixel(f->camera, x, y);
  }
  std::memcpy(p, &n, sizeof n);
}

ArvGvFakeCamera* start_gv_fake(int i, GvFill* fill) {
  const std::string ip = "127.0.0." + std::to_string(2 + i);
  ArvGvFakeCamera* gv = arv_gv_fake_camera_new(ip.c_str(), ("GV" + std::to_string(i)).c_str());
  if (gv == nullptr || !arv_gv_fake_camera_is_running(gv)) return nullptr;
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(gv);
  arv_fake_camera_set_fill_pattern(fake, &gv_fill, fill);
  arv_fake_camera_set_trigger_frequency(fake, 1000.0);
  return gv;
}

RigConfig gv_rig_config(int n) {
  RigConfig cfg;
  for (int i = 0; i < n; ++i) {
    CameraConfig cc;
    cc.label = "gv" + std::to_string(i);
    cc.selector = CameraSelector::parse("ip:127.0.0." + std::to_string(2 + i));
    cc.roi = Roi{0, 0, kW, kH};
    cc.packet_socket = false;  // loopback: the packet socket sees nothing
    cc.packet_size = 1400;
    cfg.cameras.push_back(cc);
  }
  cfg.sets.window_ns = 250'000'000;
  cfg.sets.timeout_ns = 1'000'000'000;
  return cfg;
}

std::string check_pattern(const Frame& f, int camera) {
  if (!f.ok()) return "frame not ok";
  if (f.bytes().size() != std::size_t(kW * kH)) return "size " + std::to_string(f.bytes().size());
  const auto* p = reinterpret_cast<const std::uint8_t*>(f.bytes().data());
  for (int y = 0; y < kH; ++y) {
    for (int x = (y == 0 ? 8 : 0); x < kW; ++x) {
      if (p[y * kW + x] != fake::pattern_pixel(camera, x, y)) {
        return "pixel (" + std::to_string(x) + "," + std::to_string(y) + ") differs";
      }
    }
  }
  return "";
}

TEST(GvLoopback, ThreeCamerasOnOwnAddressesGiveCompleteMatchedSets) {
  auto r = testing::run_in_netns(3, [] {
    std::ostringstream fail;
    GvFill fills[3] = {{0}, {1}, {2}};
    ArvGvFakeCamera* gv[3];
    for (int i = 0; i < 3; ++i) {
      gv[i] = start_gv_fake(i, &fills[i]);
      if (gv[i] == nullptr) return std::string("GV fake ") + std::to_string(i) + " did not start";
    }
    {
      CameraRig rig(gv_rig_config(3));
      rig.start();
      for (int c = 0; c < 3; ++c) {
        const auto& a = rig.camera(c).accepted();
        if (a.serial != "GV" + std::to_string(c))
          fail << "camera " << c << " serial " << a.serial << "; ";
        if (a.packet_size != 1400) fail << "packet size read back " << a.packet_size << "; ";
      }
      for (int k = 0; k < 10; ++k) {
        const auto rep = rig.trigger();
        auto s = rig.next_set(3s);
        if (!s) {
          fail << "no set for trigger " << k << "; ";
          break;
        }
        if (s->sequence != rep.sequence) fail << "sequence mismatch; ";
        if (!s->complete) {
          fail << "set " << k << " incomplete: " << s->missing[0].reason << "; ";
          continue;
        }
        for (int c = 0; c < 3; ++c) {
          const auto e = check_pattern(s->frames[std::size_t(c)], c);
          if (!e.empty()) fail << "set " << k << " camera " << c << ": " << e << "; ";
        }
      }
      const auto st = rig.stats();
      if (st.sets_complete != 10) fail << "complete sets " << st.sets_complete << "; ";
      for (int c = 0; c < 3; ++c) {
        if (st.cameras[std::size_t(c)].completed < 10)
          fail << "camera " << c << " completed " << st.cameras[std::size_t(c)].completed << "; ";
        if (st.cameras[std::size_t(c)].missing_packets != 0) fail << "missing packets; ";
      }
      rig.stop();
    }
    for (auto* g : gv) g_object_unref(g);
    return fail.str();
  });
  if (r.skipped) SPANCAL_CANNOT_RUN(r.text);
  EXPECT_EQ(r.text, "");
}

TEST(GvLoopback, CameraThatDisappearsGivesIncompleteSetsThenReconnects) {
  auto r = testing::run_in_netns(2, [] {
    std::ostringstream fail;
    GvFill fills[2] = {{0}, {1}};
    ArvGvFakeCamera* gv[2] = {start_gv_fake(0, &fills[0]), start_gv_fake(1, &fills[1])};
    if (!gv[0] || !gv[1]) return std::string("GV fakes did not start");
    RigConfig cfg = gv_rig_config(2);
    // 2 s, not less: the fakes serve their frames from this process's threads, and at load
    // ~11 (a full build beside the suite) camera 0 once missed a 500 ms deadline, failing the
    // "only camera 1 missing" check below for a reason that is not the one under test.
    cfg.sets.timeout_ns = 2'000'000'000;
    cfg.reconnect.missed_sets_before_lost = 2;
    cfg.reconnect.initial_backoff = 200ms;
    cfg.reconnect.max_backoff = 800ms;
    CameraRig rig(cfg);
    rig.start();
    rig.trigger();
    auto s0 = rig.next_set(3s);
    if (!s0 || !s0->complete) fail << "first set not complete; ";
    s0.reset();             // frames hold their device: let go before it dies
    g_object_unref(gv[1]);  // camera 1 goes away
    gv[1] = nullptr;
    int incomplete = 0;
    bool back = false, revived = false;
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < 35s) {
      if (!revived && incomplete >= 3) {
        gv[1] = start_gv_fake(1, &fills[1]);  // ... and comes back
        revived = true;
      }
      rig.trigger();
      auto s = rig.next_set(5s);
      if (!s) continue;
      if (s->complete) {
        if (revived) {
          back = true;
          break;
        }
        continue;
      }
      ++incomplete;
      if (s->missing.size() != 1 || s->missing[0].camera != 1) fail << "wrong camera missing; ";
      std::this_thread::sleep_for(100ms);
    }
    if (incomplete < 3) fail << "only " << incomplete << " incomplete sets; ";
    if (!back) fail << "camera 1 did not come back; ";
    const auto st = rig.stats();
    if (st.cameras[1].reconnects != 1) fail << st.cameras[1].reconnects << " reconnects; ";
    rig.stop();
    for (auto* g : gv) {
      if (g) g_object_unref(g);
    }
    return fail.str();
  });
  if (r.skipped) SPANCAL_CANNOT_RUN(r.text);
  EXPECT_EQ(r.text, "");
}

}  // namespace
}  // namespace spancal::acquire
