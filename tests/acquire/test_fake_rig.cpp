// Several in-process Aravis fake cameras triggered together through CameraRig.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <thread>

#include "acquire/errors.hpp"
#include "acquire/fake_camera.hpp"
#include "acquire/rig.hpp"

namespace spancal::acquire {
namespace {

using namespace std::chrono_literals;
using fake::FakeCameraControl;

constexpr int kW = 320, kH = 240;

struct FakeRig {
  std::vector<std::unique_ptr<FakeCameraControl>> ctl;
  std::unique_ptr<CameraRig> rig;

  explicit FakeRig(int n, RigConfig cfg = {}) {
    std::vector<CameraOpener> openers;
    cfg.cameras.clear();
    for (int i = 0; i < n; ++i) {
      ctl.push_back(std::make_unique<FakeCameraControl>());
      ctl.back()->camera = i;
      ctl.back()->width = kW;
      ctl.back()->height = kH;
      CameraConfig cc;
      cc.label = "fake" + std::to_string(i);
      cc.selector = CameraSelector::parse("serial:FAKE" + std::to_string(i));
      cc.roi = Roi{0, 0, kW, kH};
      cc.exposure_us = 1000;
      cfg.cameras.push_back(cc);
      openers.push_back(fake::fake_opener("FAKE" + std::to_string(i), ctl.back().get()));
    }
    // Generous timing: these tests check matching and reporting, and CI runs them on two
    // loaded cores where a stream thread can be starved for tens of milliseconds.
    if (cfg.sets.timeout_ns == FrameSetConfig{}.timeout_ns) cfg.sets.timeout_ns = 1'000'000'000;
    if (cfg.sets.window_ns == FrameSetConfig{}.window_ns) cfg.sets.window_ns = 250'000'000;
    rig = std::make_unique<CameraRig>(cfg, openers);
  }
};

void expect_pattern(const Frame& f, int camera) {
  ASSERT_TRUE(f.ok());
  ASSERT_EQ(f.info().width, kW);
  ASSERT_EQ(f.info().height, kH);
  ASSERT_EQ(f.bytes().size(), std::size_t(kW * kH));
  const auto* p = reinterpret_cast<const std::uint8_t*>(f.bytes().data());
  int bad = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = (y == 0 ? 8 : 0); x < kW; ++x) {
      bad += p[y * kW + x] != fake::pattern_pixel(camera, x, y);
    }
  }
  EXPECT_EQ(bad, 0) << "camera " << camera;
}

TEST(FakeRig, SoftwareTriggeredSetsAreCompleteAndMatched) {
  FakeRig fr(3);
  fr.rig->start();
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(fr.rig->camera(c).accepted().roi.width, kW);
    EXPECT_EQ(fr.rig->camera(c).accepted().pixel_format, "Mono8");
    EXPECT_EQ(fr.rig->camera(c).accepted().trigger, "Software");
  }
  std::vector<std::uint64_t> last_counter(3, 0);
  for (int k = 0; k < 15; ++k) {
    const auto rep = fr.rig->trigger();
    EXPECT_TRUE(rep.skipped.empty());
    auto set = fr.rig->next_set(2s);
    ASSERT_TRUE(set.has_value()) << "trigger " << k;
    EXPECT_EQ(set->sequence, rep.sequence);
    ASSERT_TRUE(set->complete) << (set->missing.empty() ? "" : set->missing[0].reason);
    for (int c = 0; c < 3; ++c) {
      const Frame& f = set->frames[std::size_t(c)];
      expect_pattern(f, c);
      EXPECT_GE(f.info().host_time_ns, rep.time_ns - 2'000'000);
      EXPECT_LE(f.info().host_time_ns, rep.time_ns + 250'000'000);
      std::uint64_t n = 0;
      std::memcpy(&n, f.bytes().data(), sizeof n);
      if (k > 0) {
        EXPECT_EQ(n, last_counter[std::size_t(c)] + 1) << "one fill per trigger";
      }
      last_counter[std::size_t(c)] = n;
    }
  }
  const auto st = fr.rig->stats();
  EXPECT_EQ(st.sets_complete, 15u);
  EXPECT_EQ(st.sets_incomplete, 0u);
  EXPECT_EQ(st.triggers, 15u);
  EXPECT_GT(st.max_skew_ns, 0);
  for (const auto& cs : st.cameras) {
    EXPECT_EQ(cs.completed, 15u);
    EXPECT_EQ(cs.failed, 0u);
    EXPECT_EQ(cs.queue_drops, 0u);
  }
}

TEST(FakeRig, TriggerWithNoFrameGivesIncompleteSetNamingTheCamera) {
  RigConfig cfg;
  cfg.sets.timeout_ns = 400'000'000;
  cfg.reconnect.missed_sets_before_lost = 100;  // keep it "present" for this test
  FakeRig fr(2, cfg);
  fr.rig->start();
  fr.rig->trigger();
  auto ok = fr.rig->next_set(2s);
  ASSERT_TRUE(ok && ok->complete);
  fr.ctl[1]->kill();
  std::this_thread::sleep_for(20ms);
  fr.rig->trigger();
  auto bad = fr.rig->next_set(2s);
  ASSERT_TRUE(bad.has_value());
  EXPECT_FALSE(bad->complete);
  ASSERT_EQ(bad->missing.size(), 1u);
  EXPECT_EQ(bad->missing[0].camera, 1);
  EXPECT_NE(bad->missing[0].reason.find("no frame"), std::string::npos) << bad->missing[0].reason;
  EXPECT_TRUE(bad->frames[0].ok());
  EXPECT_FALSE(bad->frames[1].valid());
}

