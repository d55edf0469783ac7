// session/map_tools: `magvis map upward` as a library call. An HDF5 map
// continued to an HDF5 file goes the direct route (the values read into the
// FFT buffer and written from it, no Map in between); it must write what the
// general route (readMap, continueMap, write) writes.
#include "magvis/session/map_tools.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>

#include "magvis/io/map_file.hpp"
#include "magvis/mag/continuation.hpp"

namespace magvis::session {

namespace {

namespace fs = std::filesystem;

class MapTools : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_);
    mag::SyntheticMapOptions o;
    o.extent_north_m = 6000.0;  // 61 × 81 nodes
    o.extent_east_m = 8000.0;
    o.seed = 5;
    auto m = mag::synthesizeMap(o);
    ASSERT_TRUE(m) << m.error().message;
    mag::MapGrid g = m->grid();
    g.mask.assign(g.values_nT.size(), 1);  // an all-valid mask is carried through
    g.info = "test map";
    auto with_mask = mag::Map::create(std::move(g));
    ASSERT_TRUE(with_mask);
    map_ = std::make_unique<mag::Map>(std::move(*with_mask));
    ASSERT_TRUE(io::writeMapH5(in_, *map_));
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string dir_ = (fs::temp_directory_path() / ("magvis_map_tools_" + std::to_string(::getpid()))).string();
  std::string in_ = dir_ + "/in.h5";
  std::unique_ptr<mag::Map> map_;
};

void expectSameMap(const mag::Map& a, const mag::Map& b) {
  const mag::MapGrid &x = a.grid(), &y = b.grid();
  EXPECT_EQ(x.ny, y.ny);
  EXPECT_EQ(x.nx, y.nx);
  EXPECT_DOUBLE_EQ(x.lat0_rad, y.lat0_rad);
  EXPECT_DOUBLE_EQ(x.lon0_rad, y.lon0_rad);
  EXPECT_DOUBLE_EQ(x.dlat_rad, y.dlat_rad);
  EXPECT_DOUBLE_EQ(x.dlon_rad, y.dlon_rad);
  EXPECT_EQ(x.alt_m, y.alt_m);
  EXPECT_EQ(x.mask, y.mask);
  EXPECT_EQ(x.info, y.info);
  EXPECT_EQ(x.values_nT, y.values_nT);  // bit for bit
}

}  // namespace

// GIVEN an HDF5 map with an all-valid mask and an info string
// WHEN it is continued up 400 m to HDF5 (direct route), to a CSV folder
//      (general route) and by continueMap in memory, with 1 and 2 threads
// THEN all three hold the same values bit for bit, the altitude raised by
//      400 m, the mask and the info kept.
TEST_F(MapTools, UpwardToHdf5EqualsTheGeneralRoute) {
  for (int threads : {1, 2}) {
    UpwardRequest r;
    r.in = in_;
    r.dz_m = 400.0;
    r.options.threads = threads;
    r.out = dir_ + "/up.h5";
    int calls = 0;
    auto w = continueMapFile(r, [&](const MapFileWritten& f) {
      ++calls;
      EXPECT_EQ(f.path, r.out);
      EXPECT_DOUBLE_EQ(f.alt_m, map_->grid().alt_m + 400.0);
    });
    ASSERT_TRUE(w) << w.error().message;
    EXPECT_EQ(calls, 1);
    r.out = dir_ + "/up_csv";
    ASSERT_TRUE(continueMapFile(r));

    auto direct = io::readMap(dir_ + "/up.h5");
    auto csv = io::readMap(dir_ + "/up_csv");
    auto base = io::readMap(in_);
    ASSERT_TRUE(direct && csv && base);
    mag::ContinuationOptions o;
    o.threads = threads;
    auto mem = mag::continueMap(*base, 400.0, o);
    ASSERT_TRUE(mem) << mem.error().message;
    expectSameMap(*direct, *mem);
    EXPECT_EQ(csv->grid().values_nT, mem->grid().values_nT);
    EXPECT_EQ(mem->grid().info, "test map");
    EXPECT_DOUBLE_EQ(mem->grid().alt_m, map_->grid().alt_m + 400.0);
  }
}

// A masked cell is refused by the direct route with the general route's words.
TEST_F(MapTools, UpwardRefusesAMaskedCell) {
  mag::MapGrid g = map_->grid();
  g.mask[static_cast<std::size_t>(3 * g.nx + 7)] = 0;
  auto m = mag::Map::create(std::move(g));
  ASSERT_TRUE(m);
  ASSERT_TRUE(io::writeMapH5(in_, *m));
  UpwardRequest r;
  r.in = in_;
  r.out = dir_ + "/up.h5";
  r.dz_m = 100.0;
  auto w = continueMapFile(r);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find(in_ + ": continuation: the map has masked or NaN cells (first at row 3, column 7)"),
            std::string::npos)
      << w.error().message;
  EXPECT_FALSE(fs::exists(r.out));
}

}  // namespace magvis::session
