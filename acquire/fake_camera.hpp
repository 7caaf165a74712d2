#pragma once
// In-process Aravis fake cameras for tests, the benchmark and the demo: each opener builds a fresh
// arv_fake_device (so a "reconnect" gets a new device), installs a fill callback and sets the
// fake's trigger poll to 1000 Hz (the 25 Hz default makes every frame ~40 ms late).
#include <arv.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "acquire/camera.hpp"
#include "acquire/errors.hpp"

namespace spancal::acquire::fake {

// Deterministic content: pixel (x, y) of camera c = (x + 3 y + 17 c) mod 256; the first 8
// bytes carry the fill counter so a test can tell frames apart.
inline std::uint8_t pattern_pixel(int camera, int x, int y) {
  return std::uint8_t((x + 3 * y + 17 * camera) & 0xff);
}

struct FakeCameraControl {
  int camera = 0;
  int width = 0, height = 0;
  std::atomic<std::uint64_t> fills{0};
  std::atomic<int> fail_opens{0};  // the next N opens throw (camera "still gone")
  std::atomic<int> opens{0};
  std::atomic<bool> dead{false};                 // produce nothing until reopened
  std::atomic<std::uint64_t> line_edges{0};      // edges on the emulated trigger wire (Line0)
  std::uint64_t edges_used = 0;                  // stream thread only
  std::atomic<std::int64_t> max_poll_gap_us{0};  // longest wait between two trigger polls
  std::mutex mutex;
  ArvFakeCamera* fake = nullptr;  // of the latest device (owned by it)
  // Optional custom fill (e.g. a rendered view); default is the pattern above.
  std::function<void(std::uint8_t* data, int width, int height, std::uint64_t n)> fill;

  // The camera stops producing frames, as one that lost power would; reopening revives it.
  void kill() { dead = true; }
};

// Aravis 0.8.26's in-process fake stream produces a frame at every poll whatever the trigger
// mode and acquisition state (only the GV fake honours software triggers). The fill callback
// therefore blocks until the frame is due: acquisition running and, in trigger mode, a
// software trigger (acknowledged the way the GV fake does) or an edge on the emulated line.
// While acquisition is stopped it gives up after 20 ms so the stream thread can be joined;
// such frames reach no consumer (the camera has stopped listening).
inline bool wait_until_due(FakeCameraControl* ctl, ArvFakeCamera* fake) {
  int idle_ms = 0;
  std::int64_t last = g_get_monotonic_time();
  for (;;) {
    const std::int64_t now = g_get_monotonic_time();
    if (now - last > ctl->max_poll_gap_us) ctl->max_poll_gap_us = now - last;
    last = now;
    const bool running = arv_fake_camera_get_acquisition_status(fake) != 0;
    if (!running) {
      if (++idle_ms > 20) return false;
      g_usleep(1000);
      continue;
    }
    idle_ms = 0;
    if (!ctl->dead) {
      if (arv_fake_camera_is_in_free_running_mode(fake)) return true;
      if (arv_fake_camera_is_in_software_trigger_mode(fake)) {
        if (arv_fake_camera_check_and_acknowledge_software_trigger(fake)) return true;
      } else if (ctl->line_edges.load() > ctl->edges_used) {
        ctl->edges_used = ctl->line_edges.load();
        return true;
      }
    }
    g_usleep(1000);
  }
}

struct FillContext {  // one per fake device, freed with it
  FakeCameraControl* ctl;
  ArvFakeCamera* fake;
};

inline void fill_callback(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat format) {
  auto* fc = static_cast<FillContext*>(data);
  auto* ctl = fc->ctl;
  if (!wait_until_due(ctl, fc->fake)) return;
  // The fake stamped the buffer before the wait; stamp the moment the frame became due.
  const guint64 now_ns = guint64(g_get_real_time()) * 1000u;
  arv_buffer_set_timestamp(buffer, now_ns);
  arv_buffer_set_system_timestamp(buffer, now_ns);
  size_t size = 0;
  auto* p = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const int w = ctl->width, h = ctl->height;
  const std::uint64_t n = ctl->fills++;
  if (format != ARV_PIXEL_FORMAT_MONO_8) return;  // 16-bit tests only check geometry
  if (ctl->fill) {
    ctl->fill(p, w, h, n);
    return;
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) p[y * w + x] = pattern_pixel(ctl->camera, x, y);
  }
  std::memcpy(p, &n, sizeof n);
}

// An opener for camera `ctl->camera` with the given serial. ctl must outlive the camera.
inline CameraOpener fake_opener(std::string serial, FakeCameraControl* ctl) {
  return [serial = std::move(serial), ctl]() -> ArvCamera* {
    ctl->opens++;
    if (ctl->fail_opens > 0) {
      ctl->fail_opens--;
      throw DeviceError("fake camera " + serial + " is not answering (test)");
    }
    GError* err = nullptr;
    ArvDevice* dev = arv_fake_device_new(serial.c_str(), &err);
    if (err != nullptr) {
      std::string m = err->message;
      g_clear_error(&err);
      throw DeviceError("fake device " + serial + ": " + m);
    }
    ArvFakeCamera* fake = arv_fake_device_get_fake_camera(ARV_FAKE_DEVICE(dev));
    arv_fake_camera_set_trigger_frequency(fake, 1000.0);
    {
      std::lock_guard lock(ctl->mutex);
      ctl->fake = fake;
      ctl->edges_used = ctl->line_edges.load();
    }
    ctl->dead = false;
    auto* fc = new FillContext{ctl, fake};
    g_object_set_data_full(G_OBJECT(dev), "spancal-fill", fc,
                           [](gpointer p) { delete static_cast<FillContext*>(p); });
    arv_fake_camera_set_fill_pattern(fake, &fill_callback, fc);
    ArvCamera* cam = arv_camera_new_with_device(dev, &err);
    g_object_unref(dev);
    if (err != nullptr) {
      std::string m = err->message;
      g_clear_error(&err);
      throw DeviceError("fake camera " + serial + ": " + m);
    }
    return cam;
  };
}

}  // namespace spancal::acquire::fake
