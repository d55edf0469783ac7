#include "magvis/core/result.hpp"

#include <gtest/gtest.h>

#include "magvis/core/assert.hpp"

namespace magvis {

Result<int> parsePositive(int x) {
  if (x <= 0) return Error{"field 'count': value " + std::to_string(x) + " is not positive"};
  return x;
}

TEST(Result, CarriesValueOrMessage) {
  const auto ok = parsePositive(3);
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(*ok, 3);
  const auto bad = parsePositive(-2);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message, "field 'count': value -2 is not positive");
}

TEST(Result, VoidResult) {
  const Result<void> ok;
  EXPECT_TRUE(ok.ok());
  const Result<void> bad = Error{"x"};
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "x");
}

TEST(Assert, ThrowsWithConditionAndMessage) {
  try {
    MAGVIS_ASSERT(1 + 1 == 3, "arithmetic");
    FAIL() << "no throw";
  } catch (const AssertionError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("1 + 1 == 3"), std::string::npos);
    EXPECT_NE(what.find("arithmetic"), std::string::npos);
  }
}

}  // namespace magvis
