// vservo/core/clock.hpp - the wall clock the servo loop and live camera sources share: seconds on
// CLOCK_MONOTONIC (steady, unaffected by changes of the system time). A frame stamped with
// monotonicSeconds() at capture can be compared with the loop's clock in wall-clock mode.
#pragma once

#include <time.h>

#include <cstdint>

namespace vservo {

/// Nanoseconds on CLOCK_MONOTONIC.
inline std::int64_t monotonicNanoseconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

/// Seconds on CLOCK_MONOTONIC.
inline double monotonicSeconds() { return static_cast<double>(monotonicNanoseconds()) * 1e-9; }

/// Sleeps until the absolute CLOCK_MONOTONIC time t_ns (returns at once if it has passed).
inline void sleepUntilNanoseconds(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(t_ns % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

}  // namespace vservo
