#pragma once
// Software debounce on event timestamps (libgpiod 1.6 has none). A level change is accepted
// once the raw line has held the new level for `debounce_ns` since its last edge; the accepted
// change carries the time of the first edge of that burst (when the contact really moved) and
// of the last (when it settled). Bursts that return to the old level are swallowed.
//
// Decisions use the edges' own (kernel) timestamps, never the time they were read: edges read
// in one batch are still separate bursts when one came at least `debounce_ns` after the one
// before it (a 50 ms release read together with the next press is a release and a press).
// Such a burst is settled when the later edge arrives and its change queued for poll().
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>

namespace spancal::acquire {

struct DebouncedEdge {
  bool level = false;
  std::int64_t time_ns = 0;     // first raw edge of the burst
  std::int64_t settled_ns = 0;  // last raw edge of the burst
};

class Debouncer {
 public:
  Debouncer(bool initial_level, std::int64_t debounce_ns)
      : stable_(initial_level), raw_(initial_level), debounce_ns_(debounce_ns) {}

  void on_edge(bool level, std::int64_t t_ns) {
    if (in_burst_ && t_ns - last_edge_ >= debounce_ns_) settle();
    if (!in_burst_) {
      in_burst_ = true;
      burst_start_ = t_ns;
    }
    raw_ = level;
    last_edge_ = t_ns;
  }

  // The accepted change due at time now, if any: first those settled by later edges, in
  // order, one per call; then the open burst once it has been quiet for debounce_ns.
  std::optional<DebouncedEdge> poll(std::int64_t now_ns) {
    if (pending_.empty() && in_burst_ && now_ns - last_edge_ >= debounce_ns_) settle();
    if (pending_.empty()) return std::nullopt;
    const DebouncedEdge e = pending_.front();
    pending_.pop_front();
    return e;
  }

  // When poll() should next be called (INT64_MAX: nothing pending). A change already settled
  // by a later edge is due at once (its settling time has passed).
  std::int64_t deadline() const {
    if (!pending_.empty()) return pending_.front().settled_ns + debounce_ns_;
    return in_burst_ ? last_edge_ + debounce_ns_ : std::numeric_limits<std::int64_t>::max();
  }
  bool level() const { return stable_; }

 private:
  // Close the open burst: a change if the line ended elsewhere than it started, else a glitch.
  void settle() {
    in_burst_ = false;
    if (raw_ == stable_) return;  // a glitch: back where it was
    stable_ = raw_;
    pending_.push_back(DebouncedEdge{stable_, burst_start_, last_edge_});
  }

  bool stable_;
  bool raw_;
  bool in_burst_ = false;
  std::int64_t burst_start_ = 0;
  std::int64_t last_edge_ = 0;
  std::int64_t debounce_ns_;
  std::deque<DebouncedEdge> pending_;  // settled changes not yet returned by poll()
};

}  // namespace spancal::acquire
