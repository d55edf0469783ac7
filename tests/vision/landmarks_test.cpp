// Landmark tiles (seed §2.2.2): detectors by name, tiles that neither lose nor
// double features at their edges, world coordinates from the georeference,
// no-data areas, the lazy and the preloaded store.
#include "magvis/vision/landmarks.hpp"

#include <gtest/gtest.h>

#include "vision_fixture.hpp"

namespace magvis::vision {
namespace {

TEST(Detector, NamesRoundTrip) {
  for (DetectorKind k : {DetectorKind::kOrb, DetectorKind::kAkaze, DetectorKind::kSift}) {
    auto r = detectorFromString(toString(k));
    ASSERT_TRUE(r);
    EXPECT_EQ(*r, k);
  }
  EXPECT_EQ(*detectorFromString("ORB"), DetectorKind::kOrb);
  auto bad = detectorFromString("surf");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("surf"), std::string::npos);
}

class LandmarkTiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ref_ = std::make_shared<InMemoryImagery>(test::fromMat(test::texturedMat(kSize, kSize, 21)), test::siteGeoref(),
                                             kTile);
  }
  static void TearDownTestSuite() { ref_.reset(); }
  static constexpr int kSize = 1024, kTile = 256;
  static std::shared_ptr<InMemoryImagery> ref_;
};
std::shared_ptr<InMemoryImagery> LandmarkTiles::ref_;

TEST_F(LandmarkTiles, CoverTileEdgesWithoutDuplicates) {
  const LandmarkStore store(ref_, DetectorOptions{});
  // Distance of a point to the nearest internal tile border line.
  auto edgeDistance = [](double v) {
    double d = 1e9;
    for (int k = 1; k < kSize / kTile; ++k) d = std::min(d, std::abs(v + 0.5 - k * kTile));
    return d;
  };
  int near_edge = 0, interior = 0, total = 0;
  for (int tr = 0; tr < 4; ++tr)
    for (int tc = 0; tc < 4; ++tc) {
      auto t = store.tile(tr, tc);
      ASSERT_TRUE(t);
      EXPECT_EQ(t->tr, tr);
      EXPECT_EQ(t->desc.rows, static_cast<int>(t->landmarks.size()));
      EXPECT_EQ(t->desc.cols, 32);
      EXPECT_EQ(t->desc.bytes.size(), t->landmarks.size() * 32u);
      EXPECT_DOUBLE_EQ(t->valid_fraction, 1.0);
      for (const Landmark& l : t->landmarks) {
        // Each landmark lies in its own tile's core, so no feature is in two tiles.
        ASSERT_GE(l.x, tc * kTile - 0.5);
        ASSERT_LT(l.x, (tc + 1) * kTile - 0.5);
        ASSERT_GE(l.y, tr * kTile - 0.5);
        ASSERT_LT(l.y, (tr + 1) * kTile - 0.5);
        // Away from the image's outer edge, count those within 16 px of an
        // internal tile border and those 48-112 px inside.
        if (l.x < 128 || l.y < 128 || l.x > kSize - 128 || l.y > kSize - 128) continue;
        ++total;
        const double d = std::min(edgeDistance(l.x), edgeDistance(l.y));
        if (d < 16.0) ++near_edge;
        if (d >= 48.0 && d < 112.0) ++interior;
      }
    }
  EXPECT_EQ(store.tilesBuilt(), 16u);
  // The band within 16 px of the internal borders of the central square
  // [128, 896]² covers ~6.5 % of it (4·2·16·768 − overlaps, over 768²); the
  // 48-112 px band ~25 %. Densities must agree within a factor 0.6: without
  // the detection border, ORB would find nothing within 31 px of an edge.
  const double area_edge = 6.0 * 32.0 * 768.0 - 9.0 * 32.0 * 32.0;
  double area_int = 0.0;
  for (double x = 128.5; x < 896.0; x += 1.0)
    for (double y = 128.5; y < 896.0; y += 8.0) {
      const double d = std::min(edgeDistance(x - 0.5), edgeDistance(y - 0.5));
      if (d >= 48.0 && d < 112.0) area_int += 8.0;
    }
  const double dens_edge = near_edge / area_edge, dens_int = interior / area_int;
  EXPECT_GT(total, 2000);
  EXPECT_GT(dens_edge, 0.6 * dens_int) << near_edge << " near edges, " << interior << " inside";
  EXPECT_LT(dens_edge, 1.6 * dens_int);
}

