// The landmark database and the HDF5 reference image: written and read back
// exactly; bad files refused with the file and dataset named.
#include "magvis/vision/vision_files.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <random>

#include "magvis/core/constants.hpp"
#include "magvis/io/h5.hpp"

namespace magvis::vision {

using io::H5Array;
using io::H5Bytes;
using io::H5File;
namespace {

namespace fs = std::filesystem;
namespace c = magvis::constants;

std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / ("magvis_vf_" + std::to_string(::getpid()) + "_" + name)).string();
}

LandmarkDatabase sampleDb(bool binary) {
  LandmarkDatabase db;
  db.grid = vision::TileGrid{1000, 1500, 512};
  db.georef = vision::GeoReference::local(geo::Lla{39.0 * c::kDegToRad, -95.5 * c::kDegToRad, 0.0}, 1.25);
  db.georef.terrain_h_m = 212.5;
  db.detector.kind = binary ? vision::DetectorKind::kOrb : vision::DetectorKind::kSift;
  db.detector.tile_features = 1234;
  db.source = "ref.png";
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int tr = 0; tr < 2; ++tr)
    for (int tc = 0; tc < 3; ++tc) {
      vision::LandmarkTile t;
      t.tr = tr;
      t.tc = tc;
      t.kind = db.detector.kind;
      t.valid_fraction = 0.25 * (tc + 1);
      const int n = tr == 1 && tc == 1 ? 0 : 5 + 3 * tc;  // one empty tile
      t.desc.binary = binary;
      t.desc.rows = n;
      t.desc.cols = binary ? 32 : 128;
      for (int i = 0; i < n; ++i) {
        vision::Landmark l;
        l.x = static_cast<float>(tc * 512 + 511 * u(rng));
        l.y = static_cast<float>(tr * 512 + 511 * u(rng));
        l.size = 31.0f;
        l.angle = static_cast<float>(360 * u(rng));
        l.response = static_cast<float>(u(rng));
        l.octave = i % 8;
        db.georef.toLatLon(l.x, l.y, l.lat_rad, l.lon_rad);
        l.h_m = 212.5;
        t.landmarks.push_back(l);
        if (binary) {
          for (int k = 0; k < 32; ++k) t.desc.bytes.push_back(static_cast<std::uint8_t>(rng() & 0xFF));
        } else {
          for (int k = 0; k < 128; ++k) {
            const float v = static_cast<float>(255.0 * u(rng));
            const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
            t.desc.bytes.insert(t.desc.bytes.end(), p, p + sizeof(float));
          }
        }
      }
      db.tiles.push_back(std::move(t));
    }
  return db;
}

void expectSame(const LandmarkDatabase& a, const LandmarkDatabase& b) {
  EXPECT_EQ(b.grid.rows_px, a.grid.rows_px);
  EXPECT_EQ(b.grid.cols_px, a.grid.cols_px);
  EXPECT_EQ(b.grid.tile_px, a.grid.tile_px);
  EXPECT_EQ(b.detector.kind, a.detector.kind);
  EXPECT_EQ(b.detector.tile_features, a.detector.tile_features);
  EXPECT_EQ(b.source, a.source);
  EXPECT_EQ(b.georef.kind(), a.georef.kind());
  EXPECT_DOUBLE_EQ(b.georef.terrain_h_m, a.georef.terrain_h_m);
  double la, lo, lb, lob;
  a.georef.toLatLon(700.0, 300.0, la, lo);
  b.georef.toLatLon(700.0, 300.0, lb, lob);
  EXPECT_NEAR(lb, la, 1e-15);
  EXPECT_NEAR(lob, lo, 1e-15);
  ASSERT_EQ(b.tiles.size(), a.tiles.size());
  for (std::size_t i = 0; i < a.tiles.size(); ++i) {
    const auto &ta = a.tiles[i], &tb = b.tiles[i];
    EXPECT_EQ(tb.tr, ta.tr);
    EXPECT_EQ(tb.tc, ta.tc);
    EXPECT_DOUBLE_EQ(tb.valid_fraction, ta.valid_fraction);
    ASSERT_EQ(tb.landmarks.size(), ta.landmarks.size());
    EXPECT_EQ(tb.desc.rows, ta.desc.rows);
    EXPECT_EQ(tb.desc.binary, ta.desc.binary);
    EXPECT_EQ(tb.desc.bytes, ta.desc.bytes);  // bit for bit, floats included
    for (std::size_t k = 0; k < ta.landmarks.size(); ++k) {
      EXPECT_EQ(tb.landmarks[k].x, ta.landmarks[k].x);
      EXPECT_EQ(tb.landmarks[k].y, ta.landmarks[k].y);
      EXPECT_EQ(tb.landmarks[k].octave, ta.landmarks[k].octave);
      EXPECT_NEAR(tb.landmarks[k].lat_rad, ta.landmarks[k].lat_rad, 1e-15);  // stored in degrees
      EXPECT_NEAR(tb.landmarks[k].lon_rad, ta.landmarks[k].lon_rad, 1e-15);
    }
  }
}

