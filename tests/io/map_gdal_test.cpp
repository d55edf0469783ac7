// Maps through GDAL: the same grid as a GeoTIFF and a netCDF file made by
// GDAL's own gdal_translate and as a GXF written here as text gives the same
// queries; no-data becomes the mask; the MAMMAL GeoTIFF round trip; a UTM grid
// resampled to geographic; the other writers; MATLAB v7.3.
#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "magvis/core/constants.hpp"
#include "magvis/io/gdal_raster.hpp"
#include "support/test_data.hpp"
#include "magvis/io/map_file.hpp"

namespace magvis::io {
namespace {

namespace c = magvis::constants;
namespace fs = std::filesystem;

constexpr double kLat0 = 44.5, kLon0 = -93.25, kStep = 0.01;  // degrees; square cells (AAIGrid needs them)
constexpr int kNy = 23, kNx = 31;
constexpr double kNoData = -99999.0;

// A smooth anomaly in nT at (lat, lon) [deg].
double field(double lat, double lon) {
  return 120.0 * std::sin(2 * c::kPi * (lat - kLat0) / 0.17) * std::cos(2 * c::kPi * (lon - kLon0) / 0.23) +
         35.0 * std::cos(2 * c::kPi * (lat + lon) / 0.31) + 8.0;
}

bool holeCell(int i, int j) { return i >= 5 && i <= 7 && j >= 20 && j <= 23; }

class MapGdalTest : public ::testing::Test {
 protected:
  fs::path dir_ = fs::temp_directory_path() / ("magvis_map_gdal_test_" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir_); }
  void TearDown() override {
    if (!std::getenv("MAGVIS_KEEP_TEST_FILES")) fs::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // The reference: the grid as a mag::Map, no-data hole masked.
  static mag::Map reference(bool with_sigma) {
    mag::MapGrid g;
    g.lat0_rad = kLat0 * c::kDegToRad;
    g.lon0_rad = kLon0 * c::kDegToRad;
    g.dlat_rad = g.dlon_rad = kStep * c::kDegToRad;
    g.ny = kNy;
    g.nx = kNx;
    g.alt_m = 400.0;
    for (int i = 0; i < kNy; ++i)
      for (int j = 0; j < kNx; ++j) {
        const bool hole = holeCell(i, j);
        g.values_nT.push_back(hole ? std::nan("") : field(kLat0 + i * kStep, kLon0 + j * kStep));
        g.mask.push_back(hole ? 0 : 1);
        if (with_sigma) g.sigma_nT.push_back(hole ? std::nan("") : 2.0 + 0.1 * i + 0.01 * j);
      }
    return *mag::Map::create(g, "reference");
  }

  // The grid as an Arc/Info ASCII grid (north row first), for gdal_translate.
  void writeAsc(const std::string& p) const {
    std::FILE* f = std::fopen(p.c_str(), "w");
    std::fprintf(f, "ncols %d\nnrows %d\nxllcorner %.17g\nyllcorner %.17g\ncellsize %.17g\nNODATA_value %g\n", kNx, kNy,
                 kLon0 - 0.5 * kStep, kLat0 - 0.5 * kStep, kStep, kNoData);
    for (int i = kNy - 1; i >= 0; --i) {
      for (int j = 0; j < kNx; ++j)
        std::fprintf(f, "%.17g ", holeCell(i, j) ? kNoData : field(kLat0 + i * kStep, kLon0 + j * kStep));
      std::fprintf(f, "\n");
    }
    std::fclose(f);
  }

  // The grid as Geosoft GXF text: origin at the first node, SENSE 1 (rows
  // from the south-west corner eastward, then northward).
  void writeGxf(const std::string& p) const {
    std::FILE* f = std::fopen(p.c_str(), "w");
    std::fprintf(f, "#TITLE\nmagvis test grid\n#POINTS\n%d\n#ROWS\n%d\n#PTSEPARATION\n%.17g\n#RWSEPARATION\n%.17g\n",
                 kNx, kNy, kStep, kStep);
    std::fprintf(f, "#XORIGIN\n%.17g\n#YORIGIN\n%.17g\n#ROTATION\n0\n#SENSE\n1\n#DUMMY\n%g\n#GRID\n", kLon0, kLat0,
                 kNoData);
    for (int i = 0; i < kNy; ++i) {
      for (int j = 0; j < kNx; ++j)
        std::fprintf(f, "%.17g%s", holeCell(i, j) ? kNoData : field(kLat0 + i * kStep, kLon0 + j * kStep),
                     (j + 1) % 8 == 0 || j + 1 == kNx ? "\n" : " ");
    }
    std::fclose(f);
  }

  static void run(const std::string& cmd) { ASSERT_EQ(std::system((cmd + " > /dev/null 2>&1").c_str()), 0) << cmd; }

  // Queries of `m` against `ref` at interior and edge points, both methods.
  static void expectSameQueries(const mag::Map& ref, const mag::Map& m, double tol_nT, const std::string& what) {
    int compared = 0, invalid = 0;
    for (double fi = 0.0; fi <= kNy - 1; fi += 0.37)
      for (double fj = 0.0; fj <= kNx - 1; fj += 0.41) {
        const double lat = (kLat0 + fi * kStep) * c::kDegToRad, lon = (kLon0 + fj * kStep) * c::kDegToRad;
        for (auto method : {mag::Interpolation::kBilinear, mag::Interpolation::kBicubic}) {
          const auto a = ref.at(lat, lon, method), b = m.at(lat, lon, method);
          ASSERT_EQ(a.valid, b.valid) << what << " at (" << fi << ", " << fj << ")";
          if (!a.valid) {
            ++invalid;
            continue;
          }
          EXPECT_NEAR(a.value_nT, b.value_nT, tol_nT) << what;
          EXPECT_NEAR(a.dN_nT_per_m, b.dN_nT_per_m, tol_nT / 100.0) << what;
          ++compared;
        }
      }
    EXPECT_GT(compared, 7000) << what;
    EXPECT_GT(invalid, 50) << what << ": the hole must be masked";
  }
};

TEST_F(MapGdalTest, GeoTiffNetCdfAndGxfFromTheSameGridGiveTheSameQueries) {
  if (std::system("gdal_translate --version > /dev/null 2>&1") != 0)
    GTEST_FAIL() << "gdal_translate (gdal-bin) missing";
  const mag::Map ref = reference(false);
  writeAsc(path("grid.asc"));
  run("gdal_translate -q --config AAIGRID_DATATYPE Float64 -of GTiff -a_srs EPSG:4326 -ot Float64 " + path("grid.asc") +
      " " + path("grid.tif"));
  run("gdal_translate -q --config AAIGRID_DATATYPE Float64 -of netCDF -a_srs EPSG:4326 -ot Float64 " +
      path("grid.asc") + " " + path("grid.nc"));
  writeGxf(path("grid.gxf"));
  MapReadOptions o;
  o.alt_m = 400.0;
  for (const char* name : {"grid.tif", "grid.nc"}) {
    auto m = readMap(path(name), o);
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->grid().mask, ref.grid().mask) << name;
    expectSameQueries(ref, *m, 1e-6, name);
    EXPECT_NE(m->grid().info.find("EPSG:4326"), std::string::npos) << m->grid().info;
  }
  // GXF names no CRS here: refused without one, read with it.
  auto no_crs = readMap(path("grid.gxf"), o);
  ASSERT_FALSE(no_crs);
  EXPECT_NE(no_crs.error().message.find("grid.gxf: the file names no coordinate reference system"), std::string::npos)
      << no_crs.error().message;
  o.crs = "EPSG:4326";
  auto gxf = readMap(path("grid.gxf"), o);
  ASSERT_TRUE(gxf) << gxf.error().message;
  EXPECT_EQ(gxf->grid().mask, ref.grid().mask);
  expectSameQueries(ref, *gxf, 1e-6, "grid.gxf");
  // Without an altitude, a file with no ALT band is refused by name.
  auto no_alt = readMap(path("grid.tif"));
  ASSERT_FALSE(no_alt);
  EXPECT_NE(no_alt.error().message.find("no ALT band"), std::string::npos) << no_alt.error().message;
}

TEST_F(MapGdalTest, NoDataBecomesTheMaskNeverZero) {
  writeAsc(path("grid.asc"));
  run("gdal_translate -q -of GTiff -a_srs EPSG:4326 " + path("grid.asc") + " " + path("grid.tif"));
  MapReadOptions o;
  o.alt_m = 0.0;
  auto m = readMap(path("grid.tif"), o);
  ASSERT_TRUE(m) << m.error().message;
  int masked = 0;
  for (int i = 0; i < kNy; ++i)
    for (int j = 0; j < kNx; ++j) {
      EXPECT_EQ(m->cellValid(i, j), !holeCell(i, j));
      if (!m->cellValid(i, j)) {
        ++masked;
        EXPECT_TRUE(std::isnan(m->value(i, j)));
      }
    }
  EXPECT_EQ(masked, 12);
  const auto s = m->at((kLat0 + 6 * kStep) * c::kDegToRad, (kLon0 + 21.5 * kStep) * c::kDegToRad);
  EXPECT_FALSE(s.valid);
  EXPECT_NEAR(m->summary().masked_fraction, 12.0 / (kNy * kNx), 1e-12);
}

TEST_F(MapGdalTest, MammalGeoTiffRoundTripKeepsSigmaAltitudeAndGradients) {
  const mag::Map ref = reference(true);
  ASSERT_TRUE(writeMapGeoTiff(path("m.tif"), ref, /*gradients=*/true));
  EXPECT_FALSE(fs::exists(path("m.tif.partial")));
  auto ras = GdalRaster::open(path("m.tif"));
  ASSERT_TRUE(ras) << ras.error().message;
  ASSERT_EQ(ras->info().bands.size(), 5u);
  const char* names[] = {"F", "STD", "dX", "dY", "ALT"};
  for (int b = 0; b < 5; ++b) {
    EXPECT_EQ(ras->info().bands[static_cast<std::size_t>(b)].description, names[b]);
    ASSERT_TRUE(ras->info().bands[static_cast<std::size_t>(b)].nodata);
    EXPECT_TRUE(std::isnan(*ras->info().bands[static_cast<std::size_t>(b)].nodata));
  }
  EXPECT_EQ(ras->info().crs_authority, "EPSG:4326");
  EXPECT_TRUE(ras->info().geotransform[5] < 0.0) << "north-up";
  // The dX band is the east gradient of the interpolant at the node.
  auto dx = ras->readDoubles(3, 0, 0, kNx, kNy);
  ASSERT_TRUE(dx);
  const int i = 10, j = 12;
  const auto q = ref.at((kLat0 + i * kStep) * c::kDegToRad, (kLon0 + j * kStep) * c::kDegToRad,
                        mag::Interpolation::kBicubic);
  EXPECT_DOUBLE_EQ((*dx)[static_cast<std::size_t>((kNy - 1 - i) * kNx + j)], q.dE_nT_per_m);

  auto m = readMap(path("m.tif"));
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_DOUBLE_EQ(m->grid().alt_m, 400.0);
  EXPECT_EQ(m->grid().mask, ref.grid().mask);
  ASSERT_TRUE(m->hasSigma());
  for (std::size_t k = 0; k < ref.grid().sigma_nT.size(); ++k) {
    if (!ref.grid().mask[k]) continue;
    EXPECT_DOUBLE_EQ(m->grid().sigma_nT[k], ref.grid().sigma_nT[k]);
    EXPECT_DOUBLE_EQ(m->grid().values_nT[k], ref.grid().values_nT[k]);
  }
  expectSameQueries(ref, *m, 1e-9, "MAMMAL GeoTIFF");
  // σ is queried with the value: bilinear in the cell's four corners.
  const auto s = m->at((kLat0 + 2.5 * kStep) * c::kDegToRad, (kLon0 + 3.25 * kStep) * c::kDegToRad);
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.sigma_nT, 2.0 + 0.1 * 2.5 + 0.01 * 3.25, 1e-9);
  const auto sum = m->summary();
  EXPECT_TRUE(sum.has_sigma);
  EXPECT_NEAR(sum.sigma_min_nT, 2.0, 1e-12);
  EXPECT_NEAR(sum.sigma_max_nT, 2.0 + 0.1 * 22 + 0.01 * 30, 1e-12);
}

