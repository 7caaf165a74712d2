#pragma once
// Progress of a long step on stderr: "simulate line: rendering 8 placements x 3 cameras… 4 s"
// every `every` while the step runs, then "… done in 14.2 s". On a terminal the line is
// rewritten in place; into a file or pipe one line per tick. The steps it wraps (rendering,
// solving) report no fraction done, so it shows the elapsed time.
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

namespace spancal::cli {

class Progress {
 public:
  explicit Progress(std::string what, std::chrono::milliseconds every = std::chrono::seconds(2))
      : what_(std::move(what)), tty_(::isatty(STDERR_FILENO) == 1) {
    std::fprintf(stderr, "%s…%s", what_.c_str(), tty_ ? "" : "\n");
    std::fflush(stderr);
    thread_ = std::thread([this, every] {
      std::unique_lock lock(mutex_);
      while (!cv_.wait_for(lock, every, [this] { return done_; })) {
        std::fprintf(stderr, tty_ ? "\r%s… %.0f s" : "%s… %.0f s\n", what_.c_str(), elapsed());
        std::fflush(stderr);
      }
    });
  }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
    std::fprintf(stderr, tty_ ? "\r%s… done in %.1f s\n" : "%s… done in %.1f s\n", what_.c_str(),
                 elapsed());
  }

 private:
  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  std::string what_;
  bool tty_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

}  // namespace spancal::cli
