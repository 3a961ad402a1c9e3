// The integer timeline of individual time steps (integrate/timeline.hpp): bins are
// MaxSizeTimestep / 2^k, a particle's step begins and ends on multiples of its bin's ticks,
// a larger bin is taken only where the tick is its boundary, no step passes a sync point.
// Exact integer arithmetic, so every check is exact.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "integrate/timeline.hpp"

namespace {

using gcturb::integrate::Timeline;
using Ticks = Timeline::Ticks;

TEST(Timeline, BinsArePowerOfTwoFractionsOfTheLargestStep) {
  const Timeline t(0.0, 10.0, 0.5);
  EXPECT_EQ(Timeline::bin_ticks(0), Ticks{1} << Timeline::kMaxBin);
  EXPECT_EQ(Timeline::bin_ticks(Timeline::kMaxBin), 1);
  EXPECT_DOUBLE_EQ(static_cast<double>(Timeline::bin_ticks(0)) * t.tick(), 0.5);
  EXPECT_EQ(t.end(), 20 * Timeline::bin_ticks(0));
  EXPECT_DOUBLE_EQ(t.time(t.end()), 10.0);
  // The largest step not above dt.
  EXPECT_EQ(t.bin_for(1.0), 0);
  EXPECT_EQ(t.bin_for(0.5), 0);
  EXPECT_EQ(t.bin_for(0.4999), 1);
  EXPECT_EQ(t.bin_for(0.25), 1);
  EXPECT_EQ(t.bin_for(0.2), 2);
  EXPECT_EQ(t.bin_for(0.5 / 1024), 10);
  EXPECT_EQ(t.bin_for(0.5 / 1024 * 0.99), 11);
  EXPECT_EQ(t.bin_for(0.0), Timeline::kMaxBin + 1);  // below the smallest step
}

TEST(Timeline, TicksOfATimeRoundUpExceptWithinRoundOff) {
  const Timeline t(1.0, 2.0, 0.1);
  const Ticks quarter = Timeline::bin_ticks(2);
  EXPECT_EQ(t.ticks_at_or_after(1.0 + 0.025), quarter);
  EXPECT_EQ(t.ticks_at_or_after(1.0 + 0.025 * (1 + 1e-14)), quarter);
  EXPECT_EQ(t.ticks_at_or_after(1.0 + 0.025 * (1 + 1e-6)), quarter + static_cast<Ticks>(std::ceil(
                                                                       0.025e-6 / t.tick())));
  EXPECT_EQ(t.ticks_at_or_after(2.0), t.end());
}

TEST(Timeline, SmallerBinsAtOnceLargerOnlyOnTheirBoundary) {
  const Ticks far = Ticks{1} << 40;
  const Ticks b3 = Timeline::bin_ticks(3), b1 = Timeline::bin_ticks(1);
  // At a tick that is a boundary of bin 3 but not of bin 2 or 1: bin 3 stays the largest.
  EXPECT_EQ(Timeline::allowed_bin(b3, 3, 1, far), 3);
  // A boundary of bin 2 (2 b3), not of bin 1: one bin up.
  EXPECT_EQ(Timeline::allowed_bin(2 * b3, 3, 1, far), 2);
  // A boundary of bin 1 (4 b3): the wanted bin.
  EXPECT_EQ(Timeline::allowed_bin(4 * b3, 3, 1, far), 1);
  EXPECT_EQ(Timeline::allowed_bin(4 * b3, 3, 0, far), 1);  // not of bin 0
  EXPECT_EQ(Timeline::allowed_bin(0, 3, 0, far), 0);
  // Smaller steps are always allowed.
  EXPECT_EQ(Timeline::allowed_bin(b3, 3, 7, far), 7);
  // The result is a boundary: every step begins on a multiple of its length.
  for (Ticks ti = 0; ti <= 16 * b3; ti += b3)
    for (int wanted = 0; wanted <= 5; ++wanted) {
      const int bin = Timeline::allowed_bin(ti, 3, wanted, far);
      EXPECT_EQ(ti % Timeline::bin_ticks(bin), 0) << ti << " " << wanted;
      EXPECT_GE(bin, wanted);
      EXPECT_LE(bin, wanted >= 3 ? wanted : 3);
    }
  // No step past the next sync point: a sync 3 ticks of bin 3 ahead allows bin 2 (2 b3),
  // then bin 3, then nothing larger than the remaining tick count.
  EXPECT_EQ(Timeline::allowed_bin(0, 0, 0, 3 * b3), 2);
  EXPECT_EQ(Timeline::allowed_bin(2 * b3, 2, 0, 3 * b3), 3);
  EXPECT_EQ(Timeline::allowed_bin(0, 0, 0, b1 + 5), 1);
  EXPECT_EQ(Timeline::allowed_bin(b1, 1, 0, b1 + 5), Timeline::kMaxBin - 2);  // 4 ticks of the 5
}

// A particle that always wants bin 0 but began in bin 5 climbs one level at each boundary
// of the next larger bin, and the steps tile the timeline without gap or overlap.
TEST(Timeline, StepsTileTheTimeline) {
  Ticks ti = Timeline::bin_ticks(5);  // a boundary of bin 5 only
  int bin = 5;
  const Ticks end = 4 * Timeline::bin_ticks(0) + 3;
  while (ti < end) {
    bin = Timeline::allowed_bin(ti, bin, 0, end);
    ASSERT_EQ(ti % Timeline::bin_ticks(bin), 0);
    ti += Timeline::bin_ticks(bin);
  }
  EXPECT_EQ(ti, end);
}

TEST(Timeline, TooManyStepsAreRefused) { EXPECT_ANY_THROW(Timeline(0.0, 1e10, 1.0)); }

}  // namespace
