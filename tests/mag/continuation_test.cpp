#include "magvis/mag/continuation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "magvis/io/h5.hpp"
#include "support/test_data.hpp"

namespace magvis::mag {

namespace {

// Vertical field of a point source at depth d below the plane, observed on the
// plane: d/(r²+d²)^{3/2}. Harmonic, so continuing up by dz gives depth d + dz.
std::vector<double> pointSource(int n, double dx, double d) {
  std::vector<double> v(static_cast<std::size_t>(n * n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = (j - n / 2) * dx, y = (i - n / 2) * dx;
      v[static_cast<std::size_t>(i * n + j)] = 1e9 * d / std::pow(x * x + y * y + d * d, 1.5);
    }
  return v;
}

double rmsInterior(const std::vector<double>& a, const std::vector<double>& b, int n, int border) {
  double s = 0.0;
  int k = 0;
  for (int i = border; i < n - border; ++i)
    for (int j = border; j < n - border; ++j, ++k) {
      const double e = a[static_cast<std::size_t>(i * n + j)] - b[static_cast<std::size_t>(i * n + j)];
      s += e * e;
    }
  return std::sqrt(s / k);
}

}  // namespace

TEST(Continuation, SevenSmoothSizes) {
  EXPECT_EQ(nextSevenSmooth(1), 1);
  EXPECT_EQ(nextSevenSmooth(11), 12);
  EXPECT_EQ(nextSevenSmooth(97), 98);
  EXPECT_EQ(nextSevenSmooth(121), 125);
  EXPECT_EQ(nextSevenSmooth(1031), 1050);
}

TEST(Continuation, FftFreqFollowsNumpy) {
  const auto k = angularFftFreq(5, 0.5);  // numpy: [0, 0.4, 0.8, -0.8, -0.4]
  const double s = 2.0 * M_PI;
  EXPECT_DOUBLE_EQ(k[1], s * 0.4);
  EXPECT_DOUBLE_EQ(k[2], s * 0.8);
  EXPECT_DOUBLE_EQ(k[3], -s * 0.8);
  const auto e = angularFftFreq(4, 1.0);  // [0, 0.25, -0.5, -0.25]
  EXPECT_DOUBLE_EQ(e[2], -s * 0.5);
}

// A single periodic mode decays by exactly e^{-|k| dz} without padding.
TEST(Continuation, PeriodicModeDecaysExactly) {
  const int ny = 32, nx = 48;
  const double dx = 100.0, dy = 150.0, dz = 300.0;
  std::vector<double> v(static_cast<std::size_t>(ny * nx));
  const double kx = 2 * M_PI * 3 / (nx * dx), ky = 2 * M_PI * 2 / (ny * dy);
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) v[static_cast<std::size_t>(i * nx + j)] = 40.0 * std::cos(kx * j * dx + ky * i * dy);
  ContinuationOptions o;
  o.pad = false;
  const auto up = continueGrid(v, ny, nx, dx, dy, dz, o);
  ASSERT_TRUE(up) << up.error().message;
  const double f = std::exp(-std::hypot(kx, ky) * dz);
  for (std::size_t q = 0; q < v.size(); ++q) EXPECT_NEAR((*up)[q], f * v[q], 1e-10);
}

// GIVEN a point-source anomaly that is not periodic
// WHEN it is continued up 500 m with and without the ramp padding
// THEN the padded result matches the analytic field better, to < 1 % RMS of
//      its peak away from a 10 % border.
TEST(Continuation, PaddingBeatsPeriodicOnAPointSource) {
  const int n = 128;
  const double dx = 100.0, d = 1500.0, dz = 500.0;
  const auto v = pointSource(n, dx, d);
  const auto truth = pointSource(n, dx, d + dz);
  ContinuationOptions unpadded;
  unpadded.pad = false;
  const auto padded = continueGrid(v, n, n, dx, dx, dz);
  const auto periodic = continueGrid(v, n, n, dx, dx, dz, unpadded);
  ASSERT_TRUE(padded && periodic);
  const double peak = truth[static_cast<std::size_t>((n / 2) * n + n / 2)];
  const double e_pad = rmsInterior(*padded, truth, n, n / 10);
  const double e_per = rmsInterior(*periodic, truth, n, n / 10);
  EXPECT_LT(e_pad, 0.01 * peak);
  EXPECT_LT(e_pad, e_per);
}

// GIVEN a point source at depth d = 1500 m under a 128² grid of 100 m cells
// WHEN its vertical derivative is continued up by 0 and by 500 m
// THEN it is the analytic ∂/∂z (up) of the field of a source at depth
//      D = d + dz, (r² − 2D²)/(r² + D²)^{5/2}, within 1 % of its peak in the
//      interior; and the fast path (ContinuationWorkspace, with the padding
//      of at least 2 cells a derivative takes at dz = 0) equals the reference.
TEST(Continuation, VerticalDerivativeOfAPointSource) {
  const int n = 128;
  const double dx = 100.0, d = 1500.0;
  const auto v = pointSource(n, dx, d);
  ContinuationOptions o;
  o.vertical_derivative = true;
  for (double dz : {0.0, 500.0}) {
    const double D = d + dz;
    std::vector<double> truth(v.size());
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double x = (j - n / 2) * dx, y = (i - n / 2) * dx, r2 = x * x + y * y;
        truth[static_cast<std::size_t>(i * n + j)] = 1e9 * (r2 - 2.0 * D * D) / std::pow(r2 + D * D, 2.5);
      }
    const auto got = continueGrid(v, n, n, dx, dx, dz, o);
    ASSERT_TRUE(got) << got.error().message;
    const double peak = std::abs(truth[static_cast<std::size_t>((n / 2) * n + n / 2)]);
    const double e = rmsInterior(*got, truth, n, n / 10);
    std::printf("vertical derivative at dz %g m: RMS error %.3g of the peak %.4g nT/m\n", dz, e / peak, peak);
    EXPECT_LT(e, 0.01 * peak) << dz;
    EXPECT_EQ(paddedSize(n, n, dx, dx, dz, o).ny,
              nextSevenSmooth(n + 2 * static_cast<int>(std::ceil(10.0 * std::max(dz, 200.0) / dx))));
    auto w = ContinuationWorkspace::create(n, n, dx, dx, dz, o);
    ASSERT_TRUE(w) << w.error().message;
    std::copy(v.begin(), v.end(), w->values());
    ASSERT_TRUE(w->run());
    double worst = 0.0;
    for (std::size_t k = 0; k < v.size(); ++k) worst = std::max(worst, std::abs(w->values()[k] - (*got)[k]));
    EXPECT_LT(worst, 1e-9 * peak) << dz;
  }
}

