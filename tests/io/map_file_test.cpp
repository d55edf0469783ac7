#include "magvis/io/map_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <unistd.h>

#include "magvis/core/constants.hpp"
#include "magvis/io/h5.hpp"

#include <matio.h>

namespace magvis::io {

namespace c = magvis::constants;
namespace fs = std::filesystem;

class MapFileTest : public ::testing::Test {
 protected:
  fs::path dir_ = fs::temp_directory_path() / ("magvis_map_file_test_" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir_); }
  void TearDown() override { fs::remove_all(dir_); }

  static mag::Map sample(int ny, int nx, bool with_mask) {
    mag::MapGrid g;
    g.lat0_rad = 39.0 * c::kDegToRad;
    g.lon0_rad = -95.5 * c::kDegToRad;
    g.dlat_rad = 0.01 * c::kDegToRad;
    g.dlon_rad = 0.02 * c::kDegToRad;
    g.ny = ny;
    g.nx = nx;
    g.alt_m = 305.0;
    for (int i = 0; i < ny; ++i)
      for (int j = 0; j < nx; ++j) g.values_nT.push_back(10.0 * i + j + 0.25);
    if (with_mask) {
      g.mask.assign(static_cast<std::size_t>(ny * nx), 1);
      g.mask[1] = 0;
    }
    g.info = "test map";
    return *mag::Map::create(g);
  }

  static void expectSame(const mag::Map& a, const mag::Map& b) {
    ASSERT_EQ(a.grid().ny, b.grid().ny);
    ASSERT_EQ(a.grid().nx, b.grid().nx);
    EXPECT_NEAR(a.grid().lat0_rad, b.grid().lat0_rad, 1e-15);
    EXPECT_NEAR(a.grid().lon0_rad, b.grid().lon0_rad, 1e-15);
    EXPECT_NEAR(a.grid().dlat_rad, b.grid().dlat_rad, 1e-15);
    EXPECT_NEAR(a.grid().dlon_rad, b.grid().dlon_rad, 1e-15);
    EXPECT_EQ(a.grid().values_nT, b.grid().values_nT);
    EXPECT_EQ(a.grid().mask, b.grid().mask);
    EXPECT_DOUBLE_EQ(a.grid().alt_m, b.grid().alt_m);
  }
};

TEST_F(MapFileTest, H5RoundTripRectangularAndSquare) {
  for (auto [ny, nx, mask] : {std::tuple{4, 7, false}, std::tuple{5, 5, true}}) {
    const mag::Map m = sample(ny, nx, mask);
    const std::string p = (dir_ / "m.h5").string();
    ASSERT_TRUE(writeMapH5(p, m).ok());
    auto r = readMapH5(p);
    ASSERT_TRUE(r) << r.error().message;
    expectSame(m, *r);
    EXPECT_EQ(r->grid().info, "test map");
  }
}

// A file as Julia writes it: HDF5 dims (nx, ny), no layout attribute.
TEST_F(MapFileTest, JuliaColumnMajorFilesAreTransposed) {
  for (int n : {6, 3}) {  // rectangular 3×6 and square 3×3
    const int ny = 3, nx = n;
    const mag::Map m = sample(ny, nx, false);
    const std::string p = (dir_ / "julia.h5").string();
    {
      auto f = H5File::open(p, H5File::Mode::kTruncate);
      ASSERT_TRUE(f);
      std::vector<double> t(m.grid().values_nT.size());
      for (int i = 0; i < ny; ++i)
        for (int j = 0; j < nx; ++j) t[static_cast<std::size_t>(j * ny + i)] = m.value(i, j);
      ASSERT_TRUE(f->write("map", H5Array{{static_cast<std::size_t>(nx), static_cast<std::size_t>(ny)}, t}).ok());
      std::vector<double> xx, yy;
      for (int j = 0; j < nx; ++j) xx.push_back(-95.5 + 0.02 * j);
      for (int i = 0; i < ny; ++i) yy.push_back(39.0 + 0.01 * i);
      ASSERT_TRUE(f->write("xx", H5Array{{xx.size()}, xx}).ok());
      ASSERT_TRUE(f->write("yy", H5Array{{yy.size()}, yy}).ok());
      ASSERT_TRUE(f->write("alt", H5Array{{}, {305.0}}).ok());
    }
    auto r = readMapH5(p);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->grid().values_nT, m.grid().values_nT) << "nx = " << nx;
  }
}

