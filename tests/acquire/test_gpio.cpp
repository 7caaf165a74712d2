// GPIO: debounce on event timestamps, the poll loop over the pipe backend, outputs, and the
// hardware-trigger path (a GPIO trigger pulse wired to fake cameras' Line0).
#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <thread>

#include "acquire/clock.hpp"
#include "acquire/errors.hpp"
#include "acquire/fake_camera.hpp"
#include "acquire/gpio_controller.hpp"
#include "acquire/gpio_libgpiod.hpp"
#include "acquire/gpio_pipe_backend.hpp"
#include "acquire/rig.hpp"

namespace spancal::acquire {
namespace {

using namespace std::chrono_literals;
constexpr std::int64_t us = 1000, ms = 1'000'000;

TEST(Debouncer, BouncyPressIsOneEventTimedAtItsFirstEdge) {
  Debouncer d(false, 5 * ms);
  d.on_edge(true, 100 * us);
  d.on_edge(false, 600 * us);
  d.on_edge(true, 1100 * us);
  d.on_edge(false, 1800 * us);
  d.on_edge(true, 2000 * us);
  EXPECT_EQ(d.deadline(), 7 * ms);
  EXPECT_FALSE(d.poll(7 * ms - 1));
  auto e = d.poll(7 * ms);
  ASSERT_TRUE(e);
  EXPECT_TRUE(e->level);
  EXPECT_EQ(e->time_ns, 100 * us);
  EXPECT_EQ(e->settled_ns, 2000 * us);
  EXPECT_FALSE(d.poll(100 * ms)) << "one event per change";
  d.on_edge(false, 200 * ms);
  auto r = d.poll(205 * ms);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->level);
  EXPECT_EQ(r->time_ns, 200 * ms);
}

TEST(Debouncer, GlitchShorterThanWindowIsSwallowed) {
  Debouncer d(false, 5 * ms);
  d.on_edge(true, 0);
  d.on_edge(false, 1 * ms);
  EXPECT_FALSE(d.poll(50 * ms));
  EXPECT_FALSE(d.level());
  EXPECT_EQ(d.deadline(), std::numeric_limits<std::int64_t>::max());
}

// Edges read in one batch: a release that lasted 50 ms, then the next (bouncy) press. The
// press came a whole window after the release, so the release is settled by it: two events,
// each timed by its own edges, not one burst from the first edge to the last.
TEST(Debouncer, ReleaseReadInOneBatchWithTheNextPressIsNotABounce) {
  Debouncer d(true, 5 * ms);
  d.on_edge(false, 100 * ms);
  d.on_edge(true, 100 * ms + 300 * us);  // bounce of the release
  d.on_edge(false, 100 * ms + 600 * us);
  d.on_edge(true, 150 * ms + 600 * us);  // the next press, 50 ms later
  d.on_edge(false, 150 * ms + 900 * us);
  d.on_edge(true, 151 * ms);
  EXPECT_LE(d.deadline(), 151 * ms) << "the release is due at once";
  auto r = d.poll(151 * ms);  // read time: right after the batch
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->level);
  EXPECT_EQ(r->time_ns, 100 * ms);
  EXPECT_EQ(r->settled_ns, 100 * ms + 600 * us);
  EXPECT_EQ(d.deadline(), 156 * ms) << "the press still waits for its own window";
  EXPECT_FALSE(d.poll(156 * ms - 1));
  auto p = d.poll(156 * ms);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p->level);
  EXPECT_EQ(p->time_ns, 150 * ms + 600 * us);
  EXPECT_EQ(p->settled_ns, 151 * ms);
  EXPECT_FALSE(d.poll(1000 * ms));
  EXPECT_TRUE(d.level());
  // Edges closer than the window in the same batch still merge (a glitch stays a glitch).
  d.on_edge(false, 2000 * ms);
  d.on_edge(true, 2000 * ms + 4 * ms);
  EXPECT_FALSE(d.poll(3000 * ms));
  EXPECT_TRUE(d.level());
}

GpioConfig panel_config() {
  GpioConfig c;
  c.inputs = {{"foot_switch", "gpiochip0", "FOOT", true, Bias::PullUp, 5ms},
              {"seated_A", "gpiochip0", "7", false, Bias::AsIs, 2ms},
              {"confirm", "gpiochip0", "BTN", true, Bias::PullUp, 5ms}};
  c.outputs = {{"trigger", "gpiochip0", "TRIG", false, false},
               {"lamp_ready", "gpiochip0", "L1", false, false},
               {"lamp_busy", "gpiochip0", "L2", false, false},
               {"lamp_good", "gpiochip0", "L3", false, false},
               {"lamp_bad", "gpiochip0", "L4", false, false},
               {"buzzer", "gpiochip0", "BZ", false, false}};
  c.trigger_pulse_width = 500us;
  return c;
}

