#include "magvis/core/time.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "magvis/core/assert.hpp"

namespace magvis {

TEST(Time, ArithmeticIsExactInNanoseconds) {
  const Time a = milliseconds(1500);
  const Time b = nanoseconds(1);
  EXPECT_EQ((a + b).nanoseconds(), 1'500'000'001);
  EXPECT_EQ((a - b).nanoseconds(), 1'499'999'999);
  EXPECT_EQ((a * 3).nanoseconds(), 4'500'000'000);
  EXPECT_EQ(seconds(10) / milliseconds(10), 1000);
  EXPECT_LT(a, a + b);
  EXPECT_EQ(-a, Time::zero() - a);
}

TEST(Time, SecondsConversionRoundsToNearestNanosecond) {
  EXPECT_EQ(Time::fromSeconds(0.1).nanoseconds(), 100'000'000);
  EXPECT_EQ(Time::fromSeconds(1e-9 * 0.6).nanoseconds(), 1);
  EXPECT_EQ(Time::fromSeconds(-2.5e-9).nanoseconds(), -3);
  EXPECT_DOUBLE_EQ(milliseconds(250).seconds(), 0.25);
}

TEST(Time, HundredHertzAccumulatesWithoutDrift) {
  Time t;
  const Time dt = Time::fromSeconds(0.01);
  for (int i = 0; i < 360000; ++i) t += dt;
  EXPECT_EQ(t, seconds(3600));
}

// A double that is not a time in int64 nanoseconds (NaN, ±inf, beyond
// ±9.2e9 s) has no Time: tryFromSeconds says so, and fromSeconds, whose
// callers check first, throws instead of rounding it to INT64_MIN.
TEST(Time, SecondsThatAreNotATimeHaveNone) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (double s : {nan, inf, -inf, 1e30, -1e30, 9.3e9, -9.3e9}) {
    EXPECT_FALSE(Time::tryFromSeconds(s).has_value()) << s;
    EXPECT_THROW(Time::fromSeconds(s), AssertionError) << s;
  }
  ASSERT_TRUE(Time::tryFromSeconds(Time::kMaxSeconds).has_value());
  EXPECT_EQ(Time::tryFromSeconds(Time::kMaxSeconds)->nanoseconds(), 9'200'000'000'000'000'000);
  EXPECT_EQ(Time::tryFromSeconds(-Time::kMaxSeconds)->nanoseconds(), -9'200'000'000'000'000'000);
  EXPECT_EQ(Time::tryFromSeconds(-2.5e-9)->nanoseconds(), -3);
}

TEST(Time, ToStringShowsSignAndNanoseconds) {
  EXPECT_EQ(nanoseconds(1'000'000'005).toString(), "1.000000005 s");
  EXPECT_EQ(milliseconds(-1500).toString(), "-1.500000000 s");
}

}  // namespace magvis
