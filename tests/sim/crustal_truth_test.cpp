#include "magvis/sim/crustal_truth.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "magvis/mag/synthetic_map.hpp"

namespace magvis::sim {

namespace {

struct Built {
  CrustalTruth truth;
  double build_s = 0.0;
  double peak_rss_MB = 0.0;  // of the process right after the build
};

// The default world (30 km × 30 km at 25 m, 300…3100 m), built once per process.
const Built& defaultWorld() {
  static const Built b = [] {
    const auto t0 = std::chrono::steady_clock::now();
    auto t = CrustalTruth::create({});
    const auto t1 = std::chrono::steady_clock::now();
    EXPECT_TRUE(t) << t.error().message;
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return Built{std::move(t).value(), std::chrono::duration<double>(t1 - t0).count(),
                 static_cast<double>(u.ru_maxrss) / 1024.0};
  }();
  return b;
}

struct Misfit {
  double rms = 0.0, max = 0.0, field_rms = 0.0;
};

// at() against a reference map at n random nodes (away from the edges by
// `margin` nodes).
Misfit compareAtNodes(const CrustalTruth& t, const mag::Map& ref, int n, std::mt19937_64& rng, int margin = 0) {
  const mag::MapGrid& g = ref.grid();
  std::uniform_int_distribution<int> ui(margin, g.ny - 1 - margin), uj(margin, g.nx - 1 - margin);
  Misfit m;
  double s2 = 0.0, f2 = 0.0;
  for (int k = 0; k < n; ++k) {
    const int i = ui(rng), j = uj(rng);
    const double lat = g.lat0_rad + i * g.dlat_rad, lon = g.lon0_rad + j * g.dlon_rad;
    const double e = t.at(lat, lon, g.alt_m) - ref.value(i, j);
    s2 += e * e;
    f2 += ref.value(i, j) * ref.value(i, j);
    m.max = std::max(m.max, std::abs(e));
  }
  m.rms = std::sqrt(s2 / n);
  m.field_rms = std::sqrt(f2 / n);
  return m;
}

// A map of every `step`-th node of `fine` (rows and columns).
mag::Map subsample(const mag::Map& fine, int step) {
  mag::MapGrid g = fine.grid();
  g.ny = (fine.grid().ny - 1) / step + 1;
  g.nx = (fine.grid().nx - 1) / step + 1;
  g.dlat_rad *= step;
  g.dlon_rad *= step;
  g.values_nT.assign(static_cast<std::size_t>(g.ny) * static_cast<std::size_t>(g.nx), 0.0);
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) g.values_nT[static_cast<std::size_t>(i * g.nx + j)] = fine.value(i * step, j * step);
  return *mag::Map::create(std::move(g));
}

// A map of the means of step×step blocks of `fine`'s nodes, at the blocks' centres.
mag::Map blockAverage(const mag::Map& fine, int step) {
  mag::MapGrid g = fine.grid();
  g.ny = fine.grid().ny / step;
  g.nx = fine.grid().nx / step;
  g.lat0_rad += 0.5 * (step - 1) * g.dlat_rad;
  g.lon0_rad += 0.5 * (step - 1) * g.dlon_rad;
  g.dlat_rad *= step;
  g.dlon_rad *= step;
  g.values_nT.assign(static_cast<std::size_t>(g.ny) * static_cast<std::size_t>(g.nx), 0.0);
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) {
      double s = 0.0;
      for (int a = 0; a < step; ++a)
        for (int b = 0; b < step; ++b) s += fine.value(i * step + a, j * step + b);
      g.values_nT[static_cast<std::size_t>(i * g.nx + j)] = s / (step * step);
    }
  return *mag::Map::create(std::move(g));
}

}  // namespace

// GIVEN the default world (30 km × 30 km, 25 m, 300…3100 m)
// THEN it holds less than 300 MB and builds in seconds (both printed).
TEST(CrustalTruth, DefaultWorldCost) {
  const Built& b = defaultWorld();
  const CrustalTruth& t = b.truth;
  std::printf("build %.2f s, held %.1f MB, process peak RSS after build %.1f MB, FFT grid %d × %d\n", b.build_s,
              static_cast<double>(t.memoryBytes()) / 1e6, b.peak_rss_MB, t.fftRows(), t.fftCols());
  for (const auto& L : t.levels())
    std::printf("  level %7.1f m: spacing %5.0f m, %4d × %4d\n", L.alt_m, L.spacing_m, L.ny, L.nx);
  // Query cost (printed only).
  const auto q0 = std::chrono::steady_clock::now();
  double sink = 0.0;
  const int queries = 200000;
  for (int k = 0; k < queries; ++k) {
    const CrustalSample s = t.sampleLocal(0.15 * k, 29000.0 - 0.11 * k, 300.0 + 0.014 * k);
    sink += s.value_nT + s.dN_nT_per_m;
  }
  const double per_query_us = 1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - q0).count() /
                              queries;
  std::printf("query (value and gradient): %.2f µs (checksum %.3f)\n", per_query_us, sink);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_LT(static_cast<double>(t.memoryBytes()), 300e6);
