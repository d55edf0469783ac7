#include "magvis/mag/map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/io/h5.hpp"
#include "support/test_data.hpp"

namespace magvis::mag {

namespace c = magvis::constants;

namespace {

template <typename F>
MapGrid gridOf(int ny, int nx, F f) {
  MapGrid g;
  g.lat0_rad = 0.7;
  g.lon0_rad = -1.6;
  g.dlat_rad = 1e-4;
  g.dlon_rad = 1.5e-4;
  g.ny = ny;
  g.nx = nx;
  g.alt_m = 300.0;
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) g.values_nT.push_back(f(static_cast<double>(i), static_cast<double>(j)));
  return g;
}

}  // namespace

// A plane is reproduced exactly by both interpolants, with its exact gradient.
TEST(Map, PlaneIsExactWithGradient) {
  auto m = Map::create(gridOf(20, 30, [](double i, double j) { return 100.0 + 3.0 * i - 2.0 * j; }));
  ASSERT_TRUE(m) << m.error().message;
  const double lat = 0.7 + 7.3e-4, lon = -1.6 + 12.6 * 1.5e-4;
  for (auto method : {Interpolation::kBilinear, Interpolation::kBicubic}) {
    const MapSample s = m->at(lat, lon, method);
    ASSERT_TRUE(s.valid);
    EXPECT_NEAR(s.value_nT, 100.0 + 3.0 * 7.3 - 2.0 * 12.6, 1e-9);
    EXPECT_NEAR(s.d_dlat_nT_per_rad, 3.0 / 1e-4, 1e-6);
    EXPECT_NEAR(s.d_dlon_nT_per_rad, -2.0 / 1.5e-4, 1e-6);
    // metres per radian interpolated within the cell: relative 1e-8
    const double dN = 3.0 / 1e-4 / geo::metresPerRadianLat(lat, 300.0);
    const double dE = -2.0 / 1.5e-4 / geo::metresPerRadianLon(lat, 300.0);
    EXPECT_NEAR(s.dN_nT_per_m, dN, 1e-8 * std::abs(dN));
    EXPECT_NEAR(s.dE_nT_per_m, dE, 1e-8 * std::abs(dE));
  }
}

// Both pass through the nodes; on a smooth field the spline is far more
// accurate than bilinear, and its gradient is the derivative of its value.
TEST(Map, NodesSmoothFieldAndGradientConsistency) {
  auto f = [](double i, double j) { return 50.0 * std::sin(0.3 * i) * std::cos(0.2 * j); };
  auto m = Map::create(gridOf(40, 40, f));
  ASSERT_TRUE(m);
  for (auto method : {Interpolation::kBilinear, Interpolation::kBicubic}) {
    const MapSample s = m->at(0.7 + 13 * 1e-4, -1.6 + 21 * 1.5e-4, method);
    EXPECT_NEAR(s.value_nT, f(13, 21), 1e-10);
  }
  double err_lin = 0.0, err_cub = 0.0;
  for (double fi = 10.25; fi < 30; fi += 1.7)
    for (double fj = 10.4; fj < 30; fj += 1.3) {
      const double lat = 0.7 + fi * 1e-4, lon = -1.6 + fj * 1.5e-4;
      err_lin = std::max(err_lin, std::abs(m->at(lat, lon).value_nT - f(fi, fj)));
      err_cub = std::max(err_cub, std::abs(m->at(lat, lon, Interpolation::kBicubic).value_nT - f(fi, fj)));
    }
  EXPECT_LT(err_cub, 0.05 * err_lin);
  EXPECT_LT(err_cub, 0.01);
  const double lat = 0.7 + 17.37 * 1e-4, lon = -1.6 + 8.81 * 1.5e-4, h = 1e-9;
  const MapSample s = m->at(lat, lon, Interpolation::kBicubic);
  const double fd_lat = (m->at(lat + h, lon, Interpolation::kBicubic).value_nT -
                         m->at(lat - h, lon, Interpolation::kBicubic).value_nT) /
                        (2 * h);
  const double fd_lon = (m->at(lat, lon + h, Interpolation::kBicubic).value_nT -
                         m->at(lat, lon - h, Interpolation::kBicubic).value_nT) /
                        (2 * h);
  EXPECT_NEAR(s.d_dlat_nT_per_rad / fd_lat, 1.0, 1e-5);
  EXPECT_NEAR(s.d_dlon_nT_per_rad / fd_lon, 1.0, 1e-5);
}

