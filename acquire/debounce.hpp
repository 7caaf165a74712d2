#pragma once
// Software debounce on event timestamps (libgpiod 1.6 has none). A level change is accepted
// once the raw line has held the new level for `debounce_ns` since its last edge; the accepted
// change carries the time of the first edge of that burst (when the contact really moved) and
// of the last (when it settled). Bursts that return to the old level are swallowed.
#include <cstdint>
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
    if (!in_burst_) {
      in_burst_ = true;
      burst_start_ = t_ns;
    }
    raw_ = level;
    last_edge_ = t_ns;
  }

  // The accepted change due at time now, if any.
  std::optional<DebouncedEdge> poll(std::int64_t now_ns) {
    if (!in_burst_ || now_ns - last_edge_ < debounce_ns_) return std::nullopt;
    in_burst_ = false;
    if (raw_ == stable_) return std::nullopt;  // a glitch: back where it was
    stable_ = raw_;
    return DebouncedEdge{stable_, burst_start_, last_edge_};
  }

  // When poll() should next be called (INT64_MAX: nothing pending).
  std::int64_t deadline() const {
    return in_burst_ ? last_edge_ + debounce_ns_ : std::numeric_limits<std::int64_t>::max();
  }
  bool level() const { return stable_; }

 private:
  bool stable_;
  bool raw_;
  bool in_burst_ = false;
  std::int64_t burst_start_ = 0;
  std::int64_t last_edge_ = 0;
  std::int64_t debounce_ns_;
};

}  // namespace spancal::acquire