TEST_F(MapFileTest, H5ErrorsNameFileAndField) {
  const std::string p = (dir_ / "bad.h5").string();
  auto write = [&](std::vector<double> xx, std::vector<std::size_t> dims) {
    auto f = H5File::open(p, H5File::Mode::kTruncate);
    std::vector<double> v(dims[0] * dims[1], 1.0);
    (void)f->write("map", H5Array{dims, v});
    (void)f->write("xx", H5Array{{xx.size()}, xx});
    (void)f->write("yy", H5Array{{3}, {1.0, 2.0, 3.0}});
    (void)f->write("alt", H5Array{{}, {100.0}});
  };
  write({10.0, 10.5, 11.2, 11.5}, {3, 4});
  auto r = readMapH5(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(p + ": dataset 'xx' is not uniform"), std::string::npos) << r.error().message;
  write({10.0, 10.5, 11.0, 11.5}, {3, 5});
  r = readMapH5(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("dataset 'map' has dims (3, 5)"), std::string::npos) << r.error().message;
  write({11.5, 11.0, 10.5, 10.0}, {3, 4});
  r = readMapH5(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not ascending"), std::string::npos);
  EXPECT_FALSE(readMapH5((dir_ / "missing.h5").string()));
}

TEST_F(MapFileTest, CsvRoundTripAndErrors) {
  const mag::Map m = sample(4, 6, true);
  const std::string folder = (dir_ / "csvmap").string();
  ASSERT_TRUE(writeMapCsv(folder, m).ok());
  auto r = readMap(folder);  // a folder dispatches to CSV
  ASSERT_TRUE(r) << r.error().message;
  expectSame(m, *r);

  std::ofstream(dir_ / "csvmap" / "map.csv", std::ios::app) << "1,2,3,4,5,6\n";
  r = readMapCsv(folder);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("map.csv: 5 rows, but yy.csv has 4 values"), std::string::npos);
  std::ofstream(dir_ / "csvmap" / "alt.csv") << "300,abc\n";
  r = readMapCsv(folder);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("alt.csv: line 1, column 2: 'abc' is not a number"), std::string::npos);
}

// GIVEN a CSV map folder whose files start with a UTF-8 byte order mark (as
// spreadsheet exports write them) THEN it reads as the same map without it.
TEST_F(MapFileTest, CsvFilesWithAUtf8ByteOrderMarkRead) {
  const mag::Map m = sample(3, 4, false);
  const fs::path folder = dir_ / "bommap";
  ASSERT_TRUE(writeMapCsv(folder.string(), m).ok());
  for (const char* name : {"xx.csv", "yy.csv", "alt.csv", "map.csv"}) {
    std::ifstream in(folder / name, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    in.close();
    std::ofstream(folder / name, std::ios::binary) << "\xEF\xBB\xBF" << text;
  }
  auto r = readMapCsv(folder.string());
  ASSERT_TRUE(r) << r.error().message;
  expectSame(m, *r);
}

}  // namespace magvis::io

namespace magvis::io {

// MATLAB v5 maps: magvis's own written and read back (through readMap, which
// tells the format by the header), MagNav.jl's struct map_data with a
// column-major map written here with matio, and a map of the wrong shape.
TEST_F(MapFileTest, MatRoundTripMagnavStructAndErrors) {
  for (auto [ny, nx, mask] : {std::tuple{4, 7, false}, std::tuple{5, 5, true}}) {
    const mag::Map m = sample(ny, nx, mask);
    const std::string p = (dir_ / "m.mat").string();
    ASSERT_TRUE(writeMapMat(p, m).ok());
    auto r = readMap(p);
    ASSERT_TRUE(r) << r.error().message;
    expectSame(m, *r);
  }
  // map_data.map (3 × 2, MATLAB column-major), xx, yy, alt.
  const std::string p = (dir_ / "magnav.mat").string();
  {
    mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT5);
    ASSERT_NE(mat, nullptr);
    double map[6] = {1.0, 2.0, 3.0, 10.0, 20.0, 30.0};  // columns: x0 = (1, 2, 3), x1 = (10, 20, 30)
    double xx[2] = {-95.5, -95.48}, yy[3] = {39.0, 39.01, 39.02}, alt = 305.0;
    std::size_t dm[2] = {3, 2}, dx[2] = {2, 1}, dy[2] = {3, 1}, d1[2] = {1, 1};
    const char* fields[] = {"map", "xx", "yy", "alt"};
    matvar_t* s = Mat_VarCreateStruct("map_data", 2, d1, fields, 4);
    Mat_VarSetStructFieldByName(s, "map", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dm, map, 0));
    Mat_VarSetStructFieldByName(s, "xx", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dx, xx, 0));
    Mat_VarSetStructFieldByName(s, "yy", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dy, yy, 0));
    Mat_VarSetStructFieldByName(s, "alt", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d1, &alt, 0));
    ASSERT_EQ(Mat_VarWrite(mat, s, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(s);
    Mat_Close(mat);
  }
  auto r = readMap(p);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->grid().ny, 3);
  EXPECT_EQ(r->grid().nx, 2);
  EXPECT_EQ(r->grid().values_nT, (std::vector<double>{1.0, 10.0, 2.0, 20.0, 3.0, 30.0}));  // row i at yy[i]
  EXPECT_EQ(r->grid().alt_m, 305.0);
  // A map whose shape does not fit the axes.
  {
    mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT5);
    double map[6] = {0}, xx[3] = {0.0, 1.0, 2.0}, yy[2] = {0.0, 1.0}, alt = 0.0;
    std::size_t dm[2] = {3, 2}, dx[2] = {3, 1}, dy[2] = {2, 1}, d1[2] = {1, 1};
    for (auto [name, dims, data] : {std::tuple{"map", dm, map}, std::tuple{"xx", dx, xx}, std::tuple{"yy", dy, yy},
                                    std::tuple{"alt", d1, &alt}}) {
      matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data, 0);
      Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE);
      Mat_VarFree(v);
    }
    Mat_Close(mat);
  }
  auto bad = readMap(p);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find(p + ": variable 'map' is 3 x 2, 'yy' has 2 and 'xx' 3 values (ny x nx)"),
            std::string::npos)
      << bad.error().message;
}

}  // namespace magvis::io