// Natural spline: zero second derivative at the edge. A parabola in i is
// therefore not reproduced near the edge but is reproduced in the interior.
TEST(Map, NaturalEndCondition) {
  auto m = Map::create(gridOf(60, 4, [](double i, double) { return 0.5 * i * i; }));
  ASSERT_TRUE(m);
  auto at = [&](double fi) { return m->at(0.7 + fi * 1e-4, -1.6 + 1.5e-4, Interpolation::kBicubic).value_nT; };
  const double h = 0.01;
  const double second_edge = (at(0.0) - 2 * at(h) + at(2 * h)) / (h * h);
  EXPECT_NEAR(second_edge, 0.0, 0.05);
  EXPECT_NEAR(at(30.5), 0.5 * 30.5 * 30.5, 1e-6);
}

// The spline coefficients are made by the first bicubic query: queries racing
// from several threads on a fresh map (and on copies made before the first
// query, which share them) give the values of a serial query on another map.
TEST(Map, LazySplineIsThreadSafeAndSharedByCopies) {
  auto f = [](double i, double j) { return 20.0 * std::sin(0.21 * i + 0.1) * std::cos(0.17 * j) + 0.5 * i; };
  const auto serial = Map::create(gridOf(64, 48, f));
  const auto fresh = Map::create(gridOf(64, 48, f));
  ASSERT_TRUE(serial && fresh);
  const Map copy = *fresh;
  auto point = [](int k) {
    return std::pair<double, double>{0.7 + (1.3 + 0.37 * k) * 1e-4, -1.6 + (2.1 + 0.29 * k) * 1.5e-4};
  };
  constexpr int kPoints = 100, kThreads = 4;
  std::vector<double> expect(kPoints);
  for (int k = 0; k < kPoints; ++k) {
    const auto [lat, lon] = point(k);
    expect[static_cast<std::size_t>(k)] = serial->at(lat, lon, Interpolation::kBicubic).value_nT;
  }
  std::vector<std::vector<double>> got(kThreads, std::vector<double>(kPoints));
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      const Map& m = t % 2 == 0 ? *fresh : copy;
      for (int k = 0; k < kPoints; ++k) {
        const auto [lat, lon] = point(k);
        got[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)] = m.at(lat, lon, Interpolation::kBicubic)
                                                                            .value_nT;
      }
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(got[static_cast<std::size_t>(t)], expect) << "thread " << t;
}

TEST(Map, OffMapNanAndMaskAreInvalidNotErrors) {
  MapGrid g = gridOf(10, 10, [](double i, double j) { return i + j; });
  g.mask.assign(100, 1);
  g.mask[5 * 10 + 5] = 0;
  g.values_nT[5 * 10 + 5] = std::nan("");  // allowed: masked
  auto m = Map::create(g);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_FALSE(m->at(0.7 - 1e-6, -1.6 + 3e-4).valid);
  EXPECT_FALSE(m->at(0.7 + 3e-4, -1.6 + 1e-2).valid);
  EXPECT_FALSE(m->at(std::nan(""), -1.6 + 3e-4).valid);
  EXPECT_FALSE(m->at(0.7 + 5.5e-4, -1.6 + 5.5 * 1.5e-4).valid);  // cell touches the mask
  EXPECT_TRUE(m->at(0.7 + 2.5e-4, -1.6 + 2.5 * 1.5e-4).valid);
  EXPECT_FALSE(m->at(0.7 + 3.5e-4, -1.6 + 3.5 * 1.5e-4, Interpolation::kBicubic).valid);  // 4×4 stencil
  EXPECT_TRUE(m->at(0.7 + 3.5e-4, -1.6 + 3.5 * 1.5e-4).valid);
  // The far corner is on the map.
  const MapSample corner = m->at(m->latMax(), m->lonMax());
  ASSERT_TRUE(corner.valid);
  EXPECT_NEAR(corner.value_nT, 18.0, 1e-9);
}

// A masked block does not enter the bicubic values of the valid queries around
// it: a smooth field with a hole gives the field to its interpolation error
// right up to the stencil that masks the queries (a zero fill in the spline
// solve put errors of ~1 nT four cells away on this grid).
TEST(Map, BicubicBesideAMaskedBlockIsNotPulledByIt) {
  const auto f = [](double i, double j) { return 100.0 * std::sin(i / 5.0) * std::cos(j / 6.0) + 40.0; };
  MapGrid g = gridOf(30, 30, f);
  g.mask.assign(900, 1);
  for (int i = 12; i < 16; ++i)
    for (int j = 12; j < 16; ++j) {
      g.mask[static_cast<std::size_t>(i * 30 + j)] = 0;
      g.values_nT[static_cast<std::size_t>(i * 30 + j)] = std::nan("");
    }
  auto m = Map::create(g);
  ASSERT_TRUE(m) << m.error().message;
  double worst = 0.0;
  int valid = 0;
  for (double fi = 8.0; fi <= 20.0; fi += 0.25)
    for (double fj = 8.0; fj <= 20.0; fj += 0.25) {
      const MapSample s = m->at(0.7 + fi * 1e-4, -1.6 + fj * 1.5e-4, Interpolation::kBicubic);
      if (!s.valid) continue;
      ++valid;
      worst = std::max(worst, std::abs(s.value_nT - f(fi, fj)));
    }
  EXPECT_GT(valid, 1000);
  EXPECT_LT(worst, 0.05);
}