TEST(FakeRig, LostCameraIsReportedThenReconnected) {
  RigConfig cfg;
  cfg.sets.timeout_ns = 300'000'000;
  cfg.reconnect.missed_sets_before_lost = 2;
  cfg.reconnect.initial_backoff = 50ms;
  FakeRig fr(3, cfg);
  fr.rig->start();
  fr.ctl[2]->kill();
  fr.ctl[2]->fail_opens = 2;  // stays away for two reconnect attempts
  int incomplete = 0, lost_reported = 0;
  bool recovered = false;
  for (int k = 0; k < 60 && !recovered; ++k) {
    fr.rig->trigger();
    auto s = fr.rig->next_set(2s);
    ASSERT_TRUE(s.has_value());
    if (s->complete) {
      if (incomplete > 0) recovered = true;
      continue;
    }
    ++incomplete;
    ASSERT_EQ(s->missing.size(), 1u);
    EXPECT_EQ(s->missing[0].camera, 2);
    lost_reported += s->missing[0].reason.find("lost") != std::string::npos;
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(recovered);
  EXPECT_GE(incomplete, 2);
  EXPECT_GE(lost_reported, 1);
  EXPECT_GE(fr.ctl[2]->opens.load(), 4);  // first open + 2 refused + 1 successful
  const auto st = fr.rig->stats();
  EXPECT_EQ(st.cameras[2].reconnects, 1);
  EXPECT_TRUE(st.available[2]);
}

TEST(FakeCamera, FullQueueDropsOldestAndCounts) {
  FakeCameraControl ctl;
  ctl.width = kW;
  ctl.height = kH;
  CameraConfig cc;
  cc.label = "q";
  cc.roi = Roi{0, 0, kW, kH};
  cc.queue_depth = 3;
  cc.buffer_count = 6;
  Camera cam(0, cc, fake::fake_opener("FAKEQ", &ctl));
  cam.open(TriggerConfig{});
  cam.start();
  // One trigger at a time, each waited for, so the fake's trigger poll never merges two.
  auto trigger_and_wait = [&] {
    const auto before = cam.stats().delivered;
    cam.software_trigger();
    for (int w = 0; w < 2000 && cam.stats().delivered == before; ++w) {
      std::this_thread::sleep_for(1ms);
    }
  };
  for (int k = 0; k < 10; ++k) trigger_and_wait();
  const auto st = cam.stats();
  EXPECT_EQ(st.delivered, 10u);
  EXPECT_EQ(st.queue_drops, 7u);
  std::vector<std::uint64_t> counters;
  while (auto f = cam.try_pop()) {
    std::uint64_t n = 0;
    std::memcpy(&n, f->bytes().data(), sizeof n);
    counters.push_back(n);
  }
  ASSERT_EQ(counters.size(), 3u);
  EXPECT_EQ(counters.back(), ctl.fills.load() - 1) << "the newest frames are kept";
  // Seven evictions from a pool of six buffers: only if every evicted buffer went back to the
  // stream can the camera still deliver.
  for (int k = 0; k < 3; ++k) trigger_and_wait();
  EXPECT_EQ(cam.stats().delivered, 13u);
  EXPECT_EQ(cam.stats().queue_drops, 7u);
}

TEST(FakeCamera, SixteenBitFormatAndRefusedFormat) {
  FakeCameraControl ctl;
  ctl.width = 64;
  ctl.height = 48;
  CameraConfig cc;
  cc.label = "m16";
  cc.roi = Roi{0, 0, 64, 48};
  cc.pixel_format = PixelFormat::Mono16;
  Camera cam(0, cc, fake::fake_opener("FAKE16", &ctl));
  cam.open(TriggerConfig{});
  EXPECT_EQ(cam.accepted().pixel_format, "Mono16");
  cam.start();
  cam.software_trigger();
  auto f = cam.pop(1s);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->bytes().size(), 64u * 48u * 2u);
  EXPECT_EQ(f->stride_bytes(), 128u);

  cc.pixel_format = PixelFormat::Mono12;
  Camera cam12(0, cc, fake::fake_opener("FAKE12", &ctl));
  try {
    cam12.open(TriggerConfig{});
    FAIL() << "the fake camera has no Mono12";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("Mono12"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("offers"), std::string::npos) << e.what();
  }
}

TEST(FakeCamera, ActionModeRefusedWhereCameraHasNoActionKeys) {
  FakeCameraControl ctl;
  ctl.width = 64;
  ctl.height = 48;
  CameraConfig cc;
  cc.label = "act";
  Camera cam(0, cc, fake::fake_opener("FAKEA", &ctl));
  TriggerConfig t;
  t.mode = TriggerMode::Action;
  try {
    cam.open(t);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ActionDeviceKey"), std::string::npos) << e.what();
  }
}

TEST(FakeRig, FreeRunningSetsGroupFramesByTime) {
  RigConfig cfg;
  cfg.trigger.mode = TriggerMode::FreeRunning;
  cfg.trigger.free_run_fps = 20;
  cfg.sets.window_ns = 25'000'000;
  FakeRig fr(2, cfg);
  fr.rig->start();
  EXPECT_THROW(fr.rig->trigger(), ConfigError);
  int sets = 0;
  for (int k = 0; k < 10; ++k) {
    auto s = fr.rig->next_set(1s);
    ASSERT_TRUE(s.has_value());
    ++sets;
    EXPECT_LE(s->receive_spread_ns(), cfg.sets.window_ns);
  }
  EXPECT_EQ(sets, 10);
}

}  // namespace
}  // namespace spancal::acquire
