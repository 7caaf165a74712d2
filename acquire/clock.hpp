#pragma once
// Host clocks used by acquire/. Frame host timestamps from Aravis (system timestamp) are
// wall-clock nanoseconds (g_get_real_time), so trigger times use CLOCK_REALTIME too; GPIO event
// timestamps from the kernel are CLOCK_MONOTONIC.
#include <cstdint>
#include <ctime>

namespace spancal::acquire {

inline std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

inline std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace spancal::acquire
