// `magvis vision build-db` on GeoTIFF orthophotos (session/vision_tools.hpp):
// a UTM GeoTIFF builds the same landmark database as the same image as PNG
// with a UTM world file, landmark for landmark and bit for bit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include "magvis/core/constants.hpp"
#include "magvis/io/gdal_raster.hpp"
#include "magvis/session/vision_tools.hpp"
#include "magvis/vision/vision_files.hpp"
#include "vision/vision_fixture.hpp"

namespace magvis::session {
namespace {

namespace fs = std::filesystem;
namespace c = magvis::constants;

class VisionGeoTiff : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("magvis_vision_geotiff_" + std::to_string(::getpid()))).string();
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_;
};

void expectSameDatabase(const vision::LandmarkDatabase& a, const vision::LandmarkDatabase& b) {
  EXPECT_EQ(b.grid.rows_px, a.grid.rows_px);
  EXPECT_EQ(b.grid.cols_px, a.grid.cols_px);
  EXPECT_EQ(b.grid.tile_px, a.grid.tile_px);
  EXPECT_EQ(b.georef.kind(), a.georef.kind());
  EXPECT_EQ(b.georef.utm_zone, a.georef.utm_zone);
  EXPECT_EQ(b.georef.utm_north, a.georef.utm_north);
  EXPECT_DOUBLE_EQ(b.georef.terrain_h_m, a.georef.terrain_h_m);
  for (const auto& [x, y] : std::array<std::pair<double, double>, 5>{
           {{0.0, 0.0}, {-0.5, -0.5}, {1299.5, 1099.5}, {640.25, 333.75}, {1000.0, 20.0}}}) {
    double la, lo, lb, lob;
    a.georef.toLatLon(x, y, la, lo);
    b.georef.toLatLon(x, y, lb, lob);
    EXPECT_NEAR(lb * c::kRadToDeg, la * c::kRadToDeg, 1e-9) << x << "," << y;
    EXPECT_NEAR(lob * c::kRadToDeg, lo * c::kRadToDeg, 1e-9) << x << "," << y;
  }
  ASSERT_EQ(b.tiles.size(), a.tiles.size());
  for (std::size_t i = 0; i < a.tiles.size(); ++i) {
    const auto &ta = a.tiles[i], &tb = b.tiles[i];
    EXPECT_EQ(tb.tr, ta.tr);
    EXPECT_EQ(tb.tc, ta.tc);
    EXPECT_EQ(tb.valid_fraction, ta.valid_fraction);
    ASSERT_EQ(tb.landmarks.size(), ta.landmarks.size()) << "tile " << i;
    EXPECT_EQ(tb.desc.bytes, ta.desc.bytes) << "tile " << i;
    for (std::size_t k = 0; k < ta.landmarks.size(); ++k) {
      const vision::Landmark &la = ta.landmarks[k], &lb = tb.landmarks[k];
      EXPECT_EQ(lb.x, la.x);
      EXPECT_EQ(lb.y, la.y);
      EXPECT_EQ(lb.size, la.size);
      EXPECT_EQ(lb.angle, la.angle);
      EXPECT_EQ(lb.response, la.response);
      EXPECT_EQ(lb.octave, la.octave);
      EXPECT_NEAR(lb.lat_rad * c::kRadToDeg, la.lat_rad * c::kRadToDeg, 1e-9);
      EXPECT_NEAR(lb.lon_rad * c::kRadToDeg, la.lon_rad * c::kRadToDeg, 1e-9);
      EXPECT_EQ(lb.h_m, la.h_m);
    }
  }
}

// GIVEN a 1300 × 1100 textured image (3 × 3 tiles of 512, the last ones cut)
// with 0.5 m pixels in WGS 84 / UTM zone 15N, written as PNG + world file and
// as a Byte GeoTIFF (EPSG:32615) WHEN build-db runs on each THEN the two
// databases have the same landmarks, keypoints and descriptors exactly, the
// same positions, and the same georeference (to 1e-9 deg).
TEST_F(VisionGeoTiff, UtmGeoTiffBuildsTheDatabaseOfThePngWithItsWorldFile) {
  const int rows = 1100, cols = 1300;
  const vision::GrayImage img = vision::test::fromMat(vision::test::texturedMat(rows, cols, 21));
  const std::array<double, 6> gt{330000.0, 0.5, 0.0, 4320000.0, 0.0, -0.5};  // GDAL: the outer corner
  ASSERT_TRUE(vision::writeImageFile(dir_ + "/ref.png", img));
  std::FILE* f = std::fopen((dir_ + "/ref.pgw").c_str(), "w");
  ASSERT_NE(f, nullptr);
  for (double v : {gt[1], gt[4], gt[2], gt[5], gt[0] + 0.5 * gt[1], gt[3] + 0.5 * gt[5]}) std::fprintf(f, "%.17g\n", v);
  std::fclose(f);
  ASSERT_TRUE(io::writeImageTiff(dir_ + "/ref.tif", cols, rows, {img.px}, gt, "EPSG:32615"));

  BuildDbRequest png;
  png.reference = dir_ + "/ref.png";
  png.out = dir_ + "/png.h5";
  png.utm_zone = 15;
  png.terrain_h_m = 250.0;
  BuildDbRequest tif = png;
  tif.reference = dir_ + "/ref.tif";
  tif.out = dir_ + "/tif.h5";
  tif.utm_zone = 0;  // the GeoTIFF's own CRS
  auto a = buildLandmarkDb(png);
  ASSERT_TRUE(a.ok()) << a.error().message;
  auto b = buildLandmarkDb(tif);
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_GT(a->landmarks, 2000u);
  EXPECT_EQ(b->landmarks, a->landmarks);
  EXPECT_EQ(b->tiles, 9u);
  EXPECT_EQ(b->empty_tiles, a->empty_tiles);
  EXPECT_DOUBLE_EQ(b->gsd_m, a->gsd_m);
  EXPECT_EQ(a->source, "");
  EXPECT_EQ(b->source, "GTiff, WGS 84 / UTM zone 15N (EPSG:32615), grey");
  EXPECT_NE(text(*b).find("            GTiff, WGS 84 / UTM zone 15N (EPSG:32615), grey\n"), std::string::npos)
      << text(*b);

  auto da = vision::readLandmarks(png.out);
  ASSERT_TRUE(da.ok()) << da.error().message;
  auto db = vision::readLandmarks(tif.out);
  ASSERT_TRUE(db.ok()) << db.error().message;
  EXPECT_EQ(db->georef.kind(), vision::GeoKind::kWorldUtm);
  EXPECT_EQ(db->georef.utm_zone, 15);
  EXPECT_TRUE(db->georef.utm_north);
  expectSameDatabase(*da, *db);

  // The same zone given for the GeoTIFF agrees with it; another zone is refused.
  tif.utm_zone = 15;
  EXPECT_TRUE(buildLandmarkDb(tif).ok());
  tif.utm_zone = 14;
  tif.out = dir_ + "/z14.h5";
  auto z = buildLandmarkDb(tif);
  ASSERT_FALSE(z.ok());
  EXPECT_NE(z.error().message.find("UTM zone 14 north was given"), std::string::npos) << z.error().message;
  EXPECT_FALSE(fs::exists(tif.out));
}

}  // namespace
}  // namespace magvis::session
