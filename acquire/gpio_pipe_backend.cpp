#include "acquire/gpio_pipe_backend.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>

#include "acquire/clock.hpp"
#include "acquire/errors.hpp"

namespace spancal::acquire {

PipeGpioBackend::PipeGpioBackend(const GpioConfig& config) : PipeGpioBackend(config, -1) {}

PipeGpioBackend::PipeGpioBackend(const GpioConfig& config, int read_fd) {
  for (const auto& in : config.inputs) input_roles_.push_back(in.role);
  levels_.assign(input_roles_.size(), false);
  if (read_fd < 0) {
    int p[2];
    if (pipe2(p, O_CLOEXEC | O_NONBLOCK) != 0) {
      throw DeviceError(std::string("GPIO test backend: pipe: ") + std::strerror(errno));
    }
    read_fd_ = p[0];
    write_fd_ = p[1];
  } else {
    read_fd_ = read_fd;
    fcntl(read_fd_, F_SETFL, fcntl(read_fd_, F_GETFL) | O_NONBLOCK);
  }
}

PipeGpioBackend::~PipeGpioBackend() {
  if (read_fd_ >= 0) close(read_fd_);
  if (write_fd_ >= 0) close(write_fd_);
}

void PipeGpioBackend::read_edges(std::vector<RawEdge>& out) {
  char buf[512];
  for (;;) {
    const ssize_t n = read(read_fd_, buf, sizeof buf);
    if (n <= 0) break;
    partial_.append(buf, std::size_t(n));
  }
  std::size_t nl;
  while ((nl = partial_.find('\n')) != std::string::npos) {
    std::istringstream line(partial_.substr(0, nl));
    partial_.erase(0, nl + 1);
    std::string role;
    int level = -1;
    std::int64_t t = 0;
    line >> role >> level;
    if (!(line >> t)) t = monotonic_ns();
    int idx = -1;
    for (std::size_t i = 0; i < input_roles_.size(); ++i) {
      if (input_roles_[i] == role) idx = int(i);
    }
    if (idx < 0 || (level != 0 && level != 1)) {
      ++rejected_;
      spdlog::error("GPIO test backend: ignoring line '{} {}': expected '<input role> <0|1> [ns]'",
                    role, level);
      continue;
    }
    levels_[std::size_t(idx)] = level == 1;
    out.push_back({idx, level == 1, t});
  }
}

bool PipeGpioBackend::read_input(int input) { return levels_.at(std::size_t(input)); }

void PipeGpioBackend::write_output(int output, bool level) {
  const std::int64_t t = monotonic_ns();
  Observer obs;
  {
    std::lock_guard lock(mutex_);
    history_.push_back({output, level, t});
    obs = observer_;
  }
  if (obs) obs(output, level, t);
}

void PipeGpioBackend::inject(const std::string& role, bool level, std::int64_t time_ns) {
  if (write_fd_ < 0) throw DeviceError("GPIO test backend: inject() needs the built-in pipe");
  std::string line = role + (level ? " 1" : " 0");
  if (time_ns != 0) {
    // Appended piece by piece: `" " + std::string&&` draws a false -Wrestrict from GCC 12 at
    // -O3 (GCC bug 105329), an error under -Werror.
    line += ' ';
    line += std::to_string(time_ns);
  }
  line += "\n";
  if (write(write_fd_, line.data(), line.size()) != ssize_t(line.size())) {
    std::string what = "GPIO test backend: write: ";
    what += std::strerror(errno);
    throw DeviceError(what);
  }
}

std::vector<PipeGpioBackend::OutputChange> PipeGpioBackend::output_history() const {
  std::lock_guard lock(mutex_);
  return history_;
}

void PipeGpioBackend::set_output_observer(Observer fn) {
  std::lock_guard lock(mutex_);
  observer_ = std::move(fn);
}

}  // namespace spancal::acquire
