#include "magvis/io/map_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <unistd.h>

#include "magvis/core/constants.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/io/h5.hpp"
#include "support/test_data.hpp"

#include <hdf5.h>
#include <matio.h>

#include <cstring>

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

namespace magvis::io {

namespace {

// An HDF5 map whose `map` (and optionally `mask`) are declared ny × nx and
// chunked, with nothing written: a file of a few kB that says 1e10 cells.
void writeDeclaredH5(const std::string& path, const std::string& group, hsize_t ny, hsize_t nx) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  if (!group.empty()) H5Gclose(H5Gcreate2(f, group.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  const std::string pre = group.empty() ? "" : group + "/";
  const hsize_t dims[2] = {ny, nx}, chunk[2] = {64, 64};
  const hid_t space = H5Screate_simple(2, dims, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 2, chunk);
  H5Dclose(H5Dcreate2(f, (pre + "map").c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT));
  H5Pclose(dcpl);
  H5Sclose(space);
  const auto axis = [&](const char* name, hsize_t n, double step) {
    std::vector<double> v(n);
    for (hsize_t k = 0; k < n; ++k) v[k] = 10.0 + step * static_cast<double>(k);
    const hid_t s1 = H5Screate_simple(1, &n, nullptr);
    const hid_t d = H5Dcreate2(f, (pre + name).c_str(), H5T_IEEE_F64LE, s1, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
    H5Sclose(s1);
  };
  axis("xx", nx, 1e-4);
  axis("yy", ny, 1e-4);
  const double alt = 300.0;
  const hid_t s0 = H5Screate(H5S_SCALAR);
  const hid_t d = H5Dcreate2(f, (pre + "alt").c_str(), H5T_IEEE_F64LE, s0, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &alt);
  H5Dclose(d);
  H5Sclose(s0);
  H5Fclose(f);
}

}  // namespace

// GIVEN map files that declare 100000 x 100000 cells (1e10: 80 GB of values)
// in every layout (MagNav.jl HDF5, a magvis-flight file's /map, a CSV folder,
// MATLAB v5, a GDAL raster) WHEN read (as `magvis map info` does) THEN each is
// refused from its header with the declared size and the bound, before it
// is allocated (bad_alloc before).
TEST_F(MapFileTest, MapsDeclaringMoreThanTheBoundAreRefusedBeforeAllocating) {
  const std::string bound = "= 1e+10 cells (80 GB of values); at most 1e+08 cells (0.8 GB) are read";
  const std::string h5 = (dir_ / "huge.h5").string();
  writeDeclaredH5(h5, "", 100000, 100000);
  auto r = readMap(h5);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(h5 + ": dataset 'map': the map declares ny x nx = 100000 x 100000 " + bound),
            std::string::npos)
      << r.error().message;
  EXPECT_FALSE(mapFileInfo(h5) && readMap(h5));

  const std::string flight = (dir_ / "huge_flight.h5").string();
  writeDeclaredH5(flight, "map", 100000, 100000);
  auto fm = readFlightMap(flight);
  ASSERT_FALSE(fm);
  EXPECT_NE(
      fm.error().message.find(flight + ": dataset '/map/map': the map declares ny x nx = 100000 x 100000 " + bound),
      std::string::npos)
      << fm.error().message;

  const fs::path csv = dir_ / "huge_csv";
  fs::create_directories(csv);
  {
    std::ofstream xx(csv / "xx.csv"), yy(csv / "yy.csv");
    for (int k = 0; k < 100000; ++k) xx << 10.0 + 1e-4 * k << "\n", yy << 10.0 + 1e-4 * k << "\n";
    std::ofstream(csv / "alt.csv") << "300\n";
    std::ofstream(csv / "map.csv") << "1,2\n";
  }
  r = readMap(csv.string());
  ASSERT_FALSE(r);
  EXPECT_NE(
      r.error().message.find(csv.string() + ": yy.csv and xx.csv: the map declares ny x nx = 100000 x 100000 " + bound),
      std::string::npos)
      << r.error().message;

  // MATLAB v5: a 3 x 2 map whose dimensions in the file say 100000 x 100000.
  const std::string mat = (dir_ / "huge.mat").string();
  {
    mat_t* m = Mat_CreateVer(mat.c_str(), nullptr, MAT_FT_MAT5);
    double map[6] = {0}, xx[2] = {0.0, 1.0}, yy[3] = {0.0, 1.0, 2.0}, alt = 0.0;
    std::size_t dm[2] = {3, 2}, dx[2] = {2, 1}, dy[2] = {3, 1}, d1[2] = {1, 1};
    for (auto [name, dims, data] : {std::tuple{"map", dm, map}, std::tuple{"xx", dx, xx}, std::tuple{"yy", dy, yy},
                                    std::tuple{"alt", d1, &alt}}) {
      matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data, 0);
      Mat_VarWrite(m, v, MAT_COMPRESSION_NONE);
      Mat_VarFree(v);
    }
    Mat_Close(m);
    std::fstream io(mat, std::ios::in | std::ios::out | std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(io)), std::istreambuf_iterator<char>());
    // The dimensions subelement of the first variable: tag (miINT32 = 5, 8 bytes), 3, 2.
    const std::int32_t pattern[4] = {5, 8, 3, 2}, huge[4] = {5, 8, 100000, 100000};
    const auto at = bytes.find(std::string(reinterpret_cast<const char*>(pattern), sizeof pattern));
    ASSERT_NE(at, std::string::npos);
    io.seekp(static_cast<std::streamoff>(at));
    io.write(reinterpret_cast<const char*>(huge), sizeof huge);
  }
  r = readMap(mat);
  ASSERT_FALSE(r);
  // The MAT element check (io::checkMat5Elements) sees it first: the
  // dimensions do not fit the matrix's bytes.
  EXPECT_NE(r.error().message.find(mat + ": MATLAB matrix at offset "), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("declares dimensions 100000 x 100000"), std::string::npos) << r.error().message;