TEST(Continuation, DownwardNeedsRegularizationAndUndoesUpward) {
  const int n = 64;
  const double dx = 200.0;
  const auto v = pointSource(n, dx, 3000.0);
  auto bad = continueGrid(v, n, n, dx, dx, -200.0);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("alpha"), std::string::npos);
  const auto up = continueGrid(v, n, n, dx, dx, 200.0);
  ASSERT_TRUE(up);
  ContinuationOptions o;
  o.alpha_m2 = 1.0;
  const auto down = continueGrid(*up, n, n, dx, dx, -200.0, o);
  ASSERT_TRUE(down) << down.error().message;
  // Up then regularized down returns within 5 % of the change the upward step made.
  const double change = rmsInterior(*up, v, n, n / 10);
  const double residual = rmsInterior(*down, v, n, n / 10);
  std::printf("up 200 m changed the grid by %.3g RMS; down again leaves %.3g\n", change, residual);
  EXPECT_LT(residual, 0.05 * change);
}

TEST(Continuation, MapsWithMaskedCellsAreRefused) {
  MapGrid g;
  g.ny = g.nx = 8;
  g.dlat_rad = g.dlon_rad = 1e-4;
  g.lat0_rad = 0.5;
  g.values_nT.assign(64, 1.0);
  g.mask.assign(64, 1);
  g.mask[10] = 0;
  auto m = Map::create(g);
  ASSERT_TRUE(m);
  auto r = continueMap(*m, 100.0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("row 1, column 2"), std::string::npos);
  g.mask.clear();
  auto ok = continueMap(*Map::create(g), 100.0);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_DOUBLE_EQ(ok->grid().alt_m, 100.0);
  EXPECT_NEAR(ok->value(3, 3), 1.0, 1e-12);  // a constant field stays constant
}