TEST_F(LandmarkTiles, WorldCoordinatesFromTheGeoreference) {
  auto t = buildTile(*ref_, 1, 2, DetectorOptions{});
  ASSERT_GT(t.landmarks.size(), 100u);
  for (const Landmark& l : t.landmarks) {
    double la = 0.0, lo = 0.0;
    ref_->georef().toLatLon(l.x, l.y, la, lo);
    EXPECT_DOUBLE_EQ(l.lat_rad, la);
    EXPECT_DOUBLE_EQ(l.lon_rad, lo);
    EXPECT_DOUBLE_EQ(l.h_m, 300.0);
  }
  EXPECT_EQ(buildTile(*ref_, 4, 0, DetectorOptions{}).landmarks.size(), 0u);  // outside the grid
}

TEST(LandmarkNoData, ZeroPixelsHaveNoLandmarks) {
  // The left 384 columns hold no data.
  cv::Mat m = test::texturedMat(512, 512, 4);
  m(cv::Rect(0, 0, 384, 512)).setTo(0);
  const InMemoryImagery ref(test::fromMat(m), test::siteGeoref(), 256);
  const auto left = buildTile(ref, 0, 0, DetectorOptions{});
  EXPECT_EQ(left.landmarks.size(), 0u);
  EXPECT_DOUBLE_EQ(left.valid_fraction, 0.0);
  const auto right = buildTile(ref, 0, 1, DetectorOptions{});
  EXPECT_NEAR(right.valid_fraction, 0.5, 1e-12);
  ASSERT_GT(right.landmarks.size(), 50u);
  for (const Landmark& l : right.landmarks) EXPECT_GE(l.x, 384.0f);
}

TEST(LandmarkDetectors, AkazeAndSift) {
  const InMemoryImagery ref(test::fromMat(test::texturedMat(256, 256, 5)), test::siteGeoref(), 256);
  DetectorOptions o;
  o.kind = DetectorKind::kAkaze;
  o.tile_features = 300;
  const auto a = buildTile(ref, 0, 0, o);
  EXPECT_GT(a.landmarks.size(), 50u);
  EXPECT_LE(a.landmarks.size(), 300u);
  EXPECT_TRUE(a.desc.binary);
  EXPECT_EQ(a.desc.bytes.size(), a.landmarks.size() * static_cast<std::size_t>(a.desc.cols));
  o.kind = DetectorKind::kSift;
  const auto s = buildTile(ref, 0, 0, o);
  EXPECT_GT(s.landmarks.size(), 50u);
  EXPECT_FALSE(s.desc.binary);
  EXPECT_EQ(s.desc.cols, 128);
  EXPECT_EQ(s.desc.bytes.size(), s.landmarks.size() * 128u * sizeof(float));
}

TEST(LandmarkStoreTest, LazyTilesAreBuiltOnce) {
  auto ref = std::make_shared<InMemoryImagery>(test::fromMat(test::texturedMat(512, 512, 6)), test::siteGeoref(), 256);
  const LandmarkStore store(ref, DetectorOptions{});
  EXPECT_EQ(store.tilesBuilt(), 0u);
  auto a = store.tile(1, 0), b = store.tile(1, 0);
  EXPECT_EQ(a.get(), b.get());
  EXPECT_EQ(store.tilesBuilt(), 1u);
  EXPECT_EQ(store.tile(2, 0), nullptr);
  EXPECT_EQ(store.tile(0, -1), nullptr);
}

TEST(LandmarkStoreTest, PreloadedTilesAndEmptyOnes) {
  const InMemoryImagery ref(test::fromMat(test::texturedMat(512, 512, 7)), test::siteGeoref(), 256);
  auto t = buildTile(ref, 0, 1, DetectorOptions{});
  const std::size_t n = t.landmarks.size();
  const LandmarkStore store(ref.grid(), ref.georef(), DetectorOptions{}, {std::move(t)});
  EXPECT_EQ(store.tilesBuilt(), 1u);
  EXPECT_EQ(store.tile(0, 1)->landmarks.size(), n);
  auto empty = store.tile(1, 1);  // not in the database: empty, not rebuilt
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->landmarks.size(), 0u);
  EXPECT_EQ(empty->tr, 1);
  EXPECT_EQ(store.tile(5, 5), nullptr);
}

}  // namespace
}  // namespace magvis::vision
