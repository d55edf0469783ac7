// Georeference of reference images: local grid, world files in degrees and in
// UTM metres, the world file reader's errors.
#include "magvis/vision/georef.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "magvis/core/constants.hpp"

namespace magvis::vision {
namespace {

constexpr double kDeg = constants::kDegToRad;

TEST(GeoReference, LocalGridRoundTripAndScale) {
  const geo::Lla o{39.0 * kDeg, -95.5 * kDeg, 0.0};
  const GeoReference g = GeoReference::local(o, 0.5);
  for (double y = -100.0; y <= 5000.0; y += 731.3)
    for (double x = -50.0; x <= 5000.0; x += 977.7) {
      double la = 0.0, lo = 0.0;
      g.toLatLon(x, y, la, lo);
      const Vec2 p = g.toPixel(la, lo);
      EXPECT_NEAR(p.x(), x, 1e-9);
      EXPECT_NEAR(p.y(), y, 1e-9);
    }
  // North = −y·gsd, east = x·gsd near the origin (equirectangular: 200 m
  // north, a metre of longitude is shorter by tan(lat)·200 m / R ≈ 2.5e-5).
  double la = 0.0, lo = 0.0;
  g.toLatLon(200.0, -400.0, la, lo);
  const Vec3 ned = geo::llaToNed(geo::Lla{la, lo, 0.0}, o);
  EXPECT_NEAR(ned.x(), 200.0, 1e-3);
  EXPECT_NEAR(ned.y(), 100.0, 5e-3);
  EXPECT_DOUBLE_EQ(g.gsdAt(10.0, 10.0), 0.5);
}

TEST(GeoReference, WorldFileInDegrees) {
  // A, D, B, E, C, F: 1e-5° per column east, 8e-6° per row south, slightly rotated.
  auto g = GeoReference::worldLonLat({1e-5, 1e-7, 2e-7, -8e-6, -95.5, 39.0});
  ASSERT_TRUE(g);
  double la = 0.0, lo = 0.0;
  g->toLatLon(0.0, 0.0, la, lo);
  EXPECT_NEAR(la / kDeg, 39.0, 1e-12);
  EXPECT_NEAR(lo / kDeg, -95.5, 1e-12);
  g->toLatLon(100.0, 50.0, la, lo);
  EXPECT_NEAR(lo / kDeg, -95.5 + 1e-3 + 1e-5, 1e-12);
  EXPECT_NEAR(la / kDeg, 39.0 + 1e-5 - 4e-4, 1e-12);
  for (double x : {0.0, 123.4, 4000.0}) {
    g->toLatLon(x, 0.7 * x + 3.0, la, lo);
    const Vec2 p = g->toPixel(la, lo);
    EXPECT_NEAR(p.x(), x, 1e-9);
    EXPECT_NEAR(p.y(), 0.7 * x + 3.0, 1e-9);
  }
  EXPECT_FALSE(GeoReference::worldLonLat({1.0, 2.0, 2.0, 4.0, 0.0, 0.0}));  // singular
}

TEST(GeoReference, WorldFileInUtm) {
  // 0.5 m pixels in UTM zone 15 north, near 38.8° N, 95.3° W.
  auto g = GeoReference::worldUtm({0.5, 0.0, 0.0, -0.5, 300000.0, 4300000.0}, 15, true);
  ASSERT_TRUE(g);
  double la = 0.0, lo = 0.0;
  g->toLatLon(0.0, 0.0, la, lo);
  EXPECT_NEAR(la / kDeg, 38.8, 0.1);
  EXPECT_NEAR(lo / kDeg, -95.3, 0.1);
  for (double x : {0.0, 1000.0, 7777.0}) {
    g->toLatLon(x, 2.0 * x, la, lo);
    const Vec2 p = g->toPixel(la, lo);
    EXPECT_NEAR(p.x(), x, 1e-6);
    EXPECT_NEAR(p.y(), 2.0 * x, 1e-6);
  }
  // 2000 pixels east are 1 km on the ground (the UTM scale factor is within 1e-3).
  double la2 = 0.0, lo2 = 0.0;
  g->toLatLon(2000.0, 0.0, la2, lo2);
  g->toLatLon(0.0, 0.0, la, lo);
  EXPECT_NEAR(geo::llaToNed(geo::Lla{la2, lo2, 0.0}, geo::Lla{la, lo, 0.0}).head<2>().norm(), 1000.0, 1.0);
  EXPECT_NEAR(g->gsdAt(0.0, 0.0), 0.5, 5e-4);
  EXPECT_FALSE(GeoReference::worldUtm({0.5, 0.0, 0.0, -0.5, 0.0, 0.0}, 61, true));
}

// Found by fuzz_world: outside the zone's range GeographicLib throws; the
// georeference gives NaN there instead (as kCrs does outside its domain).
TEST(GeoReference, WorldFileInUtmIsNanOutsideTheZone) {
  auto g = GeoReference::worldUtm({1.0, 0.0, 0.0, -1.0, -95.0, 39.0}, 15, true);  // easting -95 m
  ASSERT_TRUE(g);
  double la = 0.0, lo = 0.0;
  g->toLatLon(0.0, 0.0, la, lo);
  EXPECT_TRUE(std::isnan(la));
  EXPECT_TRUE(std::isnan(lo));
  const Vec2 p = g->toPixel(39.0 * kDeg, 170.0 * kDeg);  // far from zone 15 (93°–99° W)
  EXPECT_TRUE(std::isnan(p.x()));
  EXPECT_TRUE(std::isnan(p.y()));
  const Vec2 q = g->toPixel(100.0 * kDeg, 0.0);  // not a latitude
  EXPECT_TRUE(std::isnan(q.x()));
  auto r = checkImageCorners(*g, 8, 8);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("pixel (0, 0) at (-95, 39) m, outside the range of UTM zone 15 north"),
            std::string::npos)
      << r.error().message;
  auto inside = GeoReference::worldUtm({0.5, 0.0, 0.0, -0.5, 300000.0, 4300000.0}, 15, true);
  ASSERT_TRUE(inside);
  EXPECT_TRUE(checkImageCorners(*inside, 8, 8));
}

TEST(GeoReference, WorldFileInAnyCrsThroughProj) {
  // Web Mercator (EPSG:3857), 0.3 m pixels near 39° N, slightly rotated:
  // PROJ against the spherical formulas on the WGS 84 semi-major axis.
  const std::array<double, 6> wf{0.3, 0.01, 0.02, -0.3, -10630000.0, 4720000.0};
  auto g = GeoReference::worldCrs(wf, "EPSG:3857");
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_EQ(g->kind(), GeoKind::kCrs);
  EXPECT_EQ(g->crs, "EPSG:3857");
  const double R = 6378137.0;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{0, 0}, {1000.5, -30.25}, {-4000, 9000}}) {
    double la = 0.0, lo = 0.0;
    g->toLatLon(x, y, la, lo);
    const double X = wf[0] * x + wf[2] * y + wf[4], Y = wf[1] * x + wf[3] * y + wf[5];
    EXPECT_NEAR(lo / kDeg, X / R / kDeg, 1e-9);
    EXPECT_NEAR(la / kDeg, std::atan(std::sinh(Y / R)) / kDeg, 1e-9);
    const Vec2 p = g->toPixel(la, lo);
    EXPECT_NEAR(p.x(), x, 1e-6);
    EXPECT_NEAR(p.y(), y, 1e-6);
  }
  // Copies share the transformation; outside the CRS's domain: NaN, not a throw.
  const GeoReference copy = *g;
  const Vec2 beyond = copy.toPixel(91.0 * kDeg, 0.0);
  EXPECT_TRUE(std::isnan(beyond.x()) && std::isnan(beyond.y()));
  EXPECT_FALSE(GeoReference::worldCrs(wf, "EPSG:999999"));
  EXPECT_FALSE(GeoReference::worldCrs({1.0, 2.0, 2.0, 4.0, 0.0, 0.0}, "EPSG:3857"));  // singular
}