TEST(LandmarkFile, OrbDatabaseRoundTrips) {
  const LandmarkDatabase db = sampleDb(true);
  const std::string p = tmp("orb.h5");
  ASSERT_TRUE(writeLandmarks(p, db));
  auto back = readLandmarks(p);
  ASSERT_TRUE(back) << back.error().message;
  expectSame(db, *back);
  fs::remove(p);
}

TEST(LandmarkFile, SiftDatabaseRoundTrips) {
  const LandmarkDatabase db = sampleDb(false);
  const std::string p = tmp("sift.h5");
  ASSERT_TRUE(writeLandmarks(p, db));
  auto back = readLandmarks(p);
  ASSERT_TRUE(back) << back.error().message;
  expectSame(db, *back);
  fs::remove(p);
}

TEST(LandmarkFile, CrsGeoreferenceRoundTrips) {
  // A world file in Web Mercator metres (kCrs), the CRS as WKT.
  LandmarkDatabase db = sampleDb(true);
  const char* wkt =
      "PROJCS[\"WGS 84 / Pseudo-Mercator\",GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,"
      "298.257223563]],PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],PROJECTION[\"Mercator_1SP\"],"
      "PARAMETER[\"central_meridian\",0],PARAMETER[\"scale_factor\",1],PARAMETER[\"false_easting\",0],"
      "PARAMETER[\"false_northing\",0],UNIT[\"metre\",1],EXTENSION[\"PROJ4\",\"+proj=merc +a=6378137 +b=6378137 "
      "+lat_ts=0 +lon_0=0 +x_0=0 +y_0=0 +k=1 +units=m +nadgrids=@null +wktext +no_defs\"],AUTHORITY[\"EPSG\",\"3857\"]]";
  auto g = vision::GeoReference::worldCrs({0.6, 0.0, 0.0, -0.6, -10630000.3, 4719999.7}, wkt);
  ASSERT_TRUE(g) << g.error().message;
  db.georef = *g;
  db.georef.terrain_h_m = 212.5;
  const std::string p = tmp("crs.h5");
  ASSERT_TRUE(writeLandmarks(p, db));
  auto back = readLandmarks(p);
  ASSERT_TRUE(back) << back.error().message;
  expectSame(db, *back);
  EXPECT_EQ(back->georef.crs, wkt);
  EXPECT_EQ(back->georef.wf, db.georef.wf);
  db.georef.crs = "not a CRS";  // a file from elsewhere
  ASSERT_TRUE(writeLandmarks(p, db));
  auto bad = readLandmarks(p);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("the CRS 'not a CRS' is not one GDAL knows"), std::string::npos)
      << bad.error().message;
  fs::remove(p);
}

TEST(LandmarkFile, RefusesOtherFilesNamingThem) {
  const std::string p = tmp("other.h5");
  {
    auto f = H5File::open(p, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("/x", H5Array{{1}, {1.0}}));
  }
  auto r = readLandmarks(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(p), std::string::npos);
  EXPECT_NE(r.error().message.find("not a magvis landmark database"), std::string::npos);
  // A tile outside its grid.
  LandmarkDatabase db = sampleDb(true);
  db.tiles[0].tr = 7;
  ASSERT_TRUE(writeLandmarks(p, db));
  r = readLandmarks(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("tile (7, 0) is outside the 2 x 3 grid"), std::string::npos) << r.error().message;
  // Landmarks and descriptors that do not agree are refused when writing.
  db = sampleDb(true);
  db.tiles[1].desc.rows = 1;
  auto w = writeLandmarks(p, db);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("descriptors"), std::string::npos);
  fs::remove(p);
}

