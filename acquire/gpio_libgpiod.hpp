#pragma once
// GPIO through libgpiod 1.6 (kernel v1 character-device uAPI). Inputs are requested for both
// edges with active-low and bias from configuration, so edge types and values are logical;
// event timestamps are the kernel's CLOCK_MONOTONIC. All input event fds are gathered in one
// epoll fd so the controller's poll loop waits on a single descriptor.
// On the appliance /dev/gpiochip* is root-only: install a udev rule giving a group access.
#include <memory>
#include <string>
#include <vector>

#include "acquire/gpio_backend.hpp"

namespace spancal::acquire {

// What the GPIO chips offer (`spancal gpio list`): every line with its name and current user.
struct GpioLineInfo {
  unsigned offset = 0;
  std::string name, consumer;  // empty when unnamed / unused
  bool output = false, active_low = false, used = false;
};
struct GpioChipInfo {
  std::string name, label, path;
  std::vector<GpioLineInfo> lines;
};
// The chips under `dev_dir` (default /dev); throws DeviceError naming a chip that cannot be
// opened (permissions: the gpio group, 60-spancal-gpio.rules).
std::vector<GpioChipInfo> list_gpio_chips(const std::string& dev_dir = "/dev");

class LibgpiodBackend : public GpioBackend {
 public:
  // Opens and requests every configured line; throws ConfigError/DeviceError naming the line.
  explicit LibgpiodBackend(const GpioConfig& config);
  ~LibgpiodBackend() override;

  int fd() const override;
  void read_edges(std::vector<RawEdge>& out) override;
  bool read_input(int input) override;
  void write_output(int output, bool level) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace spancal::acquire
