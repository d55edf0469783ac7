// Reference orthophotos as GeoTIFF (vision/gdal_imagery.hpp): grey and RGB
// pixels as the PNG of the same picture gives them, windows (no data outside
// the image, alpha and no-data values), the georeference of each CRS kind
// (WGS 84 longitude/latitude, UTM, Web Mercator through PROJ), memory bounded
// by the window on a large image, concurrent reads, and the refusals.
#include "magvis/vision/gdal_imagery.hpp"

#include <gdal.h>  // GDALSetCacheMax64: the memory test fixes GDAL's cache size
#include <gtest/gtest.h>
#include <malloc.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <thread>

#include "magvis/core/constants.hpp"
#include "magvis/io/gdal_raster.hpp"
#include "magvis/vision/vision_files.hpp"
#include "vision/vision_fixture.hpp"

namespace magvis::vision {
namespace {

namespace fs = std::filesystem;
namespace c = magvis::constants;
using Bytes = std::vector<std::uint8_t>;

class GdalImageryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("magvis_gdal_imagery_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// Rows × cols × 3 random colours, the same as an OpenCV BGR picture and as the bands R, G, B.
struct Colour {
  cv::Mat bgr;
  std::vector<Bytes> rgb;
};
Colour randomColour(int rows, int cols, unsigned seed) {
  Colour p;
  p.bgr.create(rows, cols, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(p.bgr, cv::RNG::UNIFORM, 0, 256);
  p.rgb.assign(3, Bytes(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols)));
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < cols; ++k) {
      const cv::Vec3b v = p.bgr.at<cv::Vec3b>(r, k);
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(k);
      p.rgb[0][i] = v[2];
      p.rgb[1][i] = v[1];
      p.rgb[2][i] = v[0];
    }
  return p;
}

void writeWorldFile(const std::string& p, const std::array<double, 6>& wf) {
  std::FILE* f = std::fopen(p.c_str(), "w");
  ASSERT_NE(f, nullptr);
  for (double v : wf) std::fprintf(f, "%.17g\n", v);
  std::fclose(f);
}

// GDAL's geotransform -> the world file's numbers (A, D, B, E, C, F; C, F the top-left pixel's centre).
std::array<double, 6> worldFileOf(const std::array<double, 6>& gt) {
  return {gt[1], gt[4], gt[2], gt[5], gt[0] + 0.5 * gt[1] + 0.5 * gt[2], gt[3] + 0.5 * gt[4] + 0.5 * gt[5]};
}

const std::array<double, 6> kLonLatGt{-95.5, 1e-5, 0.0, 39.0, 0.0, -8e-6};

TEST_F(GdalImageryTest, RgbGeoTiffGivesTheGreyOfTheColourPng) {
  // Every one of the 2^24 colours would do; 300 × 257 random ones cover the
  // rounding (OpenCV's cvtColor differs from the PNG decode on about half).
  const int rows = 300, cols = 257;
  const Colour pic = randomColour(rows, cols, 11);
  ASSERT_TRUE(cv::imwrite(path("c.png"), pic.bgr));
  writeWorldFile(path("c.pgw"), worldFileOf(kLonLatGt));
  ASSERT_TRUE(io::writeImageTiff(path("c.tif"), cols, rows, pic.rgb, kLonLatGt, "EPSG:4326"));
  auto png = readReference(path("c.png"), 64);
  ASSERT_TRUE(png) << png.error().message;
  auto tif = readReference(path("c.tif"), 64);
  ASSERT_TRUE(tif) << tif.error().message;
  EXPECT_NE(dynamic_cast<const GdalImagery*>(tif->get()), nullptr);
  EXPECT_EQ((*tif)->describe(), "GTiff, WGS 84 (EPSG:4326), RGB to grey");
  const GrayImage a = (*png)->region(0, 0, rows, cols), b = (*tif)->region(0, 0, rows, cols);
  EXPECT_EQ(a.px, b.px);
  // And the same with an alpha band of 255 (opaque), windows straddling the edges.
  std::vector<Bytes> rgba = pic.rgb;
  rgba.emplace_back(pic.rgb[0].size(), 255);
  rgba[3][5 * cols + 7] = 0;  // one transparent pixel: no data
  ASSERT_TRUE(io::writeImageTiff(path("a.tif"), cols, rows, rgba, kLonLatGt, "EPSG:4326"));
  auto ta = GdalImagery::open(path("a.tif"), {64});
  ASSERT_TRUE(ta) << ta.error().message;
  EXPECT_EQ((*ta)->layout(), "RGB + alpha");
  const GrayImage w = (*ta)->region(-3, -4, 20, 30);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 30; ++x) {
      const int r = y - 3, k = x - 4;
      const bool in = r >= 0 && k >= 0;
      const std::uint8_t want = !in || (r == 5 && k == 7) ? 0 : a.at(r, k);
      EXPECT_EQ(w.at(y, x), want) << y << "," << x;
    }
  EXPECT_EQ(georeferenceOf((*ta)->info())->kind(), GeoKind::kWorldLonLat);
  EXPECT_TRUE((*ta)->status());
}

TEST_F(GdalImageryTest, GreyWindowsMatchTheImageInMemory) {
  const int rows = 700, cols = 555;
  const GrayImage img = test::fromMat(test::texturedMat(rows, cols, 5));
  Bytes band = img.px;
  band[10 * cols + 20] = 200;  // the no-data value
  ASSERT_TRUE(io::writeImageTiff(path("g.tif"), cols, rows, {band}, kLonLatGt, "EPSG:4326", 200.0));
  auto g = GdalImagery::open(path("g.tif"), {128});
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_EQ((*g)->layout(), "grey");
  EXPECT_EQ((*g)->grid().rows_px, rows);
  EXPECT_EQ((*g)->grid().cols_px, cols);
  EXPECT_EQ((*g)->grid().tile_px, 128);
  GrayImage want = img;
  for (auto& v : want.px)
    if (v == 200) v = 0;
  want.at(10, 20) = 0;
  const InMemoryImagery mem(want, GeoReference::local(geo::Lla{}, 1.0), 128);
  std::mt19937 rng(2);
  std::uniform_int_distribution<int> R(-200, rows + 50), C(-200, cols + 50), S(1, 400);
  std::uint64_t asked = 0;
  for (int i = 0; i < 40; ++i) {
    const int r0 = R(rng), c0 = C(rng), h = S(rng), w = S(rng);
    EXPECT_EQ((*g)->region(r0, c0, h, w).px, mem.region(r0, c0, h, w).px) << r0 << "," << c0 << " " << h << "x" << w;
    const int hr = std::max(0, std::min(r0 + h, rows) - std::max(r0, 0));
    const int wc = std::max(0, std::min(c0 + w, cols) - std::max(c0, 0));
    asked += static_cast<std::uint64_t>(hr) * static_cast<std::uint64_t>(wc);
  }
  // Only the part of each window inside the image is asked of GDAL.
  EXPECT_EQ((*g)->pixelsRead(), asked);
}

TEST_F(GdalImageryTest, ConcurrentWindowsReadAsOneAtATime) {
  const int rows = 600, cols = 800;
  const GrayImage img = test::fromMat(test::texturedMat(rows, cols, 9));
  ASSERT_TRUE(io::writeImageTiff(path("t.tif"), cols, rows, {img.px}, kLonLatGt, "EPSG:4326"));
  auto g = GdalImagery::open(path("t.tif"), {128, 0});  // cache released after every window
  ASSERT_TRUE(g) << g.error().message;
  const InMemoryImagery mem(img, GeoReference::local(geo::Lla{}, 1.0), 128);
  std::vector<int> bad(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      std::mt19937 rng(static_cast<unsigned>(t));
      std::uniform_int_distribution<int> R(-50, rows), C(-50, cols), S(1, 300);
      for (int i = 0; i < 60; ++i) {
        const int r0 = R(rng), c0 = C(rng), h = S(rng), w = S(rng);
        if ((*g)->region(r0, c0, h, w).px != mem.region(r0, c0, h, w).px) ++bad[static_cast<std::size_t>(t)];
        double la = 0.0, lo = 0.0;
        (*g)->georef().toLatLon(c0, r0, la, lo);
      }
    });
  for (auto& th : threads) th.join();
  for (int b : bad) EXPECT_EQ(b, 0);
  EXPECT_TRUE((*g)->status());
}