#if defined(__SANITIZE_ADDRESS__)
  // Under AddressSanitizer the resident set holds its shadow memory and the
  // quarantine of freed blocks (up to 256 MB), not only the program's.
#else
  EXPECT_LT(b.peak_rss_MB, 300.0);
#endif
  EXPECT_LT(b.build_s, 20.0);  // a gross-regression bound only (measured ≈ 1 s; the machine is shared)
  ASSERT_GE(t.levels().size(), 2u);
  EXPECT_EQ(t.levels().front().alt_m, 300.0);
  EXPECT_EQ(t.levels().front().spacing_m, 25.0);
  EXPECT_EQ(t.levels().back().alt_m, 3100.0);
  for (std::size_t i = 1; i < t.levels().size(); ++i) {
    EXPECT_GT(t.levels()[i].alt_m, t.levels()[i - 1].alt_m);
    EXPECT_GE(t.levels()[i].spacing_m, t.levels()[i - 1].spacing_m);
  }
}

// GIVEN the default world
// WHEN it is queried at random 3-D points at random altitudes: below 425 m
//      (where the 25 m level is used) at nodes of a 12.5 m grid, so that
//      three quarters of the points fall between the 25 m nodes; above, at
//      25 m nodes (between the nodes of the ≥ 100 m levels)
// THEN it matches a direct FFT continuation of its source field to exactly
//      that altitude (band-limited interpolation between the nodes) within
//      0.005 nT RMS and 0.02 nT at most (measured ≤ 0.0005 nT RMS, 0.003 nT
//      max at 300–425 m where the field RMS is ~96 nT; ≤ 0.0017 nT RMS,
//      0.009 nT max above).
TEST(CrustalTruth, MatchesDirectContinuationAtRandomPoints) {
  const CrustalTruth& t = defaultWorld().truth;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> low(300.0, 425.0), high(425.0, 3100.0);
  std::vector<double> alts = {300.0, low(rng), low(rng), low(rng), low(rng)};
  for (int k = 0; k < 8; ++k) alts.push_back(high(rng));
  alts.push_back(3100.0);
  for (const double alt : alts) {
    const int refine = alt < 425.0 ? 2 : 1;
    const auto ref = t.referenceMap(alt, refine);
    ASSERT_TRUE(ref) << ref.error().message;
    const Misfit m = compareAtNodes(t, *ref, 4000, rng);
    std::printf(
        "alt %7.1f m (%4.1f m nodes): field RMS %6.2f nT, truth − direct continuation RMS %.2e nT, max %.2e nT\n", alt,
        25.0 / refine, m.field_rms, m.rms, m.max);
    EXPECT_LT(m.rms, 0.005) << "alt " << alt;
    EXPECT_LT(m.max, 0.02) << "alt " << alt;
  }
}