namespace {

// A non-periodic test field on ny×nx: two point sources, a plane trend and a
// short-wavelength ripple.
std::vector<double> testField(int ny, int nx, double d) {
  std::vector<double> v(static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx));
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      const double x = j * d, y = i * d;
      auto src = [&](double x0, double y0, double depth) {
        const double r2 = (x - x0) * (x - x0) + (y - y0) * (y - y0);
        return 1e9 * depth / std::pow(r2 + depth * depth, 1.5);
      };
      v[static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) +
        static_cast<std::size_t>(j)] = src(0.3 * nx * d, 0.4 * ny * d, 900.0) -
                                       0.5 * src(0.8 * nx * d, 0.7 * ny * d, 600.0) + 0.02 * x - 0.01 * y +
                                       3.0 * std::sin(0.9 * i + 0.4 * j);
    }
  return v;
}

// max |a - b| / max |b|
double maxRelative(const double* a, const std::vector<double>& b) {
  double worst = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < b.size(); ++k) {
    worst = std::max(worst, std::abs(a[k] - b[k]));
    scale = std::max(scale, std::abs(b[k]));
  }
  return worst / scale;
}

}  // namespace

// GIVEN grids of odd and even, unequal sizes, continued up (padded and
//       periodic) and down (regularized)
// WHEN the in-place ContinuationWorkspace runs with 1 and 2 threads
// THEN it equals the reference continueGrid to 1e-9 of the grid's peak (it
//      is round-off: the same padding, filter and normalization).
TEST(ContinuationWorkspace, EqualsTheReferenceContinueGrid) {
  struct Case {
    int ny, nx;
    double dx, dy, dz;
    bool pad;
    double alpha;
  };
  const Case cases[] = {
      {97, 130, 100.0, 120.0, 500.0, true, 0.0},  // padded up: 189×240
      {64, 81, 100.0, 100.0, 300.0, false, 0.0},  // periodic
      {75, 60, 200.0, 200.0, -150.0, true, 4.0},  // regularized down
      {128, 128, 50.0, 50.0, 0.0, true, 0.0},     // dz = 0: the identity
      {33, 257, 100.0, 80.0, 1000.0, true, 0.0},  // wide, large padding
  };
  for (const Case& c : cases) {
    const auto v = testField(c.ny, c.nx, c.dx);
    ContinuationOptions o;
    o.pad = c.pad;
    o.alpha_m2 = c.alpha;
    const auto ref = continueGrid(v, c.ny, c.nx, c.dx, c.dy, c.dz, o);
    ASSERT_TRUE(ref) << ref.error().message;
    for (int threads : {1, 2}) {
      o.threads = threads;
      auto w = ContinuationWorkspace::create(c.ny, c.nx, c.dx, c.dy, c.dz, o);
      ASSERT_TRUE(w) << w.error().message;
      EXPECT_EQ(w->threads(), threads);
      const PaddedSize p = paddedSize(c.ny, c.nx, c.dx, c.dy, c.dz, o);
      EXPECT_EQ(w->padded().ny, p.ny);
      EXPECT_EQ(w->padded().nx, p.nx);
      std::copy(v.begin(), v.end(), w->values());
      ASSERT_TRUE(w->run());
      const double rel = maxRelative(w->values(), *ref);
      EXPECT_LT(rel, 1e-9) << c.ny << "x" << c.nx << " dz " << c.dz << " pad " << c.pad << " threads " << threads;
      std::printf("%dx%d -> %dx%d dz %g, %d thread(s): max |fast - reference| = %.2g of the peak\n", c.ny, c.nx, p.ny,
                  p.nx, c.dz, threads, rel);
    }
  }
  const PaddedSize big = paddedSize(4096, 4096, 100.0, 100.0, 500.0);  // 50 cells a side
  EXPECT_EQ(big.ny, 4200);
  EXPECT_EQ(big.nx, 4200);
}