  // GDAL: a VRT (a text header) of 100000 x 100000 pixels.
  const std::string vrt = (dir_ / "huge.vrt").string();
  std::ofstream(vrt) << "<VRTDataset rasterXSize=\"100000\" rasterYSize=\"100000\">\n"
                        "  <SRS>EPSG:4326</SRS>\n"
                        "  <GeoTransform>-95, 1e-5, 0, 40, 0, -1e-5</GeoTransform>\n"
                        "  <VRTRasterBand dataType=\"Float64\" band=\"1\"/>\n"
                        "</VRTDataset>\n";
  r = readMap(vrt, {"", 300.0});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(vrt + ": the raster: the map declares ny x nx = 100000 x 100000 " + bound),
            std::string::npos)
      << r.error().message;
}

// GIVEN a map whose latitudes run 85..100 deg, and a magvis-flight file whose
// /map does (the flight's own map skipped every axis check before), or whose
// /map axis is not uniform THEN both are refused naming the file and axis.
TEST_F(MapFileTest, LatitudesOffTheGlobeAreRefusedInMapsAndFlightMaps) {
  const auto write = [&](const std::string& path, const std::string& pre, std::vector<double> yy) {
    auto f = H5File::open(path, H5File::Mode::kTruncate);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write(pre + "map", H5Array{{yy.size(), 2}, std::vector<double>(2 * yy.size(), 1.0)}));
    ASSERT_TRUE(f->write(pre + "xx", H5Array{{2}, {10.0, 11.0}}));
    ASSERT_TRUE(f->write(pre + "yy", H5Array{{yy.size()}, yy}));
    ASSERT_TRUE(f->write(pre + "alt", H5Array{{}, {300.0}}));
  };
  const std::string p = (dir_ / "polar.h5").string(), fl = (dir_ / "polar_flight.h5").string();
  write(p, "", {85.0, 90.0, 95.0, 100.0});
  auto r = readMap(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(p + ": field 'yy' (latitude) runs from 85 to 100 deg: latitudes are within"),
            std::string::npos)
      << r.error().message;
  write(fl, "/map/", {85.0, 90.0, 95.0, 100.0});
  r = readFlightMap(fl);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(fl + " /map: field 'yy' (latitude) runs from 85 to 100 deg"), std::string::npos)
      << r.error().message;
  write(fl, "/map/", {40.0, 40.1, 40.3, 40.4});
  r = readFlightMap(fl);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(fl + " /map: 'yy' is not uniform: value 1 is 40.1"), std::string::npos)
      << r.error().message;
  write(fl, "/map/", {40.0, std::nan(""), 40.2, 40.3});
  r = readFlightMap(fl);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(fl + " /map: 'yy': value 1 is nan, not a finite angle"), std::string::npos)
      << r.error().message;
  write(fl, "/map/", {40.0, 40.1, 40.2, 40.3});
  EXPECT_TRUE(readFlightMap(fl)) << readFlightMap(fl).error().message;
}