// GIVEN the default world
// THEN its vertical gradient matches the central difference of two direct
//      continuations 1 m apart, and its horizontal gradient the central
//      difference of its own values.
TEST(CrustalTruth, GradientsArePhysical) {
  const CrustalTruth& t = defaultWorld().truth;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> un(100.0, 29900.0), ue(100.0, 29900.0), ua(301.0, 3099.0);
  for (const double alt : {320.0, 777.0, 2500.0}) {
    const auto lo = t.referenceMap(alt - 0.5), hi = t.referenceMap(alt + 0.5);
    ASSERT_TRUE(lo && hi);
    std::uniform_int_distribution<int> ui(0, lo->grid().ny - 1), uj(0, lo->grid().nx - 1);
    double e2 = 0.0, g2 = 0.0;
    for (int k = 0; k < 2000; ++k) {
      const int i = ui(rng), j = uj(rng);
      const double exact = hi->value(i, j) - lo->value(i, j);
      const CrustalSample s = t.sampleLocal(i * 25.0, j * 25.0, alt);
      ASSERT_TRUE(s.valid);
      e2 += (s.dU_nT_per_m - exact) * (s.dU_nT_per_m - exact);
      g2 += exact * exact;
    }
    std::printf("alt %6.1f m: RMS vertical gradient %.4f nT/m, error %.2e nT/m\n", alt, std::sqrt(g2 / 2000),
                std::sqrt(e2 / 2000));
    EXPECT_LT(std::sqrt(e2 / 2000), 2e-3 * std::sqrt(g2 / 2000));
  }
  for (int k = 0; k < 500; ++k) {
    const double n = un(rng), e = ue(rng), a = ua(rng), h = 0.25;
    const CrustalSample s = t.sampleLocal(n, e, a);
    ASSERT_TRUE(s.valid);
    const double dn = (t.sampleLocal(n + h, e, a).value_nT - t.sampleLocal(n - h, e, a).value_nT) / (2 * h);
    const double de = (t.sampleLocal(n, e + h, a).value_nT - t.sampleLocal(n, e - h, a).value_nT) / (2 * h);
    const double du = (t.sampleLocal(n, e, a + h).value_nT - t.sampleLocal(n, e, a - h).value_nT) / (2 * h);
    EXPECT_NEAR(s.dN_nT_per_m, dn, 1e-6 + 1e-5 * std::abs(dn));
    EXPECT_NEAR(s.dE_nT_per_m, de, 1e-6 + 1e-5 * std::abs(de));
    EXPECT_NEAR(s.dU_nT_per_m, du, 1e-6 + 1e-4 * std::abs(du));
  }
  // The lat/lon query is the local one.
  const CrustalSample a = t.sample(t.latOf(1234.5), t.lonOf(6789.0), 456.0), b = t.sampleLocal(1234.5, 6789.0, 456.0);
  EXPECT_NEAR(a.value_nT, b.value_nT, 1e-9);
  EXPECT_NEAR(a.dN_nT_per_m, b.dN_nT_per_m, 1e-12);
}

// GIVEN the default world (base altitude 300 m) and a 10 km world whose base
//       altitude 1000 m lies between two levels
// THEN the RMS over the area at the base altitude is rms_nT within 1 %
//      (measured by queries at every spacing_m node), the mean ≈ 0.
TEST(CrustalTruth, RmsAtBaseAltitude) {
  auto check = [](const CrustalTruth& t) {
    const auto& b = t.options().base;
    const double d = t.options().spacing_m;
    const int ny = static_cast<int>(b.extent_north_m / d) + 1, nx = static_cast<int>(b.extent_east_m / d) + 1;
    double s = 0.0, s2 = 0.0;
    for (int i = 0; i < ny; ++i)
      for (int j = 0; j < nx; ++j) {
        const double v = t.at(t.latOf(i * d), t.lonOf(j * d), b.alt_m);
        s += v;
        s2 += v * v;
      }
    const double n = static_cast<double>(ny) * nx, mean = s / n, rms = std::sqrt(s2 / n - mean * mean);
    std::printf("base altitude %.0f m: RMS %.6f nT (rms_nT %.1f), mean %.2e nT\n", b.alt_m, rms, b.rms_nT, mean);
    EXPECT_NEAR(rms, b.rms_nT, 0.01 * b.rms_nT);
    EXPECT_NEAR(mean, 0.0, 1e-3 * b.rms_nT);
  };
  check(defaultWorld().truth);
  CrustalTruthOptions o;
  o.base.extent_north_m = o.base.extent_east_m = 10000.0;
  o.base.alt_m = 1000.0;
  o.base.rms_nT = 50.0;
  o.base.seed = 5;
  const auto t = CrustalTruth::create(o);
  ASSERT_TRUE(t) << t.error().message;
  bool between = false;
  for (std::size_t i = 1; i < t->levels().size(); ++i)
    between |= t->levels()[i - 1].alt_m < 1000.0 && t->levels()[i].alt_m > 1000.0;
  EXPECT_TRUE(between);
  check(*t);
}