// continueMap (the workspace) equals continueGrid on the map's values at the
// map's spacing; spacingMetres is Map::dxMetres/dyMetres.
TEST(ContinuationWorkspace, ContinueMapEqualsTheReference) {
  MapGrid g;
  g.ny = 90;
  g.nx = 110;
  g.lat0_rad = 0.68;
  g.lon0_rad = -1.66;
  g.dlat_rad = 1.6e-5;
  g.dlon_rad = 2.1e-5;
  g.alt_m = 400.0;
  g.values_nT = testField(g.ny, g.nx, 100.0);
  auto m = Map::create(g);
  ASSERT_TRUE(m) << m.error().message;
  const GridSpacing s = spacingMetres(g);
  EXPECT_EQ(s.dx_m, m->dxMetres());
  EXPECT_EQ(s.dy_m, m->dyMetres());
  const auto ref = continueGrid(g.values_nT, g.ny, g.nx, m->dxMetres(), m->dyMetres(), 250.0);
  auto up = continueMap(*m, 250.0);
  ASSERT_TRUE(ref && up);
  EXPECT_DOUBLE_EQ(up->grid().alt_m, 650.0);
  EXPECT_LT(maxRelative(up->grid().values_nT.data(), *ref), 1e-9);
}

TEST(ContinuationWorkspace, RefusesNonFiniteCellsAndBadRequests) {
  auto w = ContinuationWorkspace::create(4, 5, 100.0, 100.0, 100.0);
  ASSERT_TRUE(w);
  for (std::size_t k = 0; k < w->size(); ++k) w->values()[k] = static_cast<double>(k);
  w->values()[13] = std::nan("");
  auto r = w->run();
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("row 2, column 3"), std::string::npos) << r.error().message;
  EXPECT_EQ(w->values()[12], 12.0);  // left as loaded
  EXPECT_EQ(w->values()[19], 19.0);
  EXPECT_FALSE(ContinuationWorkspace::create(1, 5, 100.0, 100.0, 100.0));
  EXPECT_FALSE(ContinuationWorkspace::create(4, 5, 0.0, 100.0, 100.0));
  auto down = ContinuationWorkspace::create(4, 5, 100.0, 100.0, -100.0);
  ASSERT_FALSE(down);
  EXPECT_NE(down.error().message.find("alpha"), std::string::npos);
  ContinuationOptions o;
  o.pad_factor = -1.0;
  EXPECT_FALSE(ContinuationWorkspace::create(4, 5, 100.0, 100.0, 100.0, o));
  EXPECT_EQ(continuationThreads(100 * 100), 1);
  EXPECT_GE(continuationThreads(4200 * 4200), 1);
  EXPECT_LE(continuationThreads(4200 * 4200), 8);
}

// GIVEN dz = 1e6 m (`magvis map upward --dz 1e6`: the padding overflowed an
// int), or a dz within bounds whose padding makes the FFT grid too large
// THEN both implementations refuse it naming dz, the padding and the bound.
TEST(ContinuationWorkspace, RefusesADzOrAPaddingBeyondTheBounds) {
  auto w = ContinuationWorkspace::create(301, 301, 100.0, 100.0, 1e6);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("continuation: dz = 1e+06 m is beyond the ±100000 m continuation takes"),
            std::string::npos)
      << w.error().message;
  auto g = continueGrid(std::vector<double>(16, 1.0), 4, 4, 100.0, 100.0, -1e6, ContinuationOptions{true, 10, 1.0});
  ASSERT_FALSE(g);
  EXPECT_NE(g.error().message.find("dz = -1e+06 m is beyond"), std::string::npos) << g.error().message;
  EXPECT_FALSE(ContinuationWorkspace::create(4, 4, 100.0, 100.0, std::nan("")));
  w = ContinuationWorkspace::create(1000, 1000, 1.0, 1.0, 5e4);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("continuation: dz = 50000 m pads the 1000 x 1000 grid by 500000 x 500000 cells a "
                                   "side to 1.001e+06 x 1.001e+06 = 1e+12 cells (8.02e+03 GB); at most 4e+08 cells"),
            std::string::npos)
      << w.error().message;
  auto ok = checkedPaddedSize(301, 301, 100.0, 100.0, 5e4);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_GE(ok->ny, 301 + 2 * 5000);
  EXPECT_FALSE(checkedPaddedSize(301, 301, 100.0, 100.0, 1e5));  // 20301² cells
}

