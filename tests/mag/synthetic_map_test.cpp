#include "magvis/mag/synthetic_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace magvis::mag {

namespace {

// |∇| [nT/km] at every interior node by central differences.
std::vector<double> gradientMagnitudes(const Map& m) {
  const double dx = m.dxMetres(), dy = m.dyMetres();
  std::vector<double> g;
  for (int i = 1; i < m.grid().ny - 1; ++i)
    for (int j = 1; j < m.grid().nx - 1; ++j) {
      const double gx = (m.value(i, j + 1) - m.value(i, j - 1)) / (2 * dx);
      const double gy = (m.value(i + 1, j) - m.value(i - 1, j)) / (2 * dy);
      g.push_back(1e3 * std::hypot(gx, gy));
    }
  return g;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

}  // namespace

TEST(SyntheticMap, DeterministicBySeed) {
  SyntheticMapOptions o;
  o.extent_north_m = o.extent_east_m = 5000.0;
  const auto a = synthesizeMap(o), b = synthesizeMap(o);
  o.seed = 2;
  const auto c = synthesizeMap(o);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->grid().values_nT, b->grid().values_nT);
  EXPECT_NE(a->grid().values_nT, c->grid().values_nT);
}

// GIVEN the defaults (20 × 20 km at 100 m, 300 m altitude)
// THEN the RMS is 100 nT, gradients reach tens of nT/km, and the map has
//      quiet and active regions (4 km block RMS gradients differ by > 2.5×).
TEST(SyntheticMap, DefaultsLookLikeAnAeromagneticSurvey) {
  const auto m = synthesizeMap({});
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->grid().ny, 201);
  EXPECT_EQ(m->grid().nx, 201);
  EXPECT_NEAR(m->dxMetres(), 100.0, 0.01);
  EXPECT_NEAR(m->dyMetres(), 100.0, 0.01);
  double s2 = 0.0, mean = 0.0;
  for (double v : m->grid().values_nT) {
    s2 += v * v;
    mean += v;
  }
  const double n = static_cast<double>(m->grid().values_nT.size());
  EXPECT_NEAR(std::sqrt(s2 / n), 100.0, 1e-9);
  EXPECT_NEAR(mean / n, 0.0, 1e-9);
  const auto g = gradientMagnitudes(*m);
  const double p50 = percentile(g, 0.5), p99 = percentile(g, 0.99);
  EXPECT_GT(p99, 10.0);
  EXPECT_LT(p99, 300.0);
  // RMS gradient in 4 km blocks.
  double lo = 1e300, hi = 0.0;
  for (int bi = 0; bi + 40 < 201; bi += 40)
    for (int bj = 0; bj + 40 < 201; bj += 40) {
      double s = 0.0;
      int k = 0;
      for (int i = bi + 1; i < bi + 40; ++i)
        for (int j = bj + 1; j < bj + 40; ++j, ++k) {
          const double gx = m->value(i, j + 1) - m->value(i, j - 1), gy = m->value(i + 1, j) - m->value(i - 1, j);
          s += (gx * gx + gy * gy) / (4 * 100.0 * 100.0) * 1e6;
        }
      const double r = std::sqrt(s / k);
      lo = std::min(lo, r);
      hi = std::max(hi, r);
    }
  EXPECT_GT(hi / lo, 2.5);
  std::printf("gradient median %.1f nT/km, 99th pct %.1f nT/km; block RMS %.1f..%.1f nT/km\n", p50, p99, lo, hi);
}

TEST(SyntheticMap, RejectsBadOptions) {
  SyntheticMapOptions o;
  o.spacing_m = 0.0;
  EXPECT_FALSE(synthesizeMap(o));
  o = {};
  o.low_activity = 1.5;
  auto r = synthesizeMap(o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("low_activity"), std::string::npos);
}

}  // namespace magvis::mag
