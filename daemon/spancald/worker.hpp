#pragma once
// Jobs run in order on one thread. A JobQueue is the queue alone, for a thread that runs it
// itself (the service thread runs its own between watchdog pings); a Worker is a JobQueue
// with a thread of its own (acquisition, detection, solving).
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace spancal::daemon {

class JobQueue {
 public:
  explicit JobQueue(std::string name);
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  void post(std::function<void()> job);
  // Runs the next job, waiting up to `max_wait` for one; false when none came or the queue
  // is closed and empty. A job that throws is logged with the queue's name; the queue goes on.
  bool runOne(std::chrono::microseconds max_wait);
  // Wakes every waiter; runOne() then runs what is left and returns false once it is empty.
  void close();
  bool closed() const;
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool closed_ = false;
};

class Worker {
 public:
  explicit Worker(std::string name);
  // Runs what was posted before, then joins the thread.
  ~Worker();
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  void post(std::function<void()> job) { queue_.post(std::move(job)); }

 private:
  JobQueue queue_;
  std::thread thread_;
};

}  // namespace spancal::daemon