// GIVEN a map with a 3 x 3 hole WHEN continued with fill_masked
// THEN the hole stays masked (NaN) in the result, every other cell is finite
// and equals the continuation of the field the fill made (a constant here:
// the continuation of a constant is the constant); without it, refused.
TEST(Continuation, FillMaskedKeepsTheHolesMasked) {
  MapGrid g;
  g.ny = g.nx = 16;
  g.dlat_rad = g.dlon_rad = 1e-4;
  g.lat0_rad = 0.5;
  g.values_nT.assign(256, 42.0);
  g.mask.assign(256, 1);
  for (int i = 6; i < 9; ++i)
    for (int j = 6; j < 9; ++j) {
      g.mask[static_cast<std::size_t>(i * 16 + j)] = 0;
      g.values_nT[static_cast<std::size_t>(i * 16 + j)] = std::nan("");
    }
  auto m = Map::create(g);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_FALSE(continueMap(*m, 200.0));
  ContinuationOptions o;
  o.fill_masked = true;
  auto up = continueMap(*m, 200.0, o);
  ASSERT_TRUE(up) << up.error().message;
  EXPECT_EQ(up->grid().mask, g.mask);
  for (std::size_t k = 0; k < 256; ++k) {
    if (g.mask[k]) {
      EXPECT_NEAR(up->grid().values_nT[k], 42.0, 1e-9) << k;
    } else {
      EXPECT_TRUE(std::isnan(up->grid().values_nT[k])) << k;
    }
  }
  std::vector<std::uint8_t> valid;
  auto filled = fillHoles(g, &valid);
  ASSERT_TRUE(filled);
  EXPECT_EQ(valid, g.mask);
  for (double v : *filled) EXPECT_EQ(v, 42.0);
}

// MagNav.jl map test vectors: unpadded upward continuation by dz = 100 m.
TEST(ContinuationConformance, MagnavUnpaddedUpward) {
  MAGVIS_TEST_DATA(path, "magnavjl/map.h5");
  auto f = io::H5File::open(path);
  ASSERT_TRUE(f);
  const auto map = f->read("map_data/map"), out = f->read("map_data/map_out");
  const auto kx = f->read("map_data/kx"), ky = f->read("map_data/ky"), k = f->read("map_data/k");
  ASSERT_TRUE(map && out && kx && ky && k);
  const double dx = *f->readScalar("map_data/dx"), dy = *f->readScalar("map_data/dy");
  const double dz = *f->readScalar("map_data/dz");
  const int ny = static_cast<int>(map->dims[0]), nx = static_cast<int>(map->dims[1]);

  const auto fx = angularFftFreq(nx, dx), fy = angularFftFreq(ny, dy);
  double kmax = 0.0;
  for (double x : k->data) kmax = std::max(kmax, std::abs(x));
  for (std::size_t i = 0; i < static_cast<std::size_t>(ny); ++i)
    for (std::size_t j = 0; j < static_cast<std::size_t>(nx); ++j) {
      EXPECT_NEAR(fx[j], kx->at({i, j}), 1e-15 * kmax);
      EXPECT_NEAR(fy[i], ky->at({i, j}), 1e-15 * kmax);
      EXPECT_NEAR(std::hypot(fx[j], fy[i]), k->at({i, j}), 1e-15 * kmax);
    }

  ContinuationOptions o;
  o.pad = false;
  const auto up = continueGrid(map->data, ny, nx, dx, dy, dz, o);
  ASSERT_TRUE(up) << up.error().message;
  double worst = 0.0;
  for (std::size_t q = 0; q < up->size(); ++q) worst = std::max(worst, std::abs((*up)[q] - out->data[q]));
  EXPECT_LT(worst, 1e-9) << "worst difference " << worst << " nT";
  std::printf("MagNav unpadded upward continuation: worst difference %.3g nT\n", worst);
}

}  // namespace magvis::mag