TEST(Map, CreateRejectsBadGridsNamingTheField) {
  MapGrid g = gridOf(4, 5, [](double, double) { return 1.0; });
  MapGrid bad = g;
  bad.values_nT.pop_back();
  auto r = Map::create(bad, "survey.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("survey.h5: field 'map' has 19 values, expected ny×nx = 20"), std::string::npos);
  bad = g;
  bad.values_nT[7] = std::nan("");
  r = Map::create(bad, "survey.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("row 1, column 2"), std::string::npos);
  bad = g;
  bad.dlon_rad = -1e-4;
  EXPECT_FALSE(Map::create(bad));
  bad = g;
  bad.mask.assign(3, 1);
  r = Map::create(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("'mask'"), std::string::npos);
  bad = g;
  bad.sigma_nT.assign(20, 1.0);
  bad.sigma_nT[6] = -0.5;
  r = Map::create(bad, "survey.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("survey.h5: field 'std' is -0.500000 at row 1, column 1"), std::string::npos)
      << r.error().message;
  bad.sigma_nT.pop_back();
  EXPECT_FALSE(Map::create(bad));
}

// GIVEN grids whose axes leave the globe (latitudes 85..100 deg, -95 below
// -90), longitudes beyond 360 deg or spanning more than a turn, or a declared
// size beyond kMaxMapCells THEN Map::create refuses each, naming the source,
// the field and the range.
TEST(Map, CreateRejectsAxesOffTheGlobeAndHugeGrids) {
  MapGrid g = gridOf(4, 5, [](double, double) { return 1.0; });
  MapGrid bad = g;
  bad.lat0_rad = 85.0 * c::kDegToRad;
  bad.dlat_rad = 5.0 * c::kDegToRad;  // 85, 90, 95, 100
  auto r = Map::create(bad, "survey.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("survey.h5: field 'yy' (latitude) runs from 85 to 100 deg: latitudes are within "
                                   "[-90, 90] deg"),
            std::string::npos)
      << r.error().message;
  bad = g;
  bad.lat0_rad = -95.0 * c::kDegToRad;
  EXPECT_FALSE(Map::create(bad));
  bad = g;
  bad.lon0_rad = 359.0 * c::kDegToRad;
  bad.dlon_rad = 1.0 * c::kDegToRad;  // 359 .. 363
  r = Map::create(bad, "survey.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("survey.h5: field 'xx' (longitude) runs from 359 to 363 deg"), std::string::npos)
      << r.error().message;
  bad = g;
  bad.lon0_rad = -180.0 * c::kDegToRad;
  bad.dlon_rad = 100.0 * c::kDegToRad;  // -180 .. 220: 400 deg
  r = Map::create(bad, "survey.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("spans 400 deg, more than 360 deg"), std::string::npos) << r.error().message;
  bad = g;
  bad.lon0_rad = std::nan("");
  EXPECT_FALSE(Map::create(bad));
  // The size is refused from the header, before the values are looked at.
  bad = g;
  bad.ny = 100000;
  bad.nx = 100000;
  bad.dlat_rad = bad.dlon_rad = 1e-7;
  r = Map::create(bad, "big.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("big.h5: the map declares ny x nx = 100000 x 100000 = 1e+10 cells (80 GB of "
                                   "values); at most 1e+08 cells (0.8 GB) are read"),
            std::string::npos)
      << r.error().message;
}

// GIVEN the same field on a map in 0..360 deg longitudes and in -180..180
// WHEN a western-hemisphere point (-93.5 deg) is queried on both, with either
// longitude convention THEN every query is on the map and all agree; a
// point east of the map stays off it.
TEST(Map, QueriesAreNormalisedIntoTheMapsLongitudeConvention) {
  const auto f = [](double i, double j) { return 3.0 * i - 2.0 * j + 0.5 * i * j; };
  MapGrid west = gridOf(20, 30, f);
  west.lon0_rad = -94.0 * c::kDegToRad;
  MapGrid east = west;
  east.lon0_rad = (360.0 - 94.0) * c::kDegToRad;
  auto mw = Map::create(west), me = Map::create(east);
  ASSERT_TRUE(mw && me);
  const double lat = west.lat0_rad + 7.3 * west.dlat_rad;
  const double lon_w = west.lon0_rad + 11.6 * west.dlon_rad, lon_e = lon_w + 2.0 * c::kPi;
  for (const Interpolation m : {Interpolation::kBilinear, Interpolation::kBicubic}) {
    const MapSample ref = mw->at(lat, lon_w, m);
    ASSERT_TRUE(ref.valid);
    for (const auto& [map, lon] : {std::pair{&*me, lon_w}, std::pair{&*me, lon_e}, std::pair{&*mw, lon_e}}) {
      const MapSample s = map->at(lat, lon, m);
      ASSERT_TRUE(s.valid);
      EXPECT_NEAR(s.value_nT, ref.value_nT, 1e-9);
      EXPECT_NEAR(s.dE_nT_per_m, ref.dE_nT_per_m, 1e-12);
    }
  }
  EXPECT_FALSE(me->at(lat, lon_w + 40.0 * west.dlon_rad).valid);
  EXPECT_FALSE(me->at(lat, std::nan("")).valid);
}

// MagNav.jl grid test vectors: bilinear value and gradient at traj sample 1,
// predicted measurement h = map(p + δp) + S and its Jacobian, ~1e-9 rel.
TEST(MapConformance, MagnavBilinearGrid) {
  MAGVIS_TEST_DATA(map_path, "magnavjl/map.h5");
  MAGVIS_TEST_DATA(grid_path, "magnavjl/grid.h5");
  MAGVIS_TEST_DATA(traj_path, "magnavjl/traj.h5");
  auto mf = io::H5File::open(map_path);
  auto gf = io::H5File::open(grid_path);
  auto tf = io::H5File::open(traj_path);
  ASSERT_TRUE(mf && gf && tf);
  auto values = mf->read("map_data/map"), xx = mf->read("map_data/xx"), yy = mf->read("map_data/yy");
  ASSERT_TRUE(values && xx && yy);
  MapGrid g;
  g.ny = static_cast<int>(yy->size());
  g.nx = static_cast<int>(xx->size());
  g.lat0_rad = yy->data[0] * c::kDegToRad;
  g.lon0_rad = xx->data[0] * c::kDegToRad;
  g.dlat_rad = (yy->data.back() - yy->data[0]) / (g.ny - 1) * c::kDegToRad;
  g.dlon_rad = (xx->data.back() - xx->data[0]) / (g.nx - 1) * c::kDegToRad;
  g.alt_m = *mf->readScalar("map_data/alt");
  g.values_nT = values->data;
  auto m = Map::create(g, map_path);
  ASSERT_TRUE(m) << m.error().message;

  const double lat = tf->read("traj/lat")->data[0] * c::kDegToRad;
  const double lon = tf->read("traj/lon")->data[0] * c::kDegToRad;
  const auto x = gf->read("grid_data/x")->data;
  const auto grad = gf->read("grid_data/grad")->data;
  const auto H = gf->read("grid_data/H")->data;

  const MapSample s = m->at(lat, lon);
  ASSERT_TRUE(s.valid);
  auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  EXPECT_LT(rel(s.value_nT, *gf->readScalar("grid_data/itp_map")), 1e-9);
  EXPECT_LT(rel(s.d_dlon_nT_per_rad, grad[0]), 1e-9);
  EXPECT_LT(rel(s.d_dlat_nT_per_rad, grad[1]), 1e-9);

  const MapSample sx = m->at(lat + x[0], lon + x[1]);
  EXPECT_LT(rel(sx.value_nT + x[17], *gf->readScalar("grid_data/h")), 1e-9);
  EXPECT_LT(rel(sx.d_dlat_nT_per_rad, H[0]), 1e-9);
  EXPECT_LT(rel(sx.d_dlon_nT_per_rad, H[1]), 1e-9);
  EXPECT_DOUBLE_EQ(H[17], 1.0);
}

}  // namespace magvis::mag

namespace magvis::mag {

TEST(Map, SummaryCountsMaskAndStatistics) {
  MapGrid g;
  g.lat0_rad = 0.5;
  g.lon0_rad = 0.1;
  g.dlat_rad = g.dlon_rad = 1e-3;
  g.ny = 2;
  g.nx = 3;
  g.alt_m = 250.0;
  g.values_nT = {1, 2, 3, 4, 100, 6};
  g.mask = {1, 1, 1, 1, 0, 1};
  const MapSummary s = Map::create(g)->summary();
  EXPECT_DOUBLE_EQ(s.min_nT, 1.0);
  EXPECT_DOUBLE_EQ(s.max_nT, 6.0);
  EXPECT_DOUBLE_EQ(s.mean_nT, 16.0 / 5.0);
  EXPECT_NEAR(s.masked_fraction, 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(s.lat_max_deg, (0.5 + 1e-3) * 180.0 / M_PI, 1e-12);
  EXPECT_NEAR(s.dy_m, 1e-3 * (geo::meridianRadius(0.5005) + 250.0), 1e-6);
}

}  // namespace magvis::mag