// GIVEN the default world at 300 m
// WHEN it is compared at points between the nodes (the odd nodes of a 12.5 m
//      grid) with maps made from it: a 100 m point subsample, a 100 m grid of
//      4×4 block averages, and the 25 m nodes, each interpolated bilinearly
// THEN the 100 m maps miss what the truth holds: measured RMS differences
//      0.093 nT (subsample) and 0.124 nT (block average) at 300 m, against
//      0.008 nT for the 25 m nodes. (At 300 m over a source 200 m deep, the
//      field above the 100 m Nyquist wavenumber is e^{-π·500/100} ≈ 1e-7 of
//      its source: what the 100 m map loses is the curvature its bilinear
//      cells cannot follow.)
TEST(CrustalTruth, HoldsWhatA100mMapLoses) {
  const CrustalTruth& t = defaultWorld().truth;
  const auto fine = t.referenceMap(300.0, 2);   // 12.5 m, the truth at the nodes
  const auto nodes = t.referenceMap(300.0, 1);  // 25 m
  ASSERT_TRUE(fine && nodes);
  const mag::Map sub100 = subsample(*nodes, 4), block100 = blockAverage(*nodes, 4);
  std::mt19937_64 rng(3);
  const mag::MapGrid& g = fine->grid();
  std::uniform_int_distribution<int> ui(20, g.ny - 21), uj(20, g.nx - 21);
  double e_sub = 0.0, e_block = 0.0, e_25 = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const int i = ui(rng) | 1, j = uj(rng) | 1;  // between the 25 m nodes in both axes
    const double lat = g.lat0_rad + i * g.dlat_rad, lon = g.lon0_rad + j * g.dlon_rad;
    const double truth = t.at(lat, lon, 300.0);
    ASSERT_NEAR(truth, fine->value(i, j), 0.05);
    const auto a = sub100.at(lat, lon), b = block100.at(lat, lon), c = nodes->at(lat, lon);
    ASSERT_TRUE(a.valid && b.valid && c.valid);
    e_sub += (truth - a.value_nT) * (truth - a.value_nT);
    e_block += (truth - b.value_nT) * (truth - b.value_nT);
    e_25 += (truth - c.value_nT) * (truth - c.value_nT);
  }
  const double r_sub = std::sqrt(e_sub / n), r_block = std::sqrt(e_block / n), r_25 = std::sqrt(e_25 / n);
  std::printf("at 300 m, truth − bilinear map RMS: 100 m subsample %.4f nT, 100 m block mean %.4f nT, 25 m %.4f nT\n",
              r_sub, r_block, r_25);
  EXPECT_GT(r_sub, 0.05);
  EXPECT_LT(r_sub, 0.2);
  EXPECT_GT(r_block, r_sub);
  EXPECT_LT(r_block, 0.4);
  EXPECT_LT(r_25, r_sub / 8.0);
}

// GIVEN the default world and synthesizeMap with the same options at 100 m
// THEN their gradients at 300 m are alike (99th percentile within 10…300 nT/km
//      as the map's test asks, RMS gradients within a factor 2 of each other).
TEST(CrustalTruth, StatisticsLikeSynthesizeMap) {
  const CrustalTruth& t = defaultWorld().truth;
  const auto map = mag::synthesizeMap(t.options().base);
  ASSERT_TRUE(map);
  auto gradients = [](auto value, int ny, int nx, double d) {
    std::vector<double> g;
    for (int i = 1; i < ny - 1; ++i)
      for (int j = 1; j < nx - 1; ++j)
        g.push_back(1e3 * std::hypot(value(i, j + 1) - value(i, j - 1), value(i + 1, j) - value(i - 1, j)) / (2 * d));
    return g;
  };
  const auto gm = gradients([&](int i, int j) { return map->value(i, j); }, 301, 301, 100.0);
  const auto gt = gradients([&](int i, int j) { return t.sampleLocal(i * 100.0, j * 100.0, 300.0).value_nT; }, 301, 301,
                            100.0);
  auto stats = [](std::vector<double> g, double& p99, double& rms) {
    double s2 = 0.0;
    for (double x : g) s2 += x * x;
    rms = std::sqrt(s2 / static_cast<double>(g.size()));
    std::sort(g.begin(), g.end());
    p99 = g[static_cast<std::size_t>(0.99 * static_cast<double>(g.size() - 1))];
  };
  double p99m, rmsm, p99t, rmst;
  stats(gm, p99m, rmsm);
  stats(gt, p99t, rmst);
  std::printf("gradient at 300 m: map RMS %.1f, 99th %.1f nT/km; truth RMS %.1f, 99th %.1f nT/km\n", rmsm, p99m, rmst,
              p99t);
  EXPECT_GT(p99t, 10.0);
  EXPECT_LT(p99t, 300.0);
  EXPECT_GT(rmst / rmsm, 0.5);
  EXPECT_LT(rmst / rmsm, 2.0);
}

