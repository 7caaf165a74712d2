#pragma once
// GPIO through libgpiod 1.6 (kernel v1 character-device uAPI). Inputs are requested for both
// edges with active-low and bias from configuration, so edge types and values are logical;
// event timestamps are the kernel's CLOCK_MONOTONIC. All input event fds are gathered in one
// epoll fd so the controller's poll loop waits on a single descriptor.
// On the appliance /dev/gpiochip* is root-only: install a udev rule giving a group access.
#include <memory>

#include "acquire/gpio_backend.hpp"

namespace spancal::acquire {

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
