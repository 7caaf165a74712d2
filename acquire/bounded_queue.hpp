#pragma once
// A fixed-capacity FIFO (ring of pre-constructed slots, no allocation after construction).
// When full, push() evicts the oldest element and hands it back so the caller can count the
// drop and release it: the freshest data wins, as a live acquisition wants.
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <optional>
#include <vector>

namespace spancal::acquire {

template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity) : slots_(capacity ? capacity : 1) {}

  // Returns the evicted oldest element when the queue was full.
  std::optional<T> push(T value) {
    std::optional<T> evicted;
    {
      std::lock_guard lock(mutex_);
      if (size_ == slots_.size()) {
        evicted = std::move(slots_[head_]);
        head_ = (head_ + 1) % slots_.size();
        --size_;
        ++drops_;
      }
      slots_[(head_ + size_) % slots_.size()] = std::move(value);
      ++size_;
    }
    cv_.notify_one();
    return evicted;
  }

  std::optional<T> try_pop() {
    std::lock_guard lock(mutex_);
    return pop_locked();
  }

  std::optional<T> pop(std::chrono::nanoseconds timeout) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return size_ > 0; });
    return pop_locked();
  }

  std::size_t size() const {
    std::lock_guard lock(mutex_);
    return size_;
  }
  std::size_t capacity() const { return slots_.size(); }
  std::uint64_t drops() const {
    std::lock_guard lock(mutex_);
    return drops_;
  }

 private:
  std::optional<T> pop_locked() {
    if (size_ == 0) return std::nullopt;
    std::optional<T> v = std::move(slots_[head_]);
    slots_[head_] = T{};
    head_ = (head_ + 1) % slots_.size();
    --size_;
    return v;
  }

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<T> slots_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint64_t drops_ = 0;
};

}  // namespace spancal::acquire