TEST_F(GdalImageryTest, GeoreferenceOfEachKindOfCrs) {
  const Bytes px(40 * 50, 100);
  // WGS 84 / UTM zone 33S: the zone and hemisphere from the CRS, and the
  // geotransform's corner moved to the pixel centre.
  const std::array<double, 6> utm{500000.0, 0.5, 0.0, 6000000.0, 0.0, -0.5};
  ASSERT_TRUE(io::writeImageTiff(path("u.tif"), 50, 40, {px}, utm, "EPSG:32733"));
  auto u = GdalImagery::open(path("u.tif"));
  ASSERT_TRUE(u) << u.error().message;
  const GeoReference& gu = (*u)->georef();
  ASSERT_EQ(gu.kind(), GeoKind::kWorldUtm);
  EXPECT_EQ(gu.utm_zone, 33);
  EXPECT_FALSE(gu.utm_north);
  EXPECT_EQ(gu.wf, (std::array<double, 6>{0.5, 0.0, 0.0, -0.5, 500000.25, 5999999.75}));
  // The same CRS spelled as a PROJ string, not an EPSG code, is still UTM.
  ASSERT_TRUE(io::writeImageTiff(path("p.tif"), 50, 40, {px}, utm, "+proj=utm +zone=33 +south +datum=WGS84 +units=m"));
  auto p = GdalImagery::open(path("p.tif"));
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ((*p)->georef().kind(), GeoKind::kWorldUtm);
  EXPECT_EQ((*p)->georef().utm_zone, 33);
  // UTM on another datum (ETRS89) goes through PROJ.
  ASSERT_TRUE(io::writeImageTiff(path("e.tif"), 50, 40, {px},
                                 std::array<double, 6>{400000.0, 0.5, 0.0, 5800000.0, 0.0, -0.5}, "EPSG:25832"));
  auto e = GdalImagery::open(path("e.tif"));
  ASSERT_TRUE(e) << e.error().message;
  EXPECT_EQ((*e)->georef().kind(), GeoKind::kCrs);
  // Rotated geotransform in degrees: the full affine, centre convention.
  const std::array<double, 6> rot{10.0, 1e-5, 2e-6, 50.0, 1e-6, -1e-5};
  ASSERT_TRUE(io::writeImageTiff(path("r.tif"), 50, 40, {px}, rot, "EPSG:4326"));
  auto r = GdalImagery::open(path("r.tif"));
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ((*r)->georef().kind(), GeoKind::kWorldLonLat);
  double la = 0.0, lo = 0.0;
  (*r)->georef().toLatLon(-0.5, -0.5, la, lo);  // the outer corner of the top-left pixel
  EXPECT_NEAR(lo * c::kRadToDeg, 10.0, 1e-12);
  EXPECT_NEAR(la * c::kRadToDeg, 50.0, 1e-12);
  (*r)->georef().toLatLon(9.5, 19.5, la, lo);  // the corner (10, 20)
  EXPECT_NEAR(lo * c::kRadToDeg, 10.0 + 10 * 1e-5 + 20 * 2e-6, 1e-12);
  EXPECT_NEAR(la * c::kRadToDeg, 50.0 + 10 * 1e-6 - 20 * 1e-5, 1e-12);
}