bool wait_readable(int fd, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  return poll(&p, 1, timeout_ms) == 1;
}

struct Panel {
  PipeGpioBackend* pipe;
  std::unique_ptr<GpioController> gpio;
  Panel() {
    auto b = std::make_unique<PipeGpioBackend>(panel_config());
    pipe = b.get();
    gpio = std::make_unique<GpioController>(panel_config(), std::move(b));
  }
};

TEST(GpioController, DebouncedEventsArriveThroughPollableFdWithKernelTimes) {
  Panel p;
  EXPECT_FALSE(wait_readable(p.gpio->event_fd(), 0));
  const std::int64_t t0 = monotonic_ns();
  p.pipe->inject("foot_switch", true, t0);
  p.pipe->inject("foot_switch", false, t0 + 300 * us);
  p.pipe->inject("foot_switch", true, t0 + 700 * us);
  ASSERT_TRUE(wait_readable(p.gpio->event_fd(), 1000));
  auto e = p.gpio->next_event();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->role, "foot_switch");
  EXPECT_TRUE(e->active);
  EXPECT_EQ(e->time_ns, t0) << "the first edge's timestamp, not the time of delivery";
  EXPECT_EQ(e->settled_ns, t0 + 700 * us);
  EXPECT_GE(monotonic_ns(), t0 + 700 * us + 5 * ms) << "not delivered before the window";
  EXPECT_FALSE(p.gpio->next_event());
  EXPECT_FALSE(wait_readable(p.gpio->event_fd(), 0)) << "fd quiet once drained";
  EXPECT_TRUE(p.gpio->input_active("foot_switch"));
  EXPECT_FALSE(p.gpio->input_active("seated_A"));
}

TEST(GpioController, GlitchGivesNoEventAndInputsAreIndependent) {
  Panel p;
  const std::int64_t t0 = monotonic_ns();
  p.pipe->inject("confirm", true, t0);
  p.pipe->inject("confirm", false, t0 + 1 * ms);  // shorter than the 5 ms window
  p.pipe->inject("seated_A", true, t0 + 100 * us);
  ASSERT_TRUE(wait_readable(p.gpio->event_fd(), 1000));
  auto e = p.gpio->next_event();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->role, "seated_A");
  EXPECT_EQ(e->time_ns, t0 + 100 * us);
  std::this_thread::sleep_for(30ms);
  EXPECT_FALSE(p.gpio->next_event()) << "the confirm glitch must not become a press";
  EXPECT_FALSE(p.gpio->input_active("confirm"));
}

// The same through the poll loop: edges with kernel times already in the past, read in one
// batch, are three changes, not one.
TEST(GpioController, EdgesReadTogetherAreSeparateChangesByTheirTimestamps) {
  Panel p;
  const std::int64_t t0 = monotonic_ns() - 300 * ms;
  // One write (atomic, under PIPE_BUF), so the poll thread reads the three edges together.
  const std::string batch = "foot_switch 1 " + std::to_string(t0) + "\nfoot_switch 0 " +
                            std::to_string(t0 + 100 * ms) + "\nfoot_switch 1 " +
                            std::to_string(t0 + 150 * ms) + "\n";
  ASSERT_EQ(write(p.pipe->write_fd(), batch.data(), batch.size()), ssize_t(batch.size()));
  std::vector<InputEvent> got;
  for (int i = 0; i < 3 && wait_readable(p.gpio->event_fd(), 1000);)
    while (auto e = p.gpio->next_event()) got.push_back(*e), ++i;
  ASSERT_EQ(got.size(), 3u);
  EXPECT_TRUE(got[0].active);
  EXPECT_EQ(got[0].time_ns, t0);
  EXPECT_FALSE(got[1].active);
  EXPECT_EQ(got[1].time_ns, t0 + 100 * ms);
  EXPECT_TRUE(got[2].active);
  EXPECT_EQ(got[2].time_ns, t0 + 150 * ms);
  EXPECT_TRUE(p.gpio->input_active("foot_switch"));
}