TEST_F(MapGdalTest, DrapeAltitudeAndMultiBandWithoutFAreRefused) {
  std::vector<double> f(12, 1.0), alt(12, 300.0), other(12, 2.0);
  alt[5] = 310.0;
  const std::array<double, 6> gt{-93.0, 0.01, 0.0, 45.0, 0.0, -0.01};
  ASSERT_TRUE(writeRaster(path("drape.tif"), "GTiff", 4, 3, gt, "EPSG:4326", {{"F", &f}, {"ALT", &alt}}));
  auto d = readMap(path("drape.tif"));
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("band ALT varies from 300.000 to 310.000 m"), std::string::npos)
      << d.error().message;
  ASSERT_TRUE(writeRaster(path("two.tif"), "GTiff", 4, 3, gt, "EPSG:4326", {{"", &f}, {"", &other}}));
  auto t = readMap(path("two.tif"), MapReadOptions{"", 0.0});
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("2 bands and none described 'F'"), std::string::npos) << t.error().message;
  auto missing = readMap(path("nothing.tif"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("nothing.tif"), std::string::npos);
}

// Found by fuzz_map_gdal: a projected grid whose pixels are 1e-5 m wide and
// 1e5 m tall resamples onto 1e-5 m steps over 2e5 m; the node count was
// converted to int beyond its range (undefined behaviour). It is counted in
// double and refused beyond the readers' cell bound, naming the file and the counts.
TEST_F(MapGdalTest, ResampledGridBeyondTheCellBoundIsRefused) {
  const std::vector<double> f(12, 1.0);
  const std::array<double, 6> gt{500000.0, 1e-5, 0.0, 4400000.0, 0.0, -1e5};
  ASSERT_TRUE(writeRaster(path("thin.tif"), "GTiff", 4, 3, gt, "EPSG:32615", {{"F", &f}}));
  auto m = readMap(path("thin.tif"), MapReadOptions{"", 300.0});
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find(path("thin.tif") + ": the resampled WGS-84 grid would be "), std::string::npos)
      << m.error().message;
  EXPECT_NE(m.error().message.find(" cells; at most 1e+08 cells are read"), std::string::npos) << m.error().message;
}

