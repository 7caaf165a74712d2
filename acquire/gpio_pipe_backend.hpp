#pragma once
// A GPIO backend driven through a pipe, for tests and the demo where no chip exists.
// Input edges are text lines written to the pipe: "<role> <0|1> [monotonic_ns]" (logical
// level; time defaults to the moment the line is read). Outputs are recorded with their time
// and passed to an optional observer (e.g. a test wiring the trigger output to fake cameras).
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "acquire/gpio_backend.hpp"

namespace spancal::acquire {

class PipeGpioBackend : public GpioBackend {
 public:
  // Makes its own pipe; write_fd() is the end to write edges into.
  explicit PipeGpioBackend(const GpioConfig& config);
  // Reads edges from an existing descriptor (a FIFO, stdin); takes ownership.
  PipeGpioBackend(const GpioConfig& config, int read_fd);
  ~PipeGpioBackend() override;

  int fd() const override { return read_fd_; }
  void read_edges(std::vector<RawEdge>& out) override;
  bool read_input(int input) override;
  void write_output(int output, bool level) override;

  int write_fd() const { return write_fd_; }
  // Convenience for tests: writes one edge line.
  void inject(const std::string& role, bool level, std::int64_t time_ns = 0);

  struct OutputChange {
    int output;
    bool level;
    std::int64_t time_ns;
  };
  std::vector<OutputChange> output_history() const;
  using Observer = std::function<void(int output, bool level, std::int64_t time_ns)>;
  void set_output_observer(Observer fn);
  std::uint64_t rejected_lines() const { return rejected_; }

 private:
  std::vector<std::string> input_roles_;
  std::vector<bool> levels_;
  int read_fd_ = -1;
  int write_fd_ = -1;
  std::string partial_;
  mutable std::mutex mutex_;
  std::vector<OutputChange> history_;
  Observer observer_;
  std::uint64_t rejected_ = 0;
};

}  // namespace spancal::acquire
