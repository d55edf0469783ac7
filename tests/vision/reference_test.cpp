// Reference imagery: regions (no data outside), image files with their world
// files beside them, and the errors.
#include "magvis/vision/reference.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "magvis/core/constants.hpp"

namespace magvis::vision {
namespace {

GrayImage ramp(int rows, int cols) {
  GrayImage g(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) g.at(r, c) = static_cast<std::uint8_t>(1 + (r * 17 + c * 3) % 250);
  return g;
}

TEST(InMemoryImagery, RegionIsZeroOutsideTheImage) {
  const InMemoryImagery im(ramp(10, 12), GeoReference::local(geo::Lla{}, 1.0), 4);
  EXPECT_EQ(im.grid().tileRows(), 3);
  EXPECT_EQ(im.grid().tileCols(), 3);
  const GrayImage r = im.region(-2, -3, 6, 20);
  ASSERT_EQ(r.rows, 6);
  ASSERT_EQ(r.cols, 20);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 20; ++x) {
      const int iy = y - 2, ix = x - 3;
      const bool in = iy >= 0 && ix >= 0 && iy < 10 && ix < 12;
      EXPECT_EQ(r.at(y, x), in ? im.image().at(iy, ix) : 0) << y << "," << x;
    }
  const GrayImage far = im.region(100, 100, 3, 3);
  EXPECT_EQ(far.rows, 3);
  for (auto v : far.px) EXPECT_EQ(v, 0);
}

class ImageFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           (std::string("magvis_reference_test_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

TEST_F(ImageFiles, PngWithWorldFileBesideIt) {
  const GrayImage img = ramp(40, 60);
  for (const char* wname : {"ref.pgw", "ref.pngw", "ref.wld"}) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    ASSERT_TRUE(writeImageFile(path("ref.png"), img));
    std::ofstream(path(wname)) << "1e-5\n0\n0\n-1e-5\n-95.5\n39.0\n";
    auto ref = readReferenceImage(path("ref.png"), 0, true, 16);
    ASSERT_TRUE(ref) << ref.error().message;
    const InMemoryImagery& im = **ref;
    EXPECT_EQ(im.image().rows, 40);
    EXPECT_EQ(im.image().cols, 60);
    EXPECT_EQ(im.image().px, img.px);
    EXPECT_EQ(im.grid().tile_px, 16);
    EXPECT_EQ(im.georef().kind(), GeoKind::kWorldLonLat);
    double la = 0.0, lo = 0.0;
    im.georef().toLatLon(10.0, 20.0, la, lo);
    EXPECT_NEAR(la * constants::kRadToDeg, 39.0 - 2e-4, 1e-12) << wname;
    EXPECT_NEAR(lo * constants::kRadToDeg, -95.5 + 1e-4, 1e-12) << wname;
  }
  // In UTM metres when a zone is given.
  std::ofstream(path("ref.pgw")) << "0.5\n0\n0\n-0.5\n300000\n4300000\n";
  auto utm = readReferenceImage(path("ref.png"), 15, true);
  ASSERT_TRUE(utm) << utm.error().message;
  EXPECT_EQ((*utm)->georef().kind(), GeoKind::kWorldUtm);
}

// Found by fuzz_world: a world file in degrees read as UTM metres of zone 15
// (easting -95 m) made GeographicLib throw out of toLatLon, which ended the
// process; it is refused naming the world file, the pixel and the zone.
TEST_F(ImageFiles, UtmWorldFileOutsideTheZoneIsRefused) {
  ASSERT_TRUE(writeImageFile(path("ref.png"), ramp(8, 8)));
  std::ofstream(path("ref.pgw")) << "1e-5\n0\n0\n-1e-5\n-95.0\n39.0\n";
  auto r = readReferenceImage(path("ref.png"), 15, true);
  ASSERT_FALSE(r);
  const std::string& m = r.error().message;
  EXPECT_NE(m.find(path("ref.pgw")), std::string::npos) << m;
  EXPECT_NE(m.find("pixel (0, 0) at (-95, 39) m, outside the range of UTM zone 15 north"), std::string::npos) << m;
  // The same numbers in degrees are a georeference.
  EXPECT_TRUE(readReferenceImage(path("ref.png"), 0, true));
}

TEST_F(ImageFiles, MissingWorldFileListsTheNamesTried) {
  ASSERT_TRUE(writeImageFile(path("lonely.png"), ramp(8, 8)));
  auto r = readReferenceImage(path("lonely.png"));
  ASSERT_FALSE(r);
  const std::string& m = r.error().message;
  EXPECT_NE(m.find(path("lonely.png")), std::string::npos);
  for (const char* n : {"lonely.pgw", "lonely.pngw", "lonely.wld"}) EXPECT_NE(m.find(n), std::string::npos) << m;
}

TEST_F(ImageFiles, UnreadableImagesAreNamed) {
  auto r = readImageFile(path("nothing.png"));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(path("nothing.png")), std::string::npos);
  std::ofstream(path("junk.png")) << "not a png";
  auto j = readImageFile(path("junk.png"));
  ASSERT_FALSE(j);
  EXPECT_NE(j.error().message.find("junk.png"), std::string::npos);
  EXPECT_FALSE(writeImageFile(path("empty.png"), GrayImage()));
}

}  // namespace
}  // namespace magvis::vision
