#include "magvis/mag/map_stack.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "magvis/mag/synthetic_map.hpp"

namespace magvis::mag {

// GIVEN a synthetic map at 300 m and a stack at 300, 500, 1000 m
// THEN the stack returns each level exactly at its altitude, interpolates
//      between, and its vertical gradient has the sign and size of the change.
TEST(MapStack, LevelsInterpolationAndVerticalGradient) {
  SyntheticMapOptions o;
  o.extent_north_m = o.extent_east_m = 10000.0;
  auto base = synthesizeMap(o);
  ASSERT_TRUE(base);
  auto stack = MapStack::build(*base, {1000.0, 300.0, 500.0});
  ASSERT_TRUE(stack) << stack.error().message;
  ASSERT_EQ(stack->levels().size(), 3u);
  EXPECT_DOUBLE_EQ(stack->levels()[1].grid().alt_m, 500.0);

  const double lat = base->grid().lat0_rad + 40.3 * base->grid().dlat_rad;
  const double lon = base->grid().lon0_rad + 61.7 * base->grid().dlon_rad;
  const MapSample s300 = stack->levels()[0].at(lat, lon), s500 = stack->levels()[1].at(lat, lon);
  EXPECT_DOUBLE_EQ(stack->at(lat, lon, 300.0).map.value_nT, base->at(lat, lon).value_nT);
  const StackSample mid = stack->at(lat, lon, 400.0);
  ASSERT_TRUE(mid.valid);
  EXPECT_NEAR(mid.map.value_nT, 0.5 * (s300.value_nT + s500.value_nT), 1e-12);
  EXPECT_NEAR(mid.dUp_nT_per_m, (s500.value_nT - s300.value_nT) / 200.0, 1e-15);
  EXPECT_NEAR(mid.map.dN_nT_per_m, 0.5 * (s300.dN_nT_per_m + s500.dN_nT_per_m), 1e-15);
  EXPECT_FALSE(stack->at(lat, lon, 1200.0).valid);
  EXPECT_FALSE(stack->at(lat, lon, 250.0).valid);
  // Continuation smooths: the RMS falls with altitude.
  auto rms = [](const Map& m) {
    double s = 0;
    for (double v : m.grid().values_nT) s += v * v;
    return std::sqrt(s / static_cast<double>(m.grid().values_nT.size()));
  };
  EXPECT_GT(rms(stack->levels()[0]), rms(stack->levels()[1]));
  EXPECT_GT(rms(stack->levels()[1]), rms(stack->levels()[2]));
}

TEST(MapStack, NeedsTwoLevels) {
  SyntheticMapOptions o;
  o.extent_north_m = o.extent_east_m = 2000.0;
  auto base = synthesizeMap(o);
  ASSERT_TRUE(base);
  EXPECT_FALSE(MapStack::build(*base, {300.0, 300.0}));
  auto down = MapStack::build(*base, {100.0, 300.0});
  ASSERT_FALSE(down);
  EXPECT_NE(down.error().message.find("alpha"), std::string::npos);
}

}  // namespace magvis::mag
