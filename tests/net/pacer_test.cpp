// Pacing by a stream's own timestamps with a bounded wait.
#include "magvis/net/pacer.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <limits>

namespace magvis::net {
namespace {

using std::chrono::nanoseconds;

constexpr std::int64_t kMs = 1'000'000;  // ns
constexpr std::int64_t kYear = 365LL * 86400 * 1'000'000'000;

// At speed 1 each item is due its step after the previous; at speed 2 half of it.
TEST(Pacer, ItemsAreDueTheirStepsAfterTheFirst) {
  const Pacer::Clock::time_point t0{};
  Pacer p(1.0, Time::fromSeconds(1.0));
  EXPECT_EQ(p.due(5 * kMs, t0), t0);
  EXPECT_EQ(p.due(7 * kMs, t0) - t0, nanoseconds(2 * kMs));
  EXPECT_EQ(p.due(7 * kMs, t0) - t0, nanoseconds(2 * kMs));        // same time: no wait
  EXPECT_EQ(p.due(1007 * kMs, t0) - t0, nanoseconds(1002 * kMs));  // a step of exactly 1 s is waited for
  EXPECT_EQ(p.jumps(), 0u);
  Pacer q(2.0, Time::fromSeconds(1.0));
  q.due(0, t0);
  EXPECT_EQ(q.due(10 * kMs, t0) - t0, nanoseconds(5 * kMs));
}

// GIVEN 2.5 ms steps with one item stamped a year ahead
// THEN it is due with the previous item (no year of waiting), the next item
// (back on time) too, both steps are counted as jumps (the largest +1 year),
// and pacing goes on with 2.5 ms steps.
TEST(Pacer, OneItemAYearAheadIsNotWaitedFor) {
  const Pacer::Clock::time_point t0{};
  Pacer p(1.0, Time::fromSeconds(1.0));
  const std::int64_t step = 2'500'000;
  for (int k = 0; k <= 4; ++k) p.due(k * step, t0);
  const auto before = p.due(5 * step, t0);
  EXPECT_EQ(before - t0, nanoseconds(5 * step));
  EXPECT_EQ(p.due(6 * step + kYear, t0), before);  // a year ahead: at once
  EXPECT_EQ(p.due(7 * step, t0), before);          // back: at once
  EXPECT_EQ(p.due(8 * step, t0) - before, nanoseconds(step));
  EXPECT_EQ(p.jumps(), 2u);
  EXPECT_NEAR(p.largestJumpS(), kYear * 1e-9, 1.0);
  EXPECT_EQ(p.largestJumpFrom(), 5 * step);
  EXPECT_EQ(p.largestJumpTo(), 6 * step + kYear);
}

// A gap longer than max_step is crossed once: the items after it are paced from it.
TEST(Pacer, AGapLongerThanTheBoundIsCrossedOnce) {
  const Pacer::Clock::time_point t0{};
  Pacer p(1.0, Time::fromSeconds(1.0));
  p.due(0, t0);
  EXPECT_EQ(p.due(30'000 * kMs, t0), t0);
  EXPECT_EQ(p.due(30'010 * kMs, t0) - t0, nanoseconds(10 * kMs));
  EXPECT_EQ(p.jumps(), 1u);
  EXPECT_NEAR(p.largestJumpS(), 30.0, 1e-9);
}

// A small step back is due at once and does not shift the pacing; any int64
// (microsecond ticks of a corrupt LCM log) is handled without overflow.
TEST(Pacer, StepsBackAndExtremeTimestamps) {
  const Pacer::Clock::time_point t0{};
  Pacer p(1.0, Time::fromSeconds(1.0), Time::fromNanoseconds(1000));  // µs ticks
  p.due(1'000'000, t0);
  EXPECT_EQ(p.due(1'010'000, t0) - t0, nanoseconds(10 * kMs));
  EXPECT_EQ(p.due(1'005'000, t0) - t0, nanoseconds(10 * kMs));  // 5 ms back: at once
  EXPECT_EQ(p.due(1'020'000, t0) - t0, nanoseconds(20 * kMs));  // paced from the latest
  EXPECT_EQ(p.due(std::numeric_limits<std::int64_t>::max(), t0) - t0, nanoseconds(20 * kMs));
  EXPECT_EQ(p.due(std::numeric_limits<std::int64_t>::min(), t0) - t0, nanoseconds(20 * kMs));
  EXPECT_EQ(p.due(1'030'000, t0) - t0, nanoseconds(20 * kMs));
  EXPECT_EQ(p.jumps(), 3u);
  EXPECT_LT(p.largestJumpS(), -1e12);  // min after max: the largest, backwards
}

// Not paced (speed 0): everything is due at once, jumps are still counted.
TEST(Pacer, SpeedZeroIsNotPaced) {
  const Pacer::Clock::time_point t0{};
  Pacer p(0.0, Time::fromSeconds(1.0));
  p.due(0, t0);
  EXPECT_EQ(p.due(500 * kMs, t0), t0);
  EXPECT_EQ(p.due(kYear, t0), t0);
  EXPECT_EQ(p.jumps(), 1u);
}

}  // namespace
}  // namespace magvis::net
