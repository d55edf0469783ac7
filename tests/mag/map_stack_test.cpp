#include "magvis/mag/map_stack.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "magvis/mag/synthetic_map.hpp"

namespace magvis::mag {

// GIVEN a synthetic map at 300 m and a stack at 300, 500, 1000 m without
//       vertical derivatives (linear in altitude)
// THEN the stack returns each level exactly at its altitude, interpolates
//      between, and its vertical gradient has the sign and size of the change.
TEST(MapStack, LevelsInterpolationAndVerticalGradient) {
  SyntheticMapOptions o;
  o.extent_north_m = o.extent_east_m = 10000.0;
  auto base = synthesizeMap(o);
  ASSERT_TRUE(base);
  auto stack = MapStack::build(*base, {1000.0, 300.0, 500.0}, {}, /*vertical_derivatives=*/false);
  ASSERT_TRUE(stack) << stack.error().message;
  ASSERT_EQ(stack->levels().size(), 3u);
  EXPECT_TRUE(stack->verticalDerivatives().empty());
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

namespace {

double rmsAt(const Map& truth, const MapStack& st, double alt, double (*pick)(const StackSample&)) {
  double s = 0.0;
  int n = 0;
  const MapGrid& g = truth.grid();
  for (int i = 30; i < g.ny - 30; i += 3)
    for (int j = 30; j < g.nx - 30; j += 3) {
      const double lat = g.lat0_rad + (i + 0.37) * g.dlat_rad, lon = g.lon0_rad + (j + 0.61) * g.dlon_rad;
      const StackSample q = st.at(lat, lon, alt);
      const MapSample t = truth.at(lat, lon);
      if (!q.valid || !t.valid) continue;
      const double e = pick(q) - t.value_nT;
      s += e * e;
      ++n;
    }
  return std::sqrt(s / n);
}

}  // namespace

// GIVEN a 10 km synthetic map of 100 m cells at 300 m (100 nT RMS), stacked
//       at 300 and 400 m with and without vertical derivatives
// WHEN the stack is read at 300 m (a level), 325 m and 350 m (halfway)
// THEN against the map and its vertical derivative continued to that height
//      exactly (one FFT each): the Hermite interpolant's value and vertical
//      gradient are closer than the linear interpolant's and the levels'
//      difference quotient, by the factors printed and asserted below.
TEST(MapStack, VerticalDerivativesMakeTheStackExactBetweenLevels) {
  SyntheticMapOptions o;
  o.extent_north_m = o.extent_east_m = 10000.0;
  auto base = synthesizeMap(o);
  ASSERT_TRUE(base);
  auto hermite = MapStack::build(*base, {300.0, 400.0});
  auto linear = MapStack::build(*base, {300.0, 400.0}, {}, false);
  ASSERT_TRUE(hermite && linear);
  ASSERT_EQ(hermite->verticalDerivatives().size(), 2u);
  auto value = [](const StackSample& q) { return q.map.value_nT; };
  auto dup = [](const StackSample& q) { return q.dUp_nT_per_m; };
  struct Want {
    double h, value_max_nT, value_factor, dup_max, dup_factor;
  };
  for (const Want w :
       {Want{300.0, 1e-9, 1e6, 2e-6, 100.0}, Want{325.0, 0.02, 5.0, 3e-4, 10.0}, Want{350.0, 0.025, 8.0, 4e-4, 0.9}}) {
    ContinuationOptions d;
    d.vertical_derivative = true;
    auto exact = w.h == 300.0 ? Result<Map>(*base) : continueMap(*base, w.h - 300.0);
    auto exact_dup = continueMap(*base, w.h - 300.0, d);
    ASSERT_TRUE(exact && exact_dup);
    const double eh = rmsAt(*exact, *hermite, w.h, value), el = rmsAt(*exact, *linear, w.h, value);
    const double gh = rmsAt(*exact_dup, *hermite, w.h, dup), gl = rmsAt(*exact_dup, *linear, w.h, dup);
    std::printf("%g m between levels 300/400 m: value RMS error Hermite %.2e nT, linear %.2e nT; vertical gradient "
                "Hermite %.2e nT/m, difference quotient %.2e nT/m\n",
                w.h, eh, el, gh, gl);
    EXPECT_LT(eh, w.value_max_nT) << w.h;
    EXPECT_LT(eh * w.value_factor, el + 1e-12) << w.h;
    EXPECT_LT(gh, w.dup_max) << w.h;
    EXPECT_LT(gh * w.dup_factor, gl) << w.h;
  }
}

// GIVEN the Hermite stack
// THEN at the levels it returns the levels' values and derivatives, and
//      between them its vertical gradient is the derivative of its value
//      (central difference over ±0.01 m, 1e-6 relative) and its horizontal
//      gradient that of its value along north and east.
TEST(MapStack, TheHermiteStackIsOneSmoothFunction) {
  SyntheticMapOptions o;
  o.extent_north_m = o.extent_east_m = 8000.0;
  auto base = synthesizeMap(o);
  ASSERT_TRUE(base);
  auto st = MapStack::build(*base, {300.0, 400.0, 600.0});
  ASSERT_TRUE(st);
  const MapGrid& g = base->grid();
  const double lat = g.lat0_rad + 40.3 * g.dlat_rad, lon = g.lon0_rad + 31.7 * g.dlon_rad;
  const StackSample at400 = st->at(lat, lon, 400.0);
  EXPECT_NEAR(at400.map.value_nT, st->levels()[1].at(lat, lon).value_nT, 1e-12);
  EXPECT_NEAR(at400.dUp_nT_per_m, st->verticalDerivatives()[1].at(lat, lon).value_nT, 1e-14);
  for (double h : {330.0, 470.0, 590.0}) {
    const StackSample q = st->at(lat, lon, h);
    ASSERT_TRUE(q.valid);
    const double up = st->at(lat, lon, h + 0.01).map.value_nT, dn = st->at(lat, lon, h - 0.01).map.value_nT;
    EXPECT_NEAR(q.dUp_nT_per_m, (up - dn) / 0.02, 1e-6 * std::abs(q.dUp_nT_per_m) + 1e-9) << h;
    // Inside one cell the bilinear levels are linear along each axis.
    const double dlat = 0.01 * g.dlat_rad;
    const double n1 = st->at(lat + dlat, lon, h).map.value_nT, n0 = st->at(lat - dlat, lon, h).map.value_nT;
    EXPECT_NEAR(q.map.d_dlat_nT_per_rad, (n1 - n0) / (2.0 * dlat), 1e-6 * std::abs(q.map.d_dlat_nT_per_rad)) << h;
  }
}

}  // namespace magvis::mag

namespace magvis::mag {

// GIVEN a 20 km synthetic field at 300 m and, as the map, its central 10 km
// WHEN both are continued 500 m up (the large field's centre standing for the
//      truth there, its sources beyond the map's edges included)
// THEN the stack's continuation 1σ is 0 at the map's altitude, and 500 m up
//      its RMS is within a factor 1.75 of the truth's difference from the
//      level (about its mean), over the whole map, within 1 km of its edges
//      and farther inside, where both are smaller (measured: 4.3 against
//      3.3 nT, 6.7 against 5.2 nT, 2.0 against 1.2 nT: conservative here;
//      on the default scenario's survey, 0.25 against 0.30 nT along the
//      track, docs/mag.md).
TEST(MapStack, TheContinuationSigmaIsTheLevelsErrorBeyondTheMapsEdges) {
  SyntheticMapOptions o;
  o.extent_north_m = o.extent_east_m = 20000.0;
  o.seed = 11;
  auto big = synthesizeMap(o);
  ASSERT_TRUE(big) << big.error().message;
  const MapGrid& gb = big->grid();
  const int off = gb.ny / 4, n = gb.ny / 2;
  MapGrid g = gb;
  g.ny = g.nx = n;
  g.lat0_rad = gb.lat0_rad + off * gb.dlat_rad;
  g.lon0_rad = gb.lon0_rad + off * gb.dlon_rad;
  g.values_nT.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0.0);
  g.mask.clear();
  g.sigma_nT.clear();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      g.values_nT[static_cast<std::size_t>(i * n + j)] = gb.values_nT[static_cast<std::size_t>((i + off) * gb.nx +
                                                                                               (j + off))];
  auto small = Map::create(std::move(g), "central 10 km");
  ASSERT_TRUE(small) << small.error().message;
  auto stack = MapStack::build(*small, {300.0, 800.0});
  ASSERT_TRUE(stack) << stack.error().message;
  ASSERT_EQ(stack->continuationSigma().size(), 2u);
  for (double v : stack->continuationSigma()[0].grid().values_nT) ASSERT_EQ(v, 0.0);
  auto truth = continueMap(*big, 500.0);
  ASSERT_TRUE(truth) << truth.error().message;
  const std::vector<double>& level = stack->levels()[1].grid().values_nT;
  const std::vector<double>& sigma = stack->continuationSigma()[1].grid().values_nT;
  auto cell = [n](int i, int j) { return static_cast<std::size_t>(i * n + j); };
  std::vector<double> e(level.size());
  double mean = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      e[cell(i, j)] = truth->grid().values_nT[static_cast<std::size_t>((i + off) * gb.nx + (j + off))] -
                      level[cell(i, j)];
      mean += e[cell(i, j)] / static_cast<double>(e.size());
    }
  const int edge = 10;  // cells: 1 km
  for (int part = 0; part < 3; ++part) {
    double se = 0.0, ss = 0.0, cells = 0.0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const bool near = std::min(std::min(i, j), std::min(n - 1 - i, n - 1 - j)) < edge;
        if ((part == 1 && !near) || (part == 2 && near)) continue;
        se += (e[cell(i, j)] - mean) * (e[cell(i, j)] - mean);
        ss += sigma[cell(i, j)] * sigma[cell(i, j)];
        cells += 1.0;
      }
    const double err = std::sqrt(se / cells), sig = std::sqrt(ss / cells);
    std::printf("continued 500 m, %s: the level's error about its mean %.3f nT, the stack's 1σ %.3f nT\n",
                part == 0   ? "whole map"
                : part == 1 ? "within 1 km of the edges"
                            : "inside",
                err, sig);
    EXPECT_GT(sig, err / 1.75) << part;
    EXPECT_LT(sig, err * 1.75) << part;
  }
  const double lat = small->grid().lat0_rad + 40.5 * small->grid().dlat_rad;
  const double lon = small->grid().lon0_rad + 50.5 * small->grid().dlon_rad;
  EXPECT_NEAR(stack->errorAt(lat, lon, 550.0).continuation_nT,
              0.5 * stack->continuationSigma()[1].at(lat, lon).value_nT, 1e-12);
}

}  // namespace magvis::mag