// GIVEN a mask stored as 16-bit integers with a cell of 256 (which the
// flight map's reader truncated to 0), or 2 in a CSV mask THEN the map is
// refused naming the file, the dataset, the cell and the value.
TEST_F(MapFileTest, MaskValuesOtherThan0And1AreRefusedNotTruncated) {
  const auto write = [&](const std::string& path, const std::string& pre) {
    {
      auto f = H5File::open(path, H5File::Mode::kTruncate);
      ASSERT_TRUE(f);
      ASSERT_TRUE(f->write(pre + "map", H5Array{{2, 3}, {1, 2, 3, 4, 5, 6}}));
      ASSERT_TRUE(f->write(pre + "xx", H5Array{{3}, {10.0, 10.1, 10.2}}));
      ASSERT_TRUE(f->write(pre + "yy", H5Array{{2}, {40.0, 40.1}}));
      ASSERT_TRUE(f->write(pre + "alt", H5Array{{}, {300.0}}));
    }
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hsize_t dims[2] = {2, 3};
    const std::uint16_t mask[6] = {1, 1, 1, 1, 256, 1};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t d = H5Dcreate2(f, (pre + "mask").c_str(), H5T_STD_U16LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_UINT16, H5S_ALL, H5S_ALL, H5P_DEFAULT, mask);
    H5Dclose(d);
    H5Sclose(space);
    H5Fclose(f);
  };
  const std::string p = (dir_ / "mask256.h5").string(), fl = (dir_ / "mask256_flight.h5").string();
  write(p, "");
  auto r = readMap(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(p + ": dataset 'mask': the value at row 1, column 1 is 256; a mask holds 0 "
                                       "(masked) or 1 (valid)"),
            std::string::npos)
      << r.error().message;
  write(fl, "/map/");
  r = readFlightMap(fl);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(fl + " /map: 'mask': the value at row 1, column 1 is 256"), std::string::npos)
      << r.error().message;

  const mag::Map m = sample(4, 6, true);
  const std::string folder = (dir_ / "mask2").string();
  ASSERT_TRUE(writeMapCsv(folder, m).ok());
  std::ofstream(dir_ / "mask2" / "mask.csv") << "1,1,1,1,1,1\n1,2,1,1,1,1\n1,1,1,1,1,1\n1,1,1,1,1,1\n";
  r = readMap(folder);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("mask.csv: the value at row 1, column 1 is 2;"), std::string::npos)
      << r.error().message;
}

// Found by fuzz_map_h5: the map's 'layout' attribute names global heap
// object 63488 of a collection that holds no such object; HDF5 1.10.8's
// H5HG_read dereferenced it (SEGV, status 139 from `magvis map info`). The
// heap ID is checked against the collection first: an error naming the file,
// the attribute and the object.
TEST_F(MapFileTest, AHeapIdNamingADeadObjectIsRefused) {
  MAGVIS_TEST_DATA(p, "fuzz/map_h5-heap-object-index.h5");
  auto r = readMapH5(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(p + ": attribute 'layout' of 'map' names global heap object 63488 of a "
                                       "collection at byte 2176, which the file does not hold"),
            std::string::npos)
      << r.error().message;
  auto s = checkHdf5Structure(p);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("names global heap object 63488"), std::string::npos) << s.error().message;
}

// Found by fuzz_map_h5: an attribute message of 64 bytes of dataset 'amp'
// declares a 72-byte dataspace; HDF5 1.10.8 decoded it past the message (a
// heap overflow under H5Aiterate2, reached by GDAL's netCDF driver and by the
// structure check before it). Attribute messages are checked with bounds
// before HDF5 decodes any.
TEST_F(MapFileTest, AnAttributeMessageShorterThanItsFieldsIsRefused) {
  MAGVIS_TEST_DATA(p, "fuzz/map_h5-attribute-past-its-message.h5");
  const std::string expected = p + ": a corrupt HDF5 file (object 'amp': an attribute message of 64 bytes declares a "
                                   "name of 7, a datatype of 20 and a dataspace of 72 bytes)";
  auto s = checkHdf5Structure(p);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message, expected);
  auto info = mapFileInfo(p);
  ASSERT_FALSE(info);
  EXPECT_NE(info.error().message.find(expected), std::string::npos) << info.error().message;
}

}  // namespace magvis::io