TEST_F(GdalImageryTest, WebMercatorThroughProjAgreesWithTheSphericalFormulas) {
  // 0.6 m pixels of EPSG:3857 near 39° N, 95.5° W, 600 × 500 pixels.
  const double R = 6378137.0;
  const std::array<double, 6> gt{-10630000.0, 0.6, 0.0, 4720000.0, 0.0, -0.6};
  const GrayImage img = test::fromMat(test::texturedMat(500, 600, 4));
  ASSERT_TRUE(io::writeImageTiff(path("m.tif"), 600, 500, {img.px}, gt, "EPSG:3857"));
  auto ref = readReference(path("m.tif"), 256, 0, true, 275.0);
  ASSERT_TRUE(ref) << ref.error().message;
  const GeoReference& g = (*ref)->georef();
  ASSERT_EQ(g.kind(), GeoKind::kCrs);
  EXPECT_DOUBLE_EQ(g.terrain_h_m, 275.0);
  EXPECT_NE(g.crs.find("Pseudo-Mercator"), std::string::npos) << g.crs.substr(0, 200);
  double worst_deg = 0.0, worst_px = 0.0;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{
           {0.0, 0.0}, {-0.5, -0.5}, {599.5, 499.5}, {123.25, 401.75}, {300.0, 250.0}, {-2000.0, 8000.0}}) {
    double la = 0.0, lo = 0.0;
    g.toLatLon(x, y, la, lo);
    const double X = gt[0] + (x + 0.5) * gt[1], Y = gt[3] + (y + 0.5) * gt[5];
    const double lon = X / R * c::kRadToDeg, lat = std::atan(std::sinh(Y / R)) * c::kRadToDeg;
    worst_deg = std::max({worst_deg, std::abs(la * c::kRadToDeg - lat), std::abs(lo * c::kRadToDeg - lon)});
    const Vec2 back = g.toPixel(la, lo);
    worst_px = std::max({worst_px, std::abs(back.x() - x), std::abs(back.y() - y)});
  }
  EXPECT_LT(worst_deg, 1e-9);
  EXPECT_LT(worst_px, 1e-6);
  // The ground sample distance: Mercator's 0.6 m shrunk by cos(latitude).
  double la = 0.0, lo = 0.0;
  g.toLatLon(300.0, 250.0, la, lo);
  EXPECT_NEAR(g.gsdAt(300.0, 250.0), 0.6 * std::cos(la), 0.6 * std::cos(la) * 5e-3);
  // Landmarks placed through PROJ, through the landmark database and back.
  LandmarkDatabase db;
  db.grid = (*ref)->grid();
  db.georef = g;
  db.source = path("m.tif");
  db.tiles.push_back(buildTile(**ref, 1, 1, db.detector));
  ASSERT_GT(db.tiles[0].landmarks.size(), 100u);
  for (const Landmark& l : db.tiles[0].landmarks) {
    double lat = 0.0, lon = 0.0;
    g.toLatLon(l.x, l.y, lat, lon);
    ASSERT_EQ(l.lat_rad, lat);
    ASSERT_EQ(l.lon_rad, lon);
  }
  ASSERT_TRUE(writeLandmarks(path("m.h5"), db));
  auto back = readLandmarks(path("m.h5"));
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->georef.kind(), GeoKind::kCrs);
  EXPECT_EQ(back->georef.crs, g.crs);
  EXPECT_EQ(back->georef.wf, g.wf);
  EXPECT_DOUBLE_EQ(back->georef.terrain_h_m, 275.0);
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{0.0, 0.0}, {599.0, 499.0}, {77.7, 333.3}}) {
    double a1, o1, a2, o2;
    g.toLatLon(x, y, a1, o1);
    back->georef.toLatLon(x, y, a2, o2);
    EXPECT_EQ(a1, a2);
    EXPECT_EQ(o1, o2);
  }
  ASSERT_EQ(back->tiles.size(), 1u);
  ASSERT_EQ(back->tiles[0].landmarks.size(), db.tiles[0].landmarks.size());
  for (std::size_t k = 0; k < db.tiles[0].landmarks.size(); ++k) {
    EXPECT_NEAR(back->tiles[0].landmarks[k].lat_rad, db.tiles[0].landmarks[k].lat_rad, 1e-15);
    EXPECT_NEAR(back->tiles[0].landmarks[k].lon_rad, db.tiles[0].landmarks[k].lon_rad, 1e-15);
  }
}

