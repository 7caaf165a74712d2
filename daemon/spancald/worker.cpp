#include "daemon/spancald/worker.hpp"

#include <spdlog/spdlog.h>

namespace spancal::daemon {

JobQueue::JobQueue(std::string name) : name_(std::move(name)) {}

void JobQueue::post(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  cv_.notify_one();
}

bool JobQueue::runOne(std::chrono::microseconds max_wait) {
  std::function<void()> job;
  {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, max_wait, [&] { return closed_ || !jobs_.empty(); });
    if (jobs_.empty()) return false;
    job = std::move(jobs_.front());
    jobs_.pop_front();
  }
  // No job may end the thread that runs the queue: what throws is logged, the loop goes on.
  try {
    job();
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", name_, e.what());
  } catch (...) {
    spdlog::error("{}: unknown exception", name_);
  }
  return true;
}

void JobQueue::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  cv_.notify_all();
}

bool JobQueue::closed() const {
  std::lock_guard lock(mutex_);
  return closed_;
}

Worker::Worker(std::string name) : queue_(std::move(name)) {
  thread_ = std::thread([this] {
    for (;;)
      if (!queue_.runOne(std::chrono::hours(1)) && queue_.closed()) return;
  });
}

Worker::~Worker() {
  queue_.close();
  thread_.join();
}

}  // namespace spancal::daemon
