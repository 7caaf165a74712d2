#pragma once
// The GPIO seam: what GpioController needs from hardware. Two implementations share one poll
// loop: LibgpiodBackend (gpio_libgpiod.hpp, real chips) and PipeGpioBackend
// (gpio_pipe_backend.hpp, driven through a pipe by tests and the demo).
// Levels are logical (active-low already applied); times are CLOCK_MONOTONIC ns, the clock of
// the kernel's GPIO event timestamps.
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace spancal::acquire {

enum class Bias { AsIs, Disable, PullUp, PullDown };
Bias bias_from_string(const std::string& s);  // "as-is", "disable", "pull-up", "pull-down"

struct GpioInputConfig {
  std::string role;  // "foot_switch", "confirm", "seated_<group>", ...
  std::string chip;  // "gpiochip0", "/dev/gpiochip1", or a chip label
  std::string line;  // line name, or its offset in decimal
  bool active_low = false;
  Bias bias = Bias::AsIs;
  std::chrono::microseconds debounce{10'000};
};

struct GpioOutputConfig {
  std::string role;  // "trigger", "lamp_ready", "lamp_busy", "lamp_good", "lamp_bad", "buzzer"
  std::string chip;
  std::string line;
  bool active_low = false;
  bool initial = false;  // logical level at start
};

struct GpioConfig {
  std::vector<GpioInputConfig> inputs;
  std::vector<GpioOutputConfig> outputs;
  std::chrono::microseconds trigger_pulse_width{1000};
};

struct RawEdge {
  int input = -1;  // index into GpioConfig::inputs
  bool level = false;
  std::int64_t time_ns = 0;
};

class GpioBackend {
 public:
  virtual ~GpioBackend() = default;
  // Readable when raw edges are pending.
  virtual int fd() const = 0;
  // Appends pending edges without blocking.
  virtual void read_edges(std::vector<RawEdge>& out) = 0;
  virtual bool read_input(int input) = 0;
  virtual void write_output(int output, bool level) = 0;
};

}  // namespace spancal::acquire