TEST(CrustalTruth, InvalidOffTheAreaAndOutsideTheSpan) {
  const CrustalTruth& t = defaultWorld().truth;
  EXPECT_TRUE(t.sampleLocal(0.0, 0.0, 300.0).valid);
  EXPECT_TRUE(t.sampleLocal(30000.0, 30000.0, 3100.0).valid);
  EXPECT_TRUE(std::isfinite(t.at(t.latOf(30000.0), t.lonOf(30000.0), 300.0)));
  for (const auto& p : {std::array<double, 3>{-1.0, 100.0, 500.0},
                        {100.0, 30001.0, 500.0},
                        {100.0, 100.0, 299.0},
                        {100.0, 100.0, 3101.0},
                        {std::nan(""), 100.0, 500.0},
                        {100.0, 100.0, std::nan("")}}) {
    const CrustalSample s = t.sampleLocal(p[0], p[1], p[2]);
    EXPECT_FALSE(s.valid);
    EXPECT_TRUE(std::isnan(s.value_nT));
    EXPECT_TRUE(std::isnan(t.at(t.latOf(p[0]), t.lonOf(p[1]), p[2])));
  }
}

TEST(CrustalTruth, DeterministicBySeed) {
  CrustalTruthOptions o;
  o.base.extent_north_m = o.base.extent_east_m = 6000.0;
  o.alt_max_m = 1500.0;
  const auto a = CrustalTruth::create(o), b = CrustalTruth::create(o);
  o.base.seed = 2;
  const auto c = CrustalTruth::create(o);
  ASSERT_TRUE(a && b && c);
  ASSERT_EQ(a->levels().size(), b->levels().size());
  for (std::size_t i = 0; i < a->levels().size(); ++i) EXPECT_EQ(a->levels()[i].coef, b->levels()[i].coef);
  double diff = 0.0;
  for (int k = 0; k < 50; ++k) {
    const double n = 100.0 * k + 17.0, e = 5900.0 - 97.0 * k, alt = 300.0 + 23.0 * k;
    EXPECT_EQ(a->sampleLocal(n, e, alt).value_nT, b->sampleLocal(n, e, alt).value_nT);
    diff = std::max(diff, std::abs(a->sampleLocal(n, e, alt).value_nT - c->sampleLocal(n, e, alt).value_nT));
  }
  EXPECT_GT(diff, 10.0);
}

// GIVEN a world answering one altitude only (alt_min = alt_max = 500 m)
// THEN it is that one level: equal to the direct continuation at its nodes,
//      invalid 1 m above or below.
TEST(CrustalTruth, SingleAltitude) {
  CrustalTruthOptions o;
  o.base.extent_north_m = o.base.extent_east_m = 5000.0;
  o.alt_min_m = o.alt_max_m = 500.0;
  const auto t = CrustalTruth::create(o);
  ASSERT_TRUE(t) << t.error().message;
  ASSERT_EQ(t->levels().size(), 1u);
  const auto ref = t->referenceMap(500.0);
  ASSERT_TRUE(ref);
  std::mt19937_64 rng(1);
  const Misfit m = compareAtNodes(*t, *ref, 2000, rng);
  EXPECT_LT(m.max, 1e-6);
  EXPECT_GT(m.field_rms, 20.0);
  EXPECT_TRUE(t->sampleLocal(100.0, 100.0, 500.0).valid);
  EXPECT_FALSE(t->sampleLocal(100.0, 100.0, 501.0).valid);
  EXPECT_FALSE(t->sampleLocal(100.0, 100.0, 499.0).valid);
}

TEST(CrustalTruth, RejectsBadOptions) {
  auto message = [](CrustalTruthOptions o) {
    const auto r = CrustalTruth::create(o);
    return r ? std::string() : r.error().message;
  };
  CrustalTruthOptions o;
  o.spacing_m = 0.0;
  EXPECT_NE(message(o).find("spacing_m"), std::string::npos);
  o = {};
  o.alt_max_m = 200.0;
  EXPECT_NE(message(o).find("alt_max_m"), std::string::npos);
  o = {};
  o.alt_min_m = -250.0;
  EXPECT_NE(message(o).find("alt_min_m"), std::string::npos);
  o = {};
  o.level_ratio = 1.0;
  EXPECT_NE(message(o).find("level_ratio"), std::string::npos);
  o = {};
  o.base.rms_nT = -1.0;
  EXPECT_NE(message(o).find("rms_nT"), std::string::npos);
  o = {};
  o.spacing_m = 1.0;
  o.base.extent_north_m = o.base.extent_east_m = 1e5;
  EXPECT_NE(message(o).find("FFT cells"), std::string::npos);
  const CrustalTruth& t = defaultWorld().truth;
  EXPECT_FALSE(t.referenceMap(300.0, 3));
  EXPECT_FALSE(t.referenceMap(-150.0));
}

}  // namespace magvis::sim
