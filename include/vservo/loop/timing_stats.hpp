// vservo/loop/timing_stats.hpp - allocation-free percentiles of durations (seconds).
//
// A histogram of logarithmically spaced bins, 1 % wide, from 10 ns to 1000 s: p50 / p99 come out
// within 1 % of the sample they stand for (the bin's geometric centre is reported), the maximum
// and the mean exactly. Adding a sample is a few arithmetic operations and never allocates, so the
// servo loop records every cycle of a run of any length.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "vservo/core/units.hpp"

namespace vservo {

class DurationHistogram {
 public:
  static constexpr double kMin = 1e-8;   ///< s, smaller samples fall in the first bin
  static constexpr double kRatio = 1.01;  ///< bin width
  static constexpr int kBins = 2780;      ///< covers kMin .. 1000 s

  void add(double seconds) {
    if (!std::isfinite(seconds)) return;
    ++count_;
    sum_ += seconds;
    if (seconds > max_) max_ = seconds;
    int b = 0;
    if (seconds > kMin) b = static_cast<int>(std::log(seconds / kMin) * kInvLogRatio) + 1;
    if (b >= kBins) b = kBins - 1;
    ++bins_[static_cast<std::size_t>(b)];
  }
  std::uint64_t count() const { return count_; }
  double max() const { return count_ ? max_ : kNaN; }
  double mean() const { return count_ ? sum_ / static_cast<double>(count_) : kNaN; }
  /// Nearest-rank percentile p in [0, 100] (NaN when empty).
  double percentile(double p) const {
    if (count_ == 0) return kNaN;
    const double rank = std::ceil(p / 100.0 * static_cast<double>(count_));
    const std::uint64_t target = rank < 1.0 ? 1 : static_cast<std::uint64_t>(rank);
    std::uint64_t seen = 0;
    for (int b = 0; b < kBins; ++b) {
      seen += bins_[static_cast<std::size_t>(b)];
      if (seen >= target) {
        if (b == 0) return kMin;
        const double centre = kMin * std::pow(kRatio, b - 0.5);
        return centre < max_ ? centre : max_;
      }
    }
    return max_;
  }
  void clear() { *this = DurationHistogram(); }

 private:
  static inline const double kInvLogRatio = 1.0 / std::log(kRatio);
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
  double max_ = 0.0;
};

/// p50, p99 and max of one duration, in seconds.
struct DurationSummary {
  std::uint64_t count = 0;
  double p50_s = kNaN;
  double p99_s = kNaN;
  double max_s = kNaN;
  double mean_s = kNaN;
  static DurationSummary of(const DurationHistogram& h) {
    return {h.count(), h.percentile(50.0), h.percentile(99.0), h.max(), h.mean()};
  }
};

}  // namespace vservo
