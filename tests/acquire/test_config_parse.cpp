// Configuration words: selectors, trigger modes, pixel formats, GPIO bias.
#include <gtest/gtest.h>

#include "acquire/camera.hpp"
#include "acquire/errors.hpp"
#include "acquire/gpio_backend.hpp"

namespace spancal::acquire {
namespace {

TEST(ConfigParse, CameraSelectors) {
  using K = CameraSelector::Kind;
  EXPECT_EQ(CameraSelector::parse("serial:ABC123").kind, K::Serial);
  EXPECT_EQ(CameraSelector::parse("serial:ABC123").value, "ABC123");
  EXPECT_EQ(CameraSelector::parse("name:left-rod").kind, K::UserName);
  EXPECT_EQ(CameraSelector::parse("ip:192.168.10.21").kind, K::Address);
  EXPECT_EQ(CameraSelector::parse("id:Basler-1234").value, "Basler-1234");
  const auto bare = CameraSelector::parse("Aravis-Fake-GV01");
  EXPECT_EQ(bare.kind, K::DeviceId);
  EXPECT_EQ(bare.value, "Aravis-Fake-GV01");
  EXPECT_EQ(CameraSelector::parse("ip:10.0.0.1").describe(), "ip:10.0.0.1");
  EXPECT_THROW(CameraSelector::parse("serial:"), ConfigError);
}

TEST(ConfigParse, TriggerModesPixelFormatsBias) {
  EXPECT_EQ(trigger_mode_from_string("software"), TriggerMode::Software);
  EXPECT_EQ(trigger_mode_from_string("hardware"), TriggerMode::Hardware);
  EXPECT_EQ(trigger_mode_from_string("action"), TriggerMode::Action);
  EXPECT_EQ(trigger_mode_from_string("free-running"), TriggerMode::FreeRunning);
  EXPECT_THROW(trigger_mode_from_string("sometimes"), ConfigError);
  EXPECT_EQ(pixel_format_from_string("Mono12"), PixelFormat::Mono12);
  EXPECT_EQ(bytes_per_pixel(PixelFormat::Mono10), 2u);
  EXPECT_EQ(bytes_per_pixel(PixelFormat::Mono8), 1u);
  EXPECT_THROW(pixel_format_from_string("Mono12Packed"), ConfigError);
  EXPECT_EQ(bias_from_string("pull-up"), Bias::PullUp);
  EXPECT_THROW(bias_from_string("up"), ConfigError);
}

TEST(ConfigParse, PoolMustExceedQueue) {
  CameraConfig c;
  c.buffer_count = 4;
  c.queue_depth = 4;
  EXPECT_THROW(Camera(0, c, [] { return static_cast<ArvCamera*>(nullptr); }), ConfigError);
}

}  // namespace
}  // namespace spancal::acquire
