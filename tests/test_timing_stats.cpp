// loop/timing_stats.hpp: the allocation-free duration histogram the servo loop keeps for every
// cycle. Its promises: p50 / p99 within 1 % of the sample they stand for, max and mean exact,
// non-finite samples ignored, the bounds of its range handled.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "vservo/loop/timing_stats.hpp"

using namespace vservo;

TEST(DurationHistogram, EmptyGivesNanEverywhere) {
  DurationHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_TRUE(std::isnan(h.max()));
  EXPECT_TRUE(std::isnan(h.mean()));
  EXPECT_TRUE(std::isnan(h.percentile(50)));
  const DurationSummary s = DurationSummary::of(h);
  EXPECT_EQ(s.count, 0u);
  EXPECT_TRUE(std::isnan(s.p99_s));
}

TEST(DurationHistogram, PercentilesWithinOnePercentOfTheNearestRankSampleMaxAndMeanExact) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> d(std::log(2e-4), 1.0);  // around 200 us, a wide spread
  std::vector<double> xs(20000);
  DurationHistogram h;
  double sum = 0.0;
  for (double& x : xs) {
    x = d(rng);
    h.add(x);
    sum += x;
  }
  std::vector<double> sorted = xs;
  std::sort(sorted.begin(), sorted.end());
  for (double p : {1.0, 10.0, 50.0, 90.0, 99.0, 99.9}) {
    const std::size_t rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(xs.size())));
    const double truth = sorted[rank - 1];
    EXPECT_NEAR(h.percentile(p), truth, 0.01 * truth) << "p" << p;
  }
  EXPECT_EQ(h.max(), sorted.back());
  EXPECT_DOUBLE_EQ(h.mean(), sum / static_cast<double>(xs.size()));
  // The top rank's bin centre, never above the maximum (capped) and within the bin's 1 %.
  EXPECT_LE(h.percentile(100), sorted.back());
  EXPECT_NEAR(h.percentile(100), sorted.back(), 0.01 * sorted.back());
  const DurationSummary s = DurationSummary::of(h);
  EXPECT_EQ(s.count, xs.size());
  EXPECT_EQ(s.p50_s, h.percentile(50));
  EXPECT_EQ(s.max_s, h.max());
}

TEST(DurationHistogram, NonFiniteSamplesAreIgnoredAndTheRangeEndsAreClamped) {
  DurationHistogram h;
  h.add(kNaN);
  h.add(kInf);
  EXPECT_EQ(h.count(), 0u);
  h.add(1e-12);  // below kMin: the first bin
  EXPECT_EQ(h.percentile(50), DurationHistogram::kMin);
  h.add(5000.0);  // above 1000 s: the last bin, the maximum still exact
  EXPECT_EQ(h.count(), 2u);
  EXPECT_EQ(h.max(), 5000.0);
  EXPECT_LE(h.percentile(100), 5000.0);
  EXPECT_GT(h.percentile(100), 900.0);
  h.clear();
  EXPECT_EQ(h.count(), 0u);
  EXPECT_TRUE(std::isnan(h.max()));
}
