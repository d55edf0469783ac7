#include "magvis/mag/map_error.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/mag/continuation.hpp"
#include "magvis/mag/map_stack.hpp"

namespace magvis::mag {
namespace {

constexpr double kPi = constants::kPi;

// A grid of n × n cells of about cell_m at 39° N, the values f(x_east, y_north).
template <typename F>
Map gridOf(int n, double cell_m, double alt_m, const F& f) {
  MapGrid g;
  g.lat0_rad = 39.0 * kPi / 180.0;
  g.lon0_rad = -95.5 * kPi / 180.0;
  g.dlat_rad = cell_m / 6.37e6;
  g.dlon_rad = cell_m / (6.37e6 * std::cos(g.lat0_rad));
  g.ny = g.nx = n;
  g.alt_m = alt_m;
  const GridSpacing sp = spacingMetres(g);
  g.values_nT.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) g.values_nT[static_cast<std::size_t>(i * n + j)] = f(j * sp.dx_m, i * sp.dy_m);
  auto m = Map::create(std::move(g), "test");
  EXPECT_TRUE(m) << m.error().message;
  return std::move(*m);
}

}  // namespace

// GIVEN the continued map error's factor g(Δz) for a correlation length L
// THEN it is 1 at the map, falls with Δz, tends to L/(2Δz) far above, and
//      equals the variance ratio summed over a fine grid's wavenumbers of the
//      exponential covariance's spectrum (1 + k²L²)^{-3/2} times e^{-2kΔz}.
TEST(MapError, TheContinuedErrorFactorIsTheSpectrumsVarianceRatio) {
  const double L = 500.0;
  EXPECT_EQ(continuedErrorFactor(0.0, L), 1.0);
  EXPECT_EQ(continuedErrorFactor(-50.0, L), 1.0);
  EXPECT_NEAR(continuedErrorFactor(50.0 * L, L), 1.0 / 100.0, 1e-4);
  double last = 1.0;
  for (double dz : {10.0, 100.0, 300.0, 1000.0}) {
    const double g = continuedErrorFactor(dz, L);
    EXPECT_LT(g, last);
    last = g;
  }
  // The sum over a 2048² grid of 10 m cells (k up to π/10 rad/m, a 20 km period).
  const int n = 2048;
  const std::vector<double> k = angularFftFreq(n, 10.0);
  for (double dz : {50.0, 250.0, 1000.0}) {
    double num = 0.0, den = 0.0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double kk = std::hypot(k[static_cast<std::size_t>(i)], k[static_cast<std::size_t>(j)]);
        const double s = std::pow(1.0 + kk * kk * L * L, -1.5);
        den += s;
        num += s * std::exp(-2.0 * kk * dz);
      }
    EXPECT_NEAR(continuedErrorFactor(dz, L), std::sqrt(num / den), 0.01) << "dz " << dz;
  }
  // The table agrees with the integral between its nodes.
  const ContinuedErrorTable t(L, 2000.0);
  for (double dz : {0.0, 2.5, 77.7, 1999.0, 2500.0}) EXPECT_NEAR(t.at(dz), continuedErrorFactor(dz, L), 1e-4);
}

// GIVEN a field of 2000 plane waves with the radial density of a potential
//       field k e^{-b k} (b = 124 m: 10 % of the variance beyond the Nyquist
//       of a 100 m grid), sampled on a 128 × 128 grid of 100 m cells
// THEN the unresolved power fitted on the grid's band and continued beyond
//      its Nyquist is within 25 % of the waves' own beyond it, at the map's
//      altitude and continued 50 m and 150 m up (where it falls to a
//      fraction), and the stack gives it at each height.
TEST(MapError, TheUnresolvedPowerIsTheFieldBeyondTheCells) {
  const double b = 124.0, kN = kPi / 100.0;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * kPi);
  struct Wave {
    double kx, ky, phase;
  };
  std::vector<Wave> waves;
  const int nw = 2000;
  const double a = 1.0;  // each wave's amplitude: variance a²/2
  // |k| at the quantiles (i + ½)/n of the density b² k e^{-b k} (CDF
  // 1 − e^{−bk}(1 + bk)), so that every annulus holds its share; random
  // directions and phases.
  for (int i = 0; i < nw; ++i) {
    const double q = (i + 0.5) / nw;
    double lo = 0.0, hi = 50.0 / b;
    for (int it = 0; it < 100; ++it) {
      const double mid = 0.5 * (lo + hi);
      (1.0 - std::exp(-b * mid) * (1.0 + b * mid) < q ? lo : hi) = mid;
    }
    const double kk = 0.5 * (lo + hi), th = angle(rng);
    waves.push_back({kk * std::cos(th), kk * std::sin(th), angle(rng)});
  }
  auto beyond = [&](double dz) {
    double v = 0.0;
    for (const Wave& w : waves) {
      const double kk = std::hypot(w.kx, w.ky);
      if (kk > kN) v += 0.5 * a * a * std::exp(-2.0 * kk * dz);
    }
    return std::sqrt(v);
  };
  const Map map = gridOf(128, 100.0, 300.0, [&](double x, double y) {
    double f = 0.0;
    for (const Wave& w : waves) f += a * std::cos(w.kx * x + w.ky * y + w.phase);
    return f;
  });
  auto u = fitUnresolvedPower(map);
  ASSERT_TRUE(u) << u.error().message;
  ASSERT_TRUE(u->valid);
  EXPECT_NEAR(u->b_m, b, 0.25 * b);
  for (double dz : {0.0, 50.0, 150.0}) {
    const double want = beyond(dz);
    EXPECT_NEAR(u->sigmaNT(dz), want, 0.25 * want) << "dz " << dz;
  }
  EXPECT_LT(beyond(150.0), 0.2 * beyond(0.0));

  auto stack = MapStack::build(map, {300.0, 400.0});
  ASSERT_TRUE(stack) << stack.error().message;
  const double lat = map.grid().lat0_rad + 60.5 * map.grid().dlat_rad,
               lon = map.grid().lon0_rad + 60.5 * map.grid().dlon_rad;
  EXPECT_DOUBLE_EQ(stack->errorAt(lat, lon, 350.0).unresolved_nT, u->sigmaNT(50.0));
  EXPECT_DOUBLE_EQ(stack->baseAltitude(), 300.0);
}

// GIVEN a map whose spectrum does not fall over its band (white noise)
// THEN the fit is floored at one cell's slope (not extrapolated as white to
//      infinity) and stays finite.
TEST(MapError, AWhiteMapIsNotExtrapolatedAsWhite) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01;
  const Map map = gridOf(64, 100.0, 300.0, [&](double, double) { return n01(rng); });
  auto u = fitUnresolvedPower(map);
  ASSERT_TRUE(u);
  ASSERT_TRUE(u->valid);
  EXPECT_GE(u->b_m, u->min_b_m);
  EXPECT_NEAR(u->min_b_m, 100.0, 1.0);
  EXPECT_TRUE(std::isfinite(u->sigmaNT(0.0)));
  EXPECT_LT(u->sigmaNT(0.0), 1.0);  // the grid's own variance is 1 nT²
}

}  // namespace magvis::mag