// The reference's pixels stored beside the landmarks (build-db), read back
// window by window: every pixel as it was, 0 outside the image, the DEM kept.
TEST(LandmarkFile, PixelsRoundTripWindowByWindow) {
  LandmarkDatabase db = sampleDb(true);
  db.grid = vision::TileGrid{1000, 1500, 512};  // tiles cut by the image at the bottom and the right
  db.georef.dem_rows = 3;
  db.georef.dem_cols = 4;
  db.georef.dem_step = 500;
  db.georef.dem_h_m = {200, 210, 220, 230, 240, 250, 260, 270, 280, 290, 300, 310};
  vision::GrayImage img(db.grid.rows_px, db.grid.cols_px);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.px[static_cast<std::size_t>(y) * img.cols + x] = static_cast<std::uint8_t>((x * 31 + y * 17 + x * y) & 0xFF);
  const vision::InMemoryImagery source(img, db.georef, db.grid.tile_px);
  const std::string p = tmp("pixels.h5");
  ASSERT_TRUE(writeLandmarks(p, db, &source));
  auto back = readLandmarks(p);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(back->has_pixels);
  expectSame(db, *back);
  auto px = readLandmarkPixels(p, *back);
  ASSERT_TRUE(px) << px.error().message;
  EXPECT_EQ((*px)->grid().rows_px, 1000);
  EXPECT_EQ((*px)->grid().cols_px, 1500);
  EXPECT_EQ((*px)->region(0, 0, 1000, 1500).px, img.px);
  // Windows across tile edges and over the image's edges.
  for (auto [r0, c0, rows, cols] :
       {std::array<int, 4>{500, 1000, 30, 40}, {-20, -30, 50, 60}, {980, 1490, 40, 30}, {2000, 0, 10, 10}}) {
    EXPECT_EQ((*px)->region(r0, c0, rows, cols).px, source.region(r0, c0, rows, cols).px)
        << r0 << ", " << c0 << " " << rows << " x " << cols;
  }
  EXPECT_TRUE((*px)->status());
  EXPECT_NEAR((*px)->georef().heightAt(750.0, 250.0), db.georef.heightAt(750.0, 250.0), 1e-4);
  EXPECT_NEAR((*px)->georef().heightAt(750.0, 250.0), 235.0, 1e-4);  // bilinear between 210, 220, 250, 260
  EXPECT_NE((*px)->describe().find(p), std::string::npos);
  px = Error{"closed"};  // the file is closed before it is written again
  // Without pixels: none, and asking for them says why.
  ASSERT_TRUE(writeLandmarks(p, db));
  back = readLandmarks(p);
  ASSERT_TRUE(back);
  EXPECT_FALSE(back->has_pixels);
  auto none = readLandmarkPixels(p, *back);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("holds no reference pixels"), std::string::npos) << none.error().message;
  // Pixels of another size are refused when writing ...
  const vision::InMemoryImagery small(vision::GrayImage(999, 1500), db.georef, 512);
  auto w = writeLandmarks(p, db, &small);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("the pixels are 1500 x 999, the database's reference 1500 x 1000"),
            std::string::npos)
      << w.error().message;
  // ... and when reading a file from elsewhere.
  ASSERT_TRUE(writeLandmarks(p, db));
  {
    auto f = H5File::open(p, H5File::Mode::kReadWrite);
    ASSERT_TRUE(f) << f.error().message;
    ASSERT_TRUE(f->writeBytes("/image", H5Bytes{{10, 20}, std::vector<std::uint8_t>(200, 7)}));
  }
  auto bad = readLandmarks(p);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("dataset '/image' is 10 x 20, the reference 1000 x 1500"), std::string::npos)
      << bad.error().message;
  fs::remove(p);
}

TEST(ReferenceH5, RoundTripsPixelsAndGeoreference) {
  vision::GrayImage img(37, 53);
  for (std::size_t i = 0; i < img.px.size(); ++i) img.px[i] = static_cast<std::uint8_t>((i * 7919u) & 0xFF);
  vision::GeoReference g = vision::GeoReference::local(geo::Lla{39.1 * c::kDegToRad, -95.4 * c::kDegToRad, 0.0}, 0.5);
  g.terrain_h_m = 280.0;
  const std::string p = tmp("ref.h5");
  ASSERT_TRUE(writeReferenceH5(p, img, g));
  auto back = readReference(p, 16);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ((*back)->region(0, 0, 37, 53).px, img.px);
  EXPECT_EQ((*back)->grid().tile_px, 16);
  EXPECT_EQ((*back)->grid().tileRows(), 3);
  EXPECT_EQ((*back)->grid().tileCols(), 4);
  EXPECT_DOUBLE_EQ((*back)->georef().terrain_h_m, 280.0);
  const Vec2 px = (*back)->georef().toPixel(39.1 * c::kDegToRad - 1e-5, -95.4 * c::kDegToRad + 1e-5);
  const Vec2 want = g.toPixel(39.1 * c::kDegToRad - 1e-5, -95.4 * c::kDegToRad + 1e-5);
  EXPECT_NEAR(px.x(), want.x(), 1e-9);
  EXPECT_NEAR(px.y(), want.y(), 1e-9);
  fs::remove(p);
}

TEST(ReferenceH5, RefusesABadGroundSampleDistance) {
  vision::GrayImage img(4, 4);
  vision::GeoReference g = vision::GeoReference::local(geo::Lla{0.68, -1.66, 0.0}, 1.0);
  const std::string p = tmp("badref.h5");
  ASSERT_TRUE(writeReferenceH5(p, img, g));
  {
    // Rewrite gsd_m as -2 (a file from elsewhere).
    auto f = H5File::open(p, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->writeString("/format", "magvis reference 1"));
    ASSERT_TRUE(f->writeBytes("/image", H5Bytes{{4, 4}, std::vector<std::uint8_t>(16, 9)}));
    ASSERT_TRUE(f->writeString("/reference/kind", "local"));
    ASSERT_TRUE(f->write("/reference/origin_lat_deg", H5Array{{}, {39.0}}));
    ASSERT_TRUE(f->write("/reference/origin_lon_deg", H5Array{{}, {-95.0}}));
    ASSERT_TRUE(f->write("/reference/gsd_m", H5Array{{}, {-2.0}}));
  }
  auto r = readReference(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("/reference/gsd_m' = -2"), std::string::npos) << r.error().message;
  fs::remove(p);
}

}  // namespace
}  // namespace magvis::vision
