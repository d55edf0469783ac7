#pragma once
// Maps made of a formula, for measurement and filter tests whose expected
// values follow from it.
#include <gtest/gtest.h>

#include <functional>
#include <utility>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/map_stack.hpp"

namespace magvis::test {

/// A 10 × 10 km map of 25 m cells at 300 m (centre 39.0625 N, 94.9375 W
/// nearly) whose values are `f` of the north and east offsets [m] from its
/// centre node, in a two-level stack (300, 400 m); queries at 300 m read the
/// base map itself.
inline mag::MapStack functionStack(const std::function<double(double, double)>& f) {
  mag::MapGrid g;
  g.ny = g.nx = 401;
  g.lat0_rad = 39.0 * constants::kDegToRad;
  g.lon0_rad = -95.0 * constants::kDegToRad;
  g.dlat_rad = 25.0 / geo::metresPerRadianLat(g.lat0_rad, 300.0);
  g.dlon_rad = 25.0 / geo::metresPerRadianLon(g.lat0_rad, 300.0);
  g.alt_m = 300.0;
  g.values_nT.resize(static_cast<std::size_t>(g.ny * g.nx));
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j)
      g.values_nT[static_cast<std::size_t>(i * g.nx + j)] = f(25.0 * (i - 200), 25.0 * (j - 200));
  auto base = mag::Map::create(std::move(g));
  EXPECT_TRUE(base) << base.error().message;
  auto st = mag::MapStack::build(*base, {300.0, 400.0});
  EXPECT_TRUE(st) << st.error().message;
  return std::move(*st);
}

/// functionStack's centre node moved by (north, east) metres, at 300 m.
inline geo::Lla centrePlus(const mag::MapStack& s, double north_m, double east_m) {
  const mag::MapGrid& g = s.levels().front().grid();
  const geo::Lla c{g.lat0_rad + 200 * g.dlat_rad, g.lon0_rad + 200 * g.dlon_rad, 300.0};
  return geo::nedToLla(Vec3(north_m, east_m, 0.0), c);
}

}  // namespace magvis::test