TEST(GeoReference, FlatAndDemHeights) {
  GeoReference g = GeoReference::local(geo::Lla{}, 1.0);
  g.terrain_h_m = 250.0;
  EXPECT_DOUBLE_EQ(g.heightAt(10.0, 10.0), 250.0);
  g.dem_rows = 2;
  g.dem_cols = 2;
  g.dem_step = 10;
  g.dem_h_m = {0.0f, 10.0f, 20.0f, 30.0f};
  EXPECT_DOUBLE_EQ(g.heightAt(5.0, 5.0), 15.0);
  EXPECT_DOUBLE_EQ(g.heightAt(10.0, 0.0), 10.0);
}

class WorldFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("magvis_georef_test_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  std::filesystem::path dir_;
};

TEST_F(WorldFile, ReadsSixNumbers) {
  auto wf = readWorldFile(write("a.pgw", "1.0e-5\n0\n\n0.0\n -8e-6 \n-95.5\n39.0\n"));
  ASSERT_TRUE(wf) << wf.error().message;
  EXPECT_DOUBLE_EQ((*wf)[0], 1e-5);
  EXPECT_DOUBLE_EQ((*wf)[3], -8e-6);
  EXPECT_DOUBLE_EQ((*wf)[5], 39.0);
}

TEST_F(WorldFile, ErrorsNameFileAndLine) {
  const std::string bad = write("bad.pgw", "1\n0\nzero\n-1\n0\n0\n");
  auto e1 = readWorldFile(bad);
  ASSERT_FALSE(e1);
  EXPECT_NE(e1.error().message.find(bad), std::string::npos);
  EXPECT_NE(e1.error().message.find("line 3"), std::string::npos);
  EXPECT_NE(e1.error().message.find("zero"), std::string::npos);
  const std::string shortf = write("short.pgw", "1\n0\n0\n-1\n");
  auto e2 = readWorldFile(shortf);
  ASSERT_FALSE(e2);
  EXPECT_NE(e2.error().message.find(shortf), std::string::npos);
  EXPECT_NE(e2.error().message.find("found 4"), std::string::npos);
  auto e3 = readWorldFile((dir_ / "none.pgw").string());
  ASSERT_FALSE(e3);
  EXPECT_NE(e3.error().message.find("none.pgw"), std::string::npos);
}

}  // namespace
}  // namespace magvis::vision