long peakRssKb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

// Returns freed memory to the system and restarts the peak (Linux clear_refs 5).
bool resetPeakRss() {
  malloc_trim(0);
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  f.close();
  return static_cast<bool>(f);
}

TEST_F(GdalImageryTest, WindowReadsOfALargeImageNeverHoldItWhole) {
#ifdef __SANITIZE_ADDRESS__
  GTEST_SKIP() << "the resident size means nothing under AddressSanitizer (freed memory is held in quarantine)";
#endif
  // 8000 × 8000 grey pixels (64 MB; ~0.5 MB deflated), read as build-db
  // reads it: 512-pixel tiles with a 32-pixel border, row by row.
  GDALSetCacheMax64(256LL << 20);  // room for the whole image, unless released
  const int n = 8000;
  auto value = [](int r, int k) { return static_cast<std::uint8_t>(1 + ((r >> 4) * 7 + (k >> 4) * 3) % 250); };
  {
    Bytes px(static_cast<std::size_t>(n) * n);
    for (int r = 0; r < n; ++r)
      for (int k = 0; k < n; ++k) px[static_cast<std::size_t>(r) * n + static_cast<std::size_t>(k)] = value(r, k);
    ASSERT_TRUE(io::writeImageTiff(path("big.tif"), n, n, {px}, std::array<double, 6>{500000, 0.5, 0, 4300000, 0, -0.5},
                                   "EPSG:32615"));
  }
  const auto file_bytes = fs::file_size(path("big.tif"));
  EXPECT_LT(file_bytes, 4u << 20);
  auto readAll = [&](std::int64_t cache_bytes, long& growth_kb) {
    auto g = GdalImagery::open(path("big.tif"), {512, cache_bytes});
    ASSERT_TRUE(g) << g.error().message;
    const TileGrid grid = (*g)->grid();
    ASSERT_TRUE(resetPeakRss()) << "cannot reset the peak resident size (/proc/self/clear_refs)";
    const long before = peakRssKb();
    int wrong = 0;
    for (int tr = 0; tr < grid.tileRows(); ++tr)
      for (int tc = 0; tc < grid.tileCols(); ++tc) {
        const int r0 = tr * 512 - 32, c0 = tc * 512 - 32;
        const GrayImage w = (*g)->region(r0, c0, 576, 576);
        for (int y = 0; y < 576; y += 7)
          for (int x = 0; x < 576; x += 5) {
            const int r = r0 + y, k = c0 + x;
            const std::uint8_t want = r >= 0 && k >= 0 && r < n && k < n ? value(r, k) : 0;
            wrong += w.at(y, x) != want;
          }
      }
    EXPECT_EQ(wrong, 0);
    EXPECT_TRUE((*g)->status());
    growth_kb = peakRssKb() - before;
  };
  long bounded = 0, unbounded = 0;
  readAll(8LL << 20, bounded);  // GDAL's cache released beyond 8 MB
  readAll(-1, unbounded);       // never released: GDAL keeps every block
  std::printf("%d x %d pixels (%.2f MB in the file); peak resident growth over all windows: %.1f MB with the 8 MB "
              "cache bound, %.1f MB without\n",
              n, n, static_cast<double>(file_bytes) / 1048576.0, static_cast<double>(bounded) / 1024.0,
              static_cast<double>(unbounded) / 1024.0);
  RecordProperty("peak_growth_kb_bounded", static_cast<int>(bounded));
  RecordProperty("peak_growth_kb_unbounded", static_cast<int>(unbounded));
  EXPECT_LT(bounded, 20 * 1024);    // the 8 MB + a window's blocks + the window, against the image's 64 MB
  EXPECT_GT(unbounded, 48 * 1024);  // the measure sees an image held whole
}