TEST(GpioController, UnknownInputLineIsRejectedAndCounted) {
  Panel p;
  p.pipe->inject("no_such_input", true);
  p.pipe->inject("seated_A", true);
  ASSERT_TRUE(wait_readable(p.gpio->event_fd(), 1000));
  EXPECT_EQ(p.gpio->next_event()->role, "seated_A");
  EXPECT_EQ(p.pipe->rejected_lines(), 1u);
}

TEST(GpioController, TriggerPulseHasConfiguredWidth) {
  Panel p;
  const std::int64_t rise = p.gpio->trigger_pulse();
  const auto h = p.pipe->output_history();
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].output, 0);
  EXPECT_TRUE(h[0].level);
  EXPECT_FALSE(h[1].level);
  EXPECT_LE(h[0].time_ns, rise);
  const std::int64_t width = h[1].time_ns - h[0].time_ns;
  EXPECT_GE(width, 500 * us);
  EXPECT_LT(width, 50 * ms);
  EXPECT_THROW(p.gpio->pulse("no_such_output", 1ms), ConfigError);
}

TEST(GpioController, LampsAreExclusiveAndBuzzerTurnsItselfOff) {
  Panel p;
  p.gpio->show(Lamp::Good);
  auto h = p.pipe->output_history();
  ASSERT_EQ(h.size(), 4u);
  for (const auto& c : h) EXPECT_EQ(c.level, c.output == 3) << "output " << c.output;
  p.gpio->beep(20ms);
  std::this_thread::sleep_for(150ms);
  h = p.pipe->output_history();
  ASSERT_EQ(h.size(), 6u);
  EXPECT_EQ(h[4].output, 5);
  EXPECT_TRUE(h[4].level);
  EXPECT_EQ(h[5].output, 5);
  EXPECT_FALSE(h[5].level);
  EXPECT_GE(h[5].time_ns - h[4].time_ns, 20 * ms);
}

TEST(LibgpiodBackend, MissingChipIsADeviceErrorNamingIt) {
  GpioConfig c;
  c.inputs = {{"foot_switch", "gpiochip-that-does-not-exist", "3", true, Bias::PullUp, 5ms}};
  try {
    LibgpiodBackend b(c);
    FAIL() << "no such chip here";
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("gpiochip-that-does-not-exist"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("foot_switch"), std::string::npos);
  }
}

// Hardware triggering end to end: the rig's trigger is a GPIO pulse; the pipe backend's output
// observer plays the shared trigger wire into the fake cameras' Line0 (which Aravis's
// in-process fake cannot do itself).
TEST(HardwareTrigger, GpioPulseTriggersEveryCamera) {
  Panel p;
  std::vector<std::unique_ptr<fake::FakeCameraControl>> ctl;
  RigConfig cfg;
  std::vector<CameraOpener> openers;
  for (int i = 0; i < 2; ++i) {
    ctl.push_back(std::make_unique<fake::FakeCameraControl>());
    ctl.back()->camera = i;
    ctl.back()->width = 160;
    ctl.back()->height = 120;
    CameraConfig cc;
    cc.label = "hw" + std::to_string(i);
    cc.roi = Roi{0, 0, 160, 120};
    cfg.cameras.push_back(cc);
    openers.push_back(fake::fake_opener("HW" + std::to_string(i), ctl.back().get()));
  }
  p.pipe->set_output_observer([&](int output, bool level, std::int64_t) {
    if (output == 0 && level) {
      for (auto& c : ctl) c->line_edges++;
    }
  });
  cfg.trigger.mode = TriggerMode::Hardware;
  cfg.trigger.line = "Line0";
  cfg.sets.window_ns = 250 * ms;
  cfg.sets.timeout_ns = 1000 * ms;
  cfg.hardware_pulse = [&] { p.gpio->trigger_pulse(); };
  CameraRig rig(cfg, openers);
  rig.start();
  EXPECT_EQ(rig.camera(0).accepted().trigger.rfind("Line0", 0), 0u)
      << rig.camera(0).accepted().trigger;
  for (int k = 0; k < 5; ++k) {
    rig.trigger();
    auto s = rig.next_set(2s);
    ASSERT_TRUE(s);
    EXPECT_TRUE(s->complete);
  }
  EXPECT_EQ(p.pipe->output_history().size(), 10u);  // five pulses, rise and fall
}

TEST(HardwareTrigger, RigWithoutTriggerOutputIsRefused) {
  RigConfig cfg;
  cfg.cameras.resize(1);
  cfg.trigger.mode = TriggerMode::Hardware;
  EXPECT_THROW(CameraRig rig(cfg), ConfigError);
}

}  // namespace
}  // namespace spancal::acquire
