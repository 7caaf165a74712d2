#include "acquire/frame_set.hpp"

#include <algorithm>
#include <limits>

namespace spancal::acquire {

std::int64_t FrameSet::receive_spread_ns() const {
  std::int64_t lo = std::numeric_limits<std::int64_t>::max();
  std::int64_t hi = std::numeric_limits<std::int64_t>::min();
  for (const auto& f : frames) {
    if (!f.valid()) continue;
    lo = std::min(lo, f.info().host_time_ns);
    hi = std::max(hi, f.info().host_time_ns);
  }
  return hi >= lo ? hi - lo : 0;
}

FrameSetAssembler::FrameSetAssembler(int n_cameras, FrameSetConfig config, bool free_running)
    : n_(n_cameras), cfg_(config), free_running_(free_running) {}

void FrameSetAssembler::add_trigger(std::uint64_t sequence, std::int64_t time_ns,
                                    std::int64_t skew_ns) {
  Pending p;
  p.set.sequence = sequence;
  p.set.trigger_time_ns = time_ns;
  p.set.trigger_skew_ns = skew_ns;
  p.set.frames.resize(std::size_t(n_));
  p.reasons.resize(std::size_t(n_));
  pending_.push_back(std::move(p));
}

void FrameSetAssembler::add_frame(Frame frame) {
  const int c = frame.info().camera;
  if (c < 0 || c >= n_) {
    ++unmatched_;
    return;  // released by the destructor
  }
  const std::int64_t h = frame.info().host_time_ns;
  // The frame belongs to the latest trigger issued before it was received (a frame cannot
  // precede its trigger; it must arrive within window_ns, i.e. before the next trigger).
  std::size_t k = pending_.size();
  while (k > 0 && pending_[k - 1].set.trigger_time_ns - cfg_.early_ns > h) --k;
  if (k > 0) {
    auto& p = pending_[k - 1];
    auto& slot = p.set.frames[std::size_t(c)];
    const bool open = !slot.valid() && p.reasons[std::size_t(c)].empty();
    if (open && h <= p.set.trigger_time_ns + cfg_.window_ns) {
      slot = std::move(frame);
      ++p.filled;
      // Cameras deliver in order: this frame proves that c's frames for earlier pending
      // triggers will never come, so those sets need not wait for their timeout (and hold
      // every other camera's buffers meanwhile).
      for (std::size_t j = 0; j + 1 < k; ++j) {
        auto& q = pending_[j];
        if (!q.set.frames[std::size_t(c)].valid() && q.reasons[std::size_t(c)].empty()) {
          q.reasons[std::size_t(c)] =
              "no frame for this trigger (the camera's next frame "
              "belongs to trigger " +
              std::to_string(p.set.sequence) + ")";
          ++q.filled;
        }
      }
      return;
    }
  }
  if (free_running_) {
    add_trigger(next_auto_sequence_++, h);
    pending_.back().set.frames[std::size_t(c)] = std::move(frame);
    pending_.back().filled = 1;
    return;
  }
  ++unmatched_;
}

void FrameSetAssembler::mark_camera_unavailable(int camera, const std::string& reason) {
  if (camera < 0 || camera >= n_) return;
  for (auto& p : pending_) {
    if (!p.set.frames[std::size_t(camera)].valid() && p.reasons[std::size_t(camera)].empty()) {
      p.reasons[std::size_t(camera)] = reason;
      ++p.filled;
    }
  }
}

void FrameSetAssembler::mark_not_triggered(std::uint64_t sequence, int camera,
                                           const std::string& reason) {
  if (camera < 0 || camera >= n_) return;
  for (auto& p : pending_) {
    if (p.set.sequence != sequence) continue;
    if (!p.set.frames[std::size_t(camera)].valid() && p.reasons[std::size_t(camera)].empty()) {
      p.reasons[std::size_t(camera)] = reason;
      ++p.filled;
    }
  }
}

FrameSet FrameSetAssembler::close(Pending& p, std::int64_t now_ns) {
  FrameSet s = std::move(p.set);
  s.completed_time_ns = now_ns;
  for (int c = 0; c < n_; ++c) {
    const auto& f = s.frames[std::size_t(c)];
    if (f.ok()) continue;
    std::string why;
    if (f.valid()) {
      why = "frame " + std::to_string(f.info().frame_id) +
            " failed: " + std::string(to_string(f.info().status));
    } else if (!p.reasons[std::size_t(c)].empty()) {
      why = p.reasons[std::size_t(c)];
    } else {
      why = "no frame within " + std::to_string(cfg_.timeout_ns / 1'000'000) + " ms of the trigger";
    }
    s.missing.push_back({c, std::move(why)});
  }
  s.complete = s.missing.empty();
  return s;
}

std::vector<FrameSet> FrameSetAssembler::collect(std::int64_t now_ns) {
  std::vector<FrameSet> out;
  while (!pending_.empty()) {
    auto& p = pending_.front();
    const bool all_in = p.filled == n_;
    const bool expired = now_ns - p.set.trigger_time_ns >= cfg_.timeout_ns;
    // Free-running sets close when the window has passed (no more frames can join).
    const bool window_over = free_running_ && now_ns - p.set.trigger_time_ns > cfg_.window_ns;
    if (!all_in && !expired && !window_over) break;
    out.push_back(close(p, now_ns));
    pending_.pop_front();
  }
  return out;
}

std::int64_t FrameSetAssembler::next_deadline_ns() const {
  if (pending_.empty()) return std::numeric_limits<std::int64_t>::max();
  const auto& p = pending_.front();
  return p.set.trigger_time_ns + (free_running_ ? cfg_.window_ns + 1 : cfg_.timeout_ns);
}

}  // namespace spancal::acquire
