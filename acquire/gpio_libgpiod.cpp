#include "acquire/gpio_libgpiod.hpp"

#include <sys/epoll.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <gpiod.hpp>

#include "acquire/errors.hpp"

namespace spancal::acquire {
namespace {

bool is_offset(const std::string& s) {
  return !s.empty() &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

gpiod::line find(const std::string& chip_name, const std::string& line_name,
                 const std::string& role) {
  gpiod::chip chip;
  try {
    chip.open(chip_name, gpiod::chip::OPEN_LOOKUP);
  } catch (const std::exception& e) {
    throw DeviceError("GPIO " + role + ": cannot open chip '" + chip_name + "': " + e.what() +
                      " (does it exist, and may this user open /dev/gpiochip*?)");
  }
  gpiod::line line = is_offset(line_name) ? chip.get_line(unsigned(std::stoul(line_name)))
                                          : chip.find_line(line_name);
  if (!line) {
    throw ConfigError("GPIO " + role + ": chip '" + chip_name + "' has no line '" + line_name +
                      "'");
  }
  return line;
}

}  // namespace

std::vector<GpioChipInfo> list_gpio_chips(const std::string& dev_dir) {
  std::vector<std::string> paths;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dev_dir, ec))
    if (e.path().filename().string().rfind("gpiochip", 0) == 0) paths.push_back(e.path());
  std::sort(paths.begin(), paths.end());
  std::vector<GpioChipInfo> out;
  for (const auto& p : paths) {
    gpiod::chip chip;
    try {
      chip.open(p, gpiod::chip::OPEN_BY_PATH);
    } catch (const std::exception& e) {
      throw DeviceError("GPIO: cannot open " + p + ": " + e.what() +
                        " (is this user in the gpio group? 60-spancal-gpio.rules)");
    }
    GpioChipInfo c{chip.name(), chip.label(), p, {}};
    for (unsigned i = 0; i < chip.num_lines(); ++i) {
      const gpiod::line l = chip.get_line(i);
      c.lines.push_back({i, l.name(), l.consumer(), l.direction() == gpiod::line::DIRECTION_OUTPUT,
                         l.active_state() == gpiod::line::ACTIVE_LOW, l.is_used()});
    }
    out.push_back(std::move(c));
  }
  return out;
}

struct LibgpiodBackend::Impl {
  std::vector<gpiod::line> inputs, outputs;
  int epoll = -1;
};

LibgpiodBackend::LibgpiodBackend(const GpioConfig& config) : impl_(std::make_unique<Impl>()) {
  impl_->epoll = epoll_create1(EPOLL_CLOEXEC);
  if (impl_->epoll < 0) throw DeviceError("GPIO: epoll_create1 failed");
  for (std::size_t i = 0; i < config.inputs.size(); ++i) {
    const auto& c = config.inputs[i];
    gpiod::line line = find(c.chip, c.line, c.role);
    std::bitset<32> flags;
    if (c.active_low) flags |= gpiod::line_request::FLAG_ACTIVE_LOW;
    if (c.bias == Bias::Disable) flags |= gpiod::line_request::FLAG_BIAS_DISABLE;
    if (c.bias == Bias::PullUp) flags |= gpiod::line_request::FLAG_BIAS_PULL_UP;
    if (c.bias == Bias::PullDown) flags |= gpiod::line_request::FLAG_BIAS_PULL_DOWN;
    try {
      line.request({"spancal", gpiod::line_request::EVENT_BOTH_EDGES, flags});
    } catch (const std::exception& e) {
      throw DeviceError("GPIO " + c.role + ": cannot request " + c.chip + ":" + c.line + ": " +
                        e.what() + " (in use by another program?)");
    }
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u32 = std::uint32_t(i);
    epoll_ctl(impl_->epoll, EPOLL_CTL_ADD, line.event_get_fd(), &ev);
    impl_->inputs.push_back(line);
  }
  for (const auto& c : config.outputs) {
    gpiod::line line = find(c.chip, c.line, c.role);
    std::bitset<32> flags;
    if (c.active_low) flags |= gpiod::line_request::FLAG_ACTIVE_LOW;
    try {
      line.request({"spancal", gpiod::line_request::DIRECTION_OUTPUT, flags}, c.initial ? 1 : 0);
    } catch (const std::exception& e) {
      throw DeviceError("GPIO " + c.role + ": cannot request " + c.chip + ":" + c.line +
                        " as output: " + e.what());
    }
    impl_->outputs.push_back(line);
  }
}

LibgpiodBackend::~LibgpiodBackend() {
  if (impl_ && impl_->epoll >= 0) close(impl_->epoll);
}

int LibgpiodBackend::fd() const { return impl_->epoll; }

void LibgpiodBackend::read_edges(std::vector<RawEdge>& out) {
  epoll_event evs[16];
  const int n = epoll_wait(impl_->epoll, evs, 16, 0);
  for (int k = 0; k < n; ++k) {
    const int i = int(evs[k].data.u32);
    for (const auto& e : impl_->inputs[std::size_t(i)].event_read_multiple()) {
      out.push_back({i, e.event_type == gpiod::line_event::RISING_EDGE, e.timestamp.count()});
    }
  }
}

bool LibgpiodBackend::read_input(int input) {
  return impl_->inputs.at(std::size_t(input)).get_value() != 0;
}

void LibgpiodBackend::write_output(int output, bool level) {
  impl_->outputs.at(std::size_t(output)).set_value(level ? 1 : 0);
}

}  // namespace spancal::acquire
