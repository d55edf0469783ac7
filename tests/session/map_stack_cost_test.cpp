// The map stack's cost, estimated before it is built (serve --max-alt).
#include "magvis/session/map_stack_cost.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "magvis/mag/continuation.hpp"
#include "magvis/session/flight_setup.hpp"
#include "magvis/mag/synthetic_map.hpp"

namespace magvis::session {
namespace {

mag::Map defaultMap() {
  mag::SyntheticMapOptions o;
  o.extent_north_m = o.extent_east_m = 30000.0;  // the default scenario's: 301 x 301 cells of 100 m at 300 m
  auto m = mag::synthesizeMap(o);
  EXPECT_TRUE(m.ok());
  return *m;
}

// The estimate against the sizes continueGrid transforms, level by level
// (ceil of the padding, 7-smooth), for the default stack: 32 levels to 3400 m,
// each continued twice (value and vertical derivative; the base level's
// derivative on the grid padded by 2 cells).
TEST(MapStackCost, MatchesTheGridsTheContinuationTransforms) {
  const mag::Map map = defaultMap();
  const MapStackCost c = mapStackCost(map, 3300.0);
  EXPECT_EQ(c.levels, 32.0);
  const mag::ContinuationOptions o;
  mag::ContinuationOptions d;
  d.vertical_derivative = true;
  const mag::PaddedSize base = mag::paddedSize(map.grid().ny, map.grid().nx, map.dxMetres(), map.dyMetres(), 0.0, d);
  double cells = static_cast<double>(base.nx) * base.ny;
  for (int k = 1; k < 32; ++k) {
    const double dz = 100.0 * k;
    const int nx = mag::nextSevenSmooth(map.grid().nx +
                                        2 * static_cast<int>(std::ceil(o.pad_factor * dz / map.dxMetres())));
    const int ny = mag::nextSevenSmooth(map.grid().ny +
                                        2 * static_cast<int>(std::ceil(o.pad_factor * dz / map.dyMetres())));
    cells += 2.0 * static_cast<double>(nx) * ny;
  }
  EXPECT_NEAR(c.cells / cells, 1.0, 0.1) << c.cells << " estimated, " << cells << " transformed";
  EXPECT_TRUE(c.withinBudget());
  EXPECT_LT(c.seconds, 10.0);
}

// GIVEN a height of 1e7 m THEN the estimate is beyond the budget (closed
// form: no loop over the 99 999 levels), the refusal says so with the
// estimate, and the highest height within the budget is within it.
TEST(MapStackCost, AnAbsurdHeightIsRefusedWithTheEstimate) {
  const mag::Map map = defaultMap();
  const MapStackCost c = mapStackCost(map, 1e7);
  EXPECT_EQ(c.levels, 99999.0);
  EXPECT_GT(c.cells, 1e16);
  EXPECT_FALSE(c.withinBudget());
  auto r = checkMapStackCost(map, 1e7, "--max-alt 1e+07 m");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("--max-alt 1e+07 m: the map stack (301 x 301 cells of 100 x 100 m at 300 m"),
            std::string::npos)
      << r.error().message;
  const double hi = highestAltitudeWithinBudget(map);
  EXPECT_TRUE(mapStackCost(map, hi).withinBudget());
  EXPECT_FALSE(mapStackCost(map, hi + 200.0).withinBudget());
  EXPECT_NE(r.error().message.find("the highest height within it is " + std::to_string(static_cast<int>(hi)) + " m"),
            std::string::npos);
  EXPECT_FALSE(mapStackCost(map, 1e300).withinBudget());
  EXPECT_FALSE(mapStackCost(map, HUGE_VAL).withinBudget());
}

// GIVEN the map stack of a run (mapStackFor, used by run and serve with a
// flight) to 1e7 m THEN it is refused with checkMapStackCost's estimate
// instead of continuing for years; GIVEN a map at 2e18 m, where h + 100 m
// rounds to h (the level loop never ended, filling memory) THEN it ends at
// once with an error naming the altitude.
TEST(MapStackFor, IsBoundedByTheCostAndEndsAtHugeAltitudes) {
  const mag::Map map = defaultMap();
  auto r = mapStackFor(map, 1e7);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("the highest height 1e+07 m: the map stack (301 x 301 cells of 100 x 100 m at "
                                   "300 m"),
            std::string::npos)
      << r.error().message;
  r = mapStackFor(map, 1e7, "--what 1e7");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message.rfind("--what 1e7: the map stack", 0), 0u) << r.error().message;
  EXPECT_FALSE(mapStackFor(map, std::nan("")).ok());

  mag::MapGrid g = map.grid();
  g.alt_m = 2e18;
  auto high = mag::Map::create(std::move(g));
  ASSERT_TRUE(high.ok());
  auto h = mapStackFor(*high, 2e18);
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.error().message, "the map's altitude 2e+18 m: its 100 m levels cannot be told apart in double precision");

  auto ok = mapStackFor(map, 300.0);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  ASSERT_EQ(ok->levels().size(), 2u);
  EXPECT_EQ(ok->levels()[1].grid().alt_m, 400.0);
}

}  // namespace
}  // namespace magvis::session