TEST_F(GdalImageryTest, Refusals) {
  const Bytes px(30 * 20, 50);
  // A TIFF without georeference and without a world file.
  ASSERT_TRUE(io::writeImageTiff(path("plain.tif"), 30, 20, {px}, std::nullopt, ""));
  auto plain = readReference(path("plain.tif"));
  ASSERT_FALSE(plain);
  EXPECT_NE(plain.error().message.find("no world file beside the image"), std::string::npos) << plain.error().message;
  EXPECT_NE(plain.error().message.find("nor does the TIFF carry a georeference of its own"), std::string::npos)
      << plain.error().message;
  EXPECT_FALSE(GdalImagery::open(path("plain.tif")));
  // ... with a world file beside it, it is read as before (in degrees, or in UTM metres with a zone).
  writeWorldFile(path("plain.tfw"), worldFileOf(kLonLatGt));
  auto wf = readReference(path("plain.tif"));
  ASSERT_TRUE(wf) << wf.error().message;
  EXPECT_EQ(dynamic_cast<const GdalImagery*>(wf->get()), nullptr);
  EXPECT_EQ((*wf)->georef().kind(), GeoKind::kWorldLonLat);
  // 16-bit pixels are refused, naming the type and the way out.
  const std::vector<std::uint16_t> deep(30 * 20, 4000);
  ASSERT_TRUE(io::writeImageTiff(path("deep.tif"), 30, 20, std::vector<std::vector<std::uint16_t>>{deep}, kLonLatGt,
                                 "EPSG:4326"));
  auto d = readReference(path("deep.tif"));
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("deep.tif: band 1 is UInt16; reference orthophotos must be 8-bit (Byte)"),
            std::string::npos)
      << d.error().message;
  EXPECT_NE(d.error().message.find("gdal_translate -ot Byte -scale"), std::string::npos);
  // A UTM zone given for a GeoTIFF in another CRS.
  ASSERT_TRUE(io::writeImageTiff(path("u15.tif"), 30, 20, {px}, std::array<double, 6>{300000, 1, 0, 4300000, 0, -1},
                                 "EPSG:32615"));
  auto z = readReference(path("u15.tif"), 512, 33, true);
  ASSERT_FALSE(z);
  EXPECT_NE(z.error().message.find("UTM zone 33 north was given"), std::string::npos) << z.error().message;
  EXPECT_NE(z.error().message.find("WGS 84 / UTM zone 15N (EPSG:32615)"), std::string::npos) << z.error().message;
  EXPECT_FALSE(readReference(path("u15.tif"), 512, 15, false));  // the hemisphere too
  EXPECT_TRUE(readReference(path("u15.tif"), 512, 15, true));    // agreeing: fine
  // Two bands: grey and alpha.
  ASSERT_TRUE(io::writeImageTiff(path("two.tif"), 30, 20, {px, px}, kLonLatGt, "EPSG:4326"));
  auto two = GdalImagery::open(path("two.tif"));
  ASSERT_TRUE(two) << two.error().message;  // grey + alpha, as written
  EXPECT_EQ((*two)->layout(), "grey + alpha");
}

}  // namespace
}  // namespace magvis::vision