TEST_F(MapGdalTest, UtmGridIsResampledToGeographicWithTheSourceInterpolant) {
  // A 200 m UTM zone 15N grid over the test area; values from the smooth field
  // at each node's longitude/latitude, a no-data block in it.
  auto tr = CrsTransform::create("EPSG:32615", "test");
  ASSERT_TRUE(tr) << tr.error().message;
  std::vector<double> x{-93.1}, y{44.6};
  std::vector<int> ok;
  tr->fromLonLat(x, y, ok);
  ASSERT_TRUE(ok[0]);
  const double e0 = std::round(x[0] / 200.0) * 200.0, n0 = std::round(y[0] / 200.0) * 200.0, d = 200.0;
  const int w = 60, h = 50;
  std::vector<double> ex, ny;
  for (int r = 0; r < h; ++r)
    for (int q = 0; q < w; ++q) ex.push_back(e0 + q * d), ny.push_back(n0 + (h - 1 - r) * d);  // north row first
  std::vector<double> lon = ex, lat = ny;
  tr->toLonLat(lon, lat, ok);
  std::vector<double> f(ex.size());
  for (std::size_t k = 0; k < f.size(); ++k) {
    const int r = static_cast<int>(k) / w, q = static_cast<int>(k) % w;
    f[k] = (r >= 10 && r < 14 && q >= 30 && q < 35) ? std::nan("") : field(lat[k], lon[k]);
  }
  const std::vector<double> alt(f.size(), 350.0);
  const std::array<double, 6> gt{e0 - 0.5 * d, d, 0.0, n0 + (h - 0.5) * d, 0.0, -d};
  ASSERT_TRUE(writeRaster(path("utm.tif"), "GTiff", w, h, gt, "EPSG:32615", {{"F", &f}, {"ALT", &alt}}));
  auto m = readMap(path("utm.tif"));
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_NE(m->grid().info.find("resampled by magvis from GTiff"), std::string::npos) << m->grid().info;
  EXPECT_NE(m->grid().info.find("EPSG:32615"), std::string::npos) << m->grid().info;
  EXPECT_NEAR(m->dyMetres(), 200.0, 1.0);
  // Inside the footprint the resampled map is the field to the interpolation
  // error of two bicubic steps with 200 m cells on these wavelengths (≥ 13 km):
  // 0.0018 nT measured, worst beside the no-data block.
  double worst = 0.0;
  int valid = 0, invalid = 0;
  for (int k = 0; k < 2000; ++k) {
    // Six cells in from the edges: the natural end condition's O(h²) error
    // near the edges is the source interpolant's, and it is not the test here.
    const double qe = e0 + d * (6 + (w - 13) * ((k * 37) % 1000) / 1000.0);
    const double qn = n0 + d * (6 + (h - 13) * ((k * 61) % 1000) / 1000.0);
    std::vector<double> px{qe}, py{qn};
    tr->toLonLat(px, py, ok);
    const auto s = m->at(py[0] * c::kDegToRad, px[0] * c::kDegToRad, mag::Interpolation::kBicubic);
    // Within two 4×4 stencils (source and resampled) of the no-data block.
    const bool near_hole = qe > e0 + 25 * d && qe < e0 + 39 * d && qn > n0 + (h - 19) * d && qn < n0 + (h - 5) * d;
    if (!s.valid) {
      ++invalid;
      EXPECT_TRUE(near_hole) << "masked far from the no-data block at " << qe << ", " << qn;
      continue;
    }
    ++valid;
    worst = std::max(worst, std::abs(s.value_nT - field(py[0], px[0])));
  }
  EXPECT_GT(valid, 1800);
  EXPECT_GT(invalid, 5);
  EXPECT_LT(worst, 0.01);
  // Outside the rotated footprint the geographic grid's corners are masked.
  EXPECT_GT(m->summary().masked_fraction, 0.0);
}

