#pragma once
// Frame sets: one trigger -> one frame from every camera of the rig.
//
// Matching. Each trigger opens a pending set at its host issue time t. A frame from camera c
// with host receive time h belongs to the latest trigger with t - early_ns <= h (a frame
// cannot precede its trigger), and joins that set if it has no frame from c yet and
// h <= t + window_ns. This needs frames to arrive before the next trigger is issued (receive
// latency < trigger interval), which holds for any sustainable set rate; pinning frames on
// the oldest open slot instead shifts a camera by one trigger for good after a single lost
// frame. A frame that fits no set is counted as unmatched and released.
// Emission. Sets leave in trigger order: the oldest pending set leaves once every camera has
// delivered (complete if every frame is Ok), or when timeout_ns has passed since its trigger
// (incomplete; each missing camera listed with the reason). Because a camera delivers in
// order, its frame for a later trigger closes its empty slots in earlier sets at once, so one
// lost frame does not hold every other camera's buffers until the timeout. An incomplete set
// is never reported complete.
// Free-running (no triggers): a frame that fits no pending set opens one at its own receive
// time, so sets gather frames received within window_ns of each other.
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "acquire/frame.hpp"

namespace spancal::acquire {

struct MissingFrame {
  int camera = -1;
  std::string reason;
};

struct FrameSet {
  std::uint64_t sequence = 0;
  std::int64_t trigger_time_ns = 0;    // host wall clock at trigger issue
  std::int64_t trigger_skew_ns = 0;    // spread of per-camera trigger issue (software trigger)
  std::int64_t completed_time_ns = 0;  // host time the set was closed
  bool complete = false;
  std::vector<Frame> frames;          // indexed by camera; an empty Frame where none arrived
  std::vector<MissingFrame> missing;  // cameras without a usable frame, with the reason
  // Spread of host receive times across the set's frames (max - min).
  std::int64_t receive_spread_ns() const;
};

struct FrameSetConfig {
  std::int64_t window_ns = 50'000'000;    // frame must arrive within this after its trigger
  std::int64_t early_ns = 2'000'000;      // tolerance for host clock reading order
  std::int64_t timeout_ns = 200'000'000;  // pending set closes incomplete after this
};

class FrameSetAssembler {
 public:
  FrameSetAssembler(int n_cameras, FrameSetConfig config, bool free_running = false);

  void add_trigger(std::uint64_t sequence, std::int64_t time_ns, std::int64_t skew_ns = 0);
  // Takes the frame (matched, or released as unmatched).
  void add_frame(Frame frame);
  // Frames can no longer come from this camera for pending sets: mark its empty slots.
  void mark_camera_unavailable(int camera, const std::string& reason);
  // This camera was not triggered for this sequence (lost, or its trigger failed).
  void mark_not_triggered(std::uint64_t sequence, int camera, const std::string& reason);
  // Sets ready at host time now, in trigger order.
  std::vector<FrameSet> collect(std::int64_t now_ns);
  // Earliest deadline among pending sets (INT64_MAX when none): when to call collect() next.
  std::int64_t next_deadline_ns() const;

  // Drops every pending set (their frames go back to their streams).
  void clear() { pending_.clear(); }
  std::uint64_t unmatched_frames() const { return unmatched_; }
  std::size_t pending() const { return pending_.size(); }

 private:
  struct Pending {
    FrameSet set;
    std::vector<std::string> reasons;  // per camera, set when a slot can no longer fill
    int filled = 0;
  };
  FrameSet close(Pending& p, std::int64_t now_ns);

  int n_;
  FrameSetConfig cfg_;
  bool free_running_;
  std::uint64_t next_auto_sequence_ = 0;
  std::uint64_t unmatched_ = 0;
  std::deque<Pending> pending_;
};

}  // namespace spancal::acquire