TEST_F(MapGdalTest, WritersRoundTripEveryFormat) {
  const mag::Map ref = reference(true);
  MapReadOptions o;
  o.alt_m = 400.0;
  for (const char* name : {"m.h5", "m.mat", "m.tif", "m_csv", "m.nc", "m.ers", "m.grd"}) {
    std::vector<std::string> dropped;
    ASSERT_TRUE(writeMap(path(name), ref, &dropped)) << name;
    const bool keeps_all = dropped.empty();
    auto m = readMap(path(name), keeps_all ? MapReadOptions{} : o);
    ASSERT_TRUE(m) << name << ": " << m.error().message;
    EXPECT_EQ(m->grid().mask, ref.grid().mask) << name;
    EXPECT_EQ(m->hasSigma(), keeps_all) << name;
    expectSameQueries(ref, *m, 1e-9, name);
  }
  EXPECT_FALSE(mapFormatFor(path("m.xyz")));
}

TEST_F(MapGdalTest, MatlabV73StructIsRead) {
  const mag::Map ref = reference(false);
  const std::string p = path("v73.mat");
  mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT73);
  ASSERT_NE(mat, nullptr) << "matio without MATLAB v7.3 (HDF5) support";
  const auto ny = static_cast<std::size_t>(kNy), nx = static_cast<std::size_t>(kNx);
  std::vector<double> col(ny * nx), xx(nx), yy(ny), mask(ny * nx);
  for (std::size_t i = 0; i < ny; ++i)
    for (std::size_t j = 0; j < nx; ++j) {
      col[j * ny + i] = ref.grid().values_nT[i * nx + j];
      mask[j * ny + i] = ref.grid().mask[i * nx + j];
    }
  for (std::size_t j = 0; j < nx; ++j) xx[j] = kLon0 + static_cast<double>(j) * kStep;
  for (std::size_t i = 0; i < ny; ++i) yy[i] = kLat0 + static_cast<double>(i) * kStep;
  double alt = 400.0;
  const char* fields[] = {"map", "xx", "yy", "alt", "mask"};
  std::size_t one[2] = {1, 1};
  matvar_t* st = Mat_VarCreateStruct("map_data", 2, one, fields, 5);
  const auto put = [&](const char* name, std::size_t r, std::size_t cc, double* data) {
    std::size_t dims[2] = {r, cc};
    Mat_VarSetStructFieldByName(st, name, 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data, 0));
  };
  put("map", ny, nx, col.data());
  put("xx", nx, 1, xx.data());
  put("yy", ny, 1, yy.data());
  put("alt", 1, 1, &alt);
  put("mask", ny, nx, mask.data());
  ASSERT_EQ(Mat_VarWrite(mat, st, MAT_COMPRESSION_NONE), 0);
  Mat_VarFree(st);
  Mat_Close(mat);
  auto m = readMap(p);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->grid().mask, ref.grid().mask);
  expectSameQueries(ref, *m, 1e-9, "v7.3");
}

}  // namespace

// Found by fuzz_map_h5: an HDF5 file with a corrupt string attribute, not in
// MagNav.jl's layout, was handed to GDAL, whose generic HDF5 driver crashed
// on the attribute (SEGV). HDF5 files are offered to GDAL's netCDF driver
// only: it is refused, naming the file.
TEST(MapGdalHdf5, AnHdf5FileIsOfferedToTheNetCdfDriverOnly) {
  MAGVIS_TEST_DATA(p, "fuzz/map_h5-gdal-hdf5-attribute.h5");
  auto r = GdalRaster::open(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(p + ": "), std::string::npos) << r.error().message;
}

}  // namespace magvis::io
