// The netCDF-3 header check (io/netcdf3_check.hpp): files GDAL's netCDF
// driver writes and hand-made headers of every type in CDF-1, CDF-2 and CDF-5
// pass; the fuzz_map_gdal reproducer (a variable declaring 2^32 - 1
// dimensions) is refused before GDAL sees it; every truncation of a valid
// header, counts the bytes cannot hold, unknown tags and types, dimids out of
// range and overlong names are refused, naming the file, field and value.
#include "magvis/io/netcdf3_check.hpp"

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "magvis/io/gdal_raster.hpp"
#include "support/test_data.hpp"

namespace magvis::io {
namespace {

namespace fs = std::filesystem;

class Netcdf3CheckTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("magvis_netcdf3_check_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!std::getenv("MAGVIS_KEEP_TEST_FILES")) fs::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string p = path(name);
    std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
    return p;
  }
  // The check refuses the file; its message names the file and holds every one of `parts`.
  void expectRefused(const std::string& p, const std::vector<std::string>& parts) const {
    auto r = checkNetcdf3Header(p);
    ASSERT_FALSE(r) << p << " passed";
    EXPECT_EQ(r.error().message.rfind(p + ": ", 0), 0u) << r.error().message;
    for (const auto& part : parts) EXPECT_NE(r.error().message.find(part), std::string::npos) << r.error().message;
  }

  fs::path dir_;
};

std::string readAll(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// ---------------------------------------------------------------------------
// Hand-made headers, written field by field as the netCDF classic format
// specification lays them out (big-endian; NON_NEG 4 bytes, 8 in CDF-5; begin
// 4 bytes in CDF-1, 8 in CDF-2 and CDF-5).

class HeaderWriter {
 public:
  explicit HeaderWriter(int version) : version_(version) {}
  void u32(std::uint64_t v) { be(v, 4); }
  void u64(std::uint64_t v) { be(v, 8); }
  void nonNeg(std::uint64_t v) { be(v, version_ == 5 ? 8 : 4); }
  void begin(std::uint64_t v) { be(v, version_ == 1 ? 4 : 8); }
  void name(const std::string& s) {
    nonNeg(s.size());
    bytes_ += s;
    pad();
  }
  void pad() {
    while (bytes_.size() % 4) bytes_ += '\0';
  }
  void raw(const std::string& s) { bytes_ += s; }
  void absent() {
    u32(0);
    nonNeg(0);
  }
  /// Records the offset of the next field as `key`.
  void mark(const std::string& key) { at_[key] = bytes_.size(); }
  const std::string& bytes() const { return bytes_; }
  std::size_t at(const std::string& key) const { return at_.at(key); }
  std::size_t size() const { return bytes_.size(); }
  int version() const { return version_; }
  // One attribute: name, nc_type, nelems, the values (each `size` bytes, big-endian) padded.
  void attribute(const std::string& n, std::uint32_t type, unsigned size, const std::vector<std::uint64_t>& values) {
    mark("attr " + n);
    name(n);
    mark("attr " + n + " type");
    u32(type);
    mark("attr " + n + " nelems");
    nonNeg(values.size());
    for (std::uint64_t v : values) be(v, size);
    pad();
  }
  void text(const std::string& n, const std::string& value) {
    mark("attr " + n);
    name(n);
    u32(2);
    mark("attr " + n + " nelems");
    nonNeg(value.size());
    bytes_ += value;
    pad();
  }

 private:
  void be(std::uint64_t v, int n) {
    for (int k = n - 1; k >= 0; --k) bytes_ += static_cast<char>((v >> (8 * k)) & 0xff);
  }
  int version_;
  std::string bytes_;
  std::map<std::string, std::size_t> at_;
};

std::uint64_t bitsOf(double d) {
  std::uint64_t u;
  std::memcpy(&u, &d, sizeof u);
  return u;
}
std::uint64_t bitsOf(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

constexpr double kZ[6] = {1.5, -2.0, 3.25, 40.0, -5.5, 6.0};  // z(y, x), 2 x 3

// A whole valid file: dimensions y = 2, x = 3; global attributes of every
// type of the version; variables z(y, x) double with two attributes and crs
// (a scalar int, no attributes); then their data at the begins the header
// declares.
HeaderWriter validFile(int version) {
  const auto build = [version](std::uint64_t header_bytes) {
    HeaderWriter w(version);
    w.raw(std::string("CDF") + static_cast<char>(version));
    w.mark("numrecs");
    w.nonNeg(0);
    w.mark("dim_list");
    w.u32(0x0A);
    w.mark("dim_list nelems");
    w.nonNeg(2);
    w.mark("dim y");
    w.name("y");
    w.nonNeg(2);
    w.name("x");
    w.nonNeg(3);
    w.mark("gatt_list");
    w.u32(0x0C);
    w.nonNeg(version == 5 ? 11 : 6);
    w.text("title", "magvis hand-made header");
    w.attribute("flags", 1, 1, {1, 2, 0x81});                    // byte: 3 values, 1 byte of padding
    w.attribute("levels", 3, 2, {1, 0x7fff, 0x8001});            // short: 6 bytes, 2 of padding
    w.attribute("count", 4, 4, {7});                             // int
    w.attribute("scale", 5, 4, {bitsOf(0.5f)});                  // float
    w.attribute("offsets", 6, 8, {bitsOf(1.5), bitsOf(-2.25)});  // double
    if (version == 5) {
      w.attribute("u8", 7, 1, {250});                               // ubyte
      w.attribute("u16", 8, 2, {65000});                            // ushort
      w.attribute("u32", 9, 4, {4000000000u});                      // uint
      w.attribute("i64", 10, 8, {static_cast<std::uint64_t>(-5)});  // int64
      w.attribute("u64", 11, 8, {std::uint64_t{1} << 63});          // uint64
    }
    w.mark("var_list");
    w.u32(0x0B);
    w.mark("var_list nelems");
    w.nonNeg(2);
    w.mark("var z");
    w.name("z");
    w.mark("var z ndims");
    w.nonNeg(2);
    w.mark("var z dimid 0");
    w.nonNeg(0);
    w.nonNeg(1);
    w.mark("var z vatt_list");
    w.u32(0x0C);
    w.nonNeg(2);
    w.text("units", "nT");
    w.attribute("_FillValue", 6, 8, {bitsOf(-99999.0)});
    w.mark("var z type");
    w.u32(6);
    w.nonNeg(48);  // vsize
    w.begin(header_bytes);
    w.name("crs");
    w.nonNeg(0);
    w.mark("var crs vatt_list");
    w.absent();
    w.u32(4);
    w.nonNeg(4);
    w.begin(header_bytes + 48);
    w.mark("end of header");
    return w;
  };
  HeaderWriter w = build(build(0).size());  // the header's size does not depend on the begins
  for (double z : kZ) w.u64(bitsOf(z));
  w.u32(0x12345678);  // crs
  return w;
}

// The file's bytes with the `bytes`-byte big-endian field at `at` set to `v`.
std::string patched(const HeaderWriter& w, std::size_t at, std::uint64_t v, int bytes) {
  std::string s = w.bytes();
  for (int k = 0; k < bytes; ++k)
    s[at + static_cast<std::size_t>(k)] = static_cast<char>((v >> (8 * (bytes - 1 - k))) & 0xff);
  return s;
}
int nonNegBytes(int version) { return version == 5 ? 8 : 4; }

const int kVersions[] = {1, 2, 5};

// ---------------------------------------------------------------------------

TEST(Netcdf3Signature, IsCdfAndVersion125) {
  const fs::path dir = fs::temp_directory_path() / ("magvis_netcdf3_sig_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto file = [&](const std::string& name, const std::string& bytes) {
    const std::string p = (dir / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  };
  EXPECT_TRUE(hasNetcdf3Signature(file("v1", std::string("CDF\x01", 4))));
  EXPECT_TRUE(hasNetcdf3Signature(file("v2", std::string("CDF\x02", 4) + "more")));
  EXPECT_TRUE(hasNetcdf3Signature(file("v5", std::string("CDF\x05", 4))));
  EXPECT_FALSE(hasNetcdf3Signature(file("v3", std::string("CDF\x03", 4))));
  EXPECT_FALSE(hasNetcdf3Signature(file("short", "CDF")));
  EXPECT_FALSE(hasNetcdf3Signature(file("hdf5", "\x89HDF\r\n\x1a\n")));
  EXPECT_FALSE(hasNetcdf3Signature((dir / "missing").string()));
  fs::remove_all(dir);
}

// Files that are not netCDF-3 are not the check's business: they pass.
TEST_F(Netcdf3CheckTest, AFileWithoutTheSignaturePasses) {
  EXPECT_TRUE(checkNetcdf3Header(write("grid.gxf", "#TITLE\nA GXF grid, not netCDF\n")));
  EXPECT_TRUE(checkNetcdf3Header(write("empty", "")));
  EXPECT_TRUE(checkNetcdf3Header(write("cdf3", std::string("CDF\x03\xff\xff\xff\xff", 8))));
  EXPECT_TRUE(checkNetcdf3Header(write("hdf5", std::string("\x89HDF\r\n\x1a\n\0\0\0\0", 12))));
  EXPECT_TRUE(checkNetcdf3Header(path("missing.nc")));
}

// The hand-made headers (every nc_type of the version among the global
// attributes) pass, and libnetcdf through GDAL reads the same files: the
// headers are what the specification says.
TEST_F(Netcdf3CheckTest, HandMadeHeadersOfEveryTypePass) {
  for (int version : kVersions) {
    SCOPED_TRACE("CDF-" + std::to_string(version));
    const HeaderWriter w = validFile(version);
    const std::string p = write("valid" + std::to_string(version) + ".nc", w.bytes());
    auto r = checkNetcdf3Header(p);
    EXPECT_TRUE(r) << r.error().message;
    if (version == 5) continue;  // the GDAL 3.6 here does not open CDF-5
    auto g = GdalRaster::open(p);
    ASSERT_TRUE(g) << g.error().message;
    EXPECT_EQ(g->info().driver, "netCDF");
    EXPECT_EQ(g->info().width, 3);
    EXPECT_EQ(g->info().height, 2);
    EXPECT_EQ(g->metadataItem("NC_GLOBAL#title"), "magvis hand-made header");
    EXPECT_EQ(g->metadataItem("NC_GLOBAL#flags"), "{1,2,-127}");
    EXPECT_EQ(g->metadataItem("NC_GLOBAL#levels"), "{1,32767,-32767}");
    EXPECT_EQ(g->metadataItem("NC_GLOBAL#count"), "7");
    EXPECT_EQ(g->metadataItem("NC_GLOBAL#scale"), "0.5");
    EXPECT_EQ(g->metadataItem("NC_GLOBAL#offsets"), "{1.5,-2.25}");
  }
}

// The check reads no further than the first 64 MiB: a file larger than that
// (its data past them) passes; a header that goes on past them is refused,
// without reading them.
TEST_F(Netcdf3CheckTest, ReadsAtMostTheFirst64MiB) {
  constexpr std::uintmax_t kLarge = std::uintmax_t{100} << 20;  // sparse: nothing is written past the header
  const HeaderWriter w = validFile(2);
  const std::string large = write("large.nc", w.bytes());
  fs::resize_file(large, kLarge);
  auto r = checkNetcdf3Header(large);
  EXPECT_TRUE(r) << r.error().message;

  HeaderWriter big(2);
  big.raw(std::string("CDF\x02", 4));
  big.nonNeg(0);
  big.absent();
  big.u32(0x0C);
  big.nonNeg(1);
  big.name("history");
  big.u32(2);
  big.nonNeg(std::uint64_t{70} << 20);  // 70 MiB of text
  const std::string p = write("big_header.nc", big.bytes());
  fs::resize_file(p, kLarge);
  expectRefused(p, {"a netCDF-3 header longer than the 64 MiB magvis reads (global attribute 1 'history' declares "
                    "73400320 values of type char (1 byte each), " +
                    std::to_string((std::uint64_t{64} << 20) - big.size()) + " bytes are left of the first 64 MiB)"});
  // The same declared in a file of 70 MiB less a byte: corrupt.
  fs::resize_file(p, (std::uintmax_t{70} << 20) + big.size() - 1);
  expectRefused(p, {"a corrupt netCDF-3 header (global attribute 1 'history' declares 73400320 values"});
}

// A list of no elements is absent whatever its tag, as libnetcdf reads it
// (the specification writes ZERO ZERO).
TEST_F(Netcdf3CheckTest, AnEmptyListWithItsTagPasses) {
  for (int version : kVersions) {
    SCOPED_TRACE("CDF-" + std::to_string(version));
    const HeaderWriter w = validFile(version);
    auto r = checkNetcdf3Header(write("tagged.nc", patched(w, w.at("var crs vatt_list"), 0x0C, 4)));
    EXPECT_TRUE(r) << r.error().message;
  }
}

// Rasters as GDAL's netCDF driver writes them, in each classic format GDAL
// 3.6 offers (FORMAT=NC: CDF-1, NC2: CDF-2; CDF-5 where the driver lists it),
// with global attributes of several types from the metadata; NC4 is HDF5,
// not the check's business, and passes.
TEST_F(Netcdf3CheckTest, FilesGdalWritesPass) {
  GDALAllRegister();
  GDALDriver* nc = GetGDALDriverManager()->GetDriverByName("netCDF");
  if (!nc) GTEST_SKIP() << "GDAL has no netCDF driver";
  const char* options = nc->GetMetadataItem(GDAL_DMD_CREATIONOPTIONLIST);
  const std::string offered = options ? options : "";
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  ASSERT_NE(mem, nullptr);
  const int nx = 5, ny = 4;
  GDALDatasetUniquePtr src(mem->Create("", nx, ny, 1, GDT_Float64, nullptr));
  ASSERT_TRUE(src);
  double gt[6] = {-93.25, 0.01, 0.0, 44.54, 0.0, -0.01};
  src->SetGeoTransform(gt);
  OGRSpatialReference wgs84;
  wgs84.SetWellKnownGeogCS("WGS84");
  src->SetSpatialRef(&wgs84);
  src->SetMetadataItem("NC_GLOBAL#magvis_int", "42");
  src->SetMetadataItem("NC_GLOBAL#magvis_ints", "{1,2,3}");
  src->SetMetadataItem("NC_GLOBAL#magvis_float", "2.5");  // GDAL writes a value a float holds exactly as one
  src->SetMetadataItem("NC_GLOBAL#magvis_double", "2.718281828459045");
  src->SetMetadataItem("NC_GLOBAL#magvis_text", "a survey at 300 m");
  std::vector<double> values(static_cast<std::size_t>(nx * ny));
  for (std::size_t k = 0; k < values.size(); ++k) values[k] = 10.0 * static_cast<double>(k) - 3.0;
  ASSERT_EQ(src->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, nx, ny, values.data(), nx, ny, GDT_Float64, 0, 0, nullptr),
            CE_None);

  struct Format {
    std::string option;
    char version;  // the signature's version byte; 0: HDF5
  };
  const Format formats[] = {{"NC", 1}, {"NC2", 2}, {"NC4", 0}, {"CDF5", 5}};
  int classic_written = 0;
  for (const Format& f : formats) {
    SCOPED_TRACE("FORMAT=" + f.option);
    if (offered.find("<Value>" + f.option + "</Value>") == std::string::npos) {
      std::cout << "[ info     ] GDAL " << GDALVersionInfo("RELEASE_NAME")
                << "'s netCDF driver does not offer FORMAT=" << f.option << ": not tested\n";
      continue;
    }
    const std::string p = path("gdal_" + f.option + ".nc");
    const std::string opt = "FORMAT=" + f.option;
    const char* opts[] = {opt.c_str(), nullptr};
    {
      CPLPushErrorHandler(CPLQuietErrorHandler);
      GDALDatasetUniquePtr out(nc->CreateCopy(p.c_str(), src.get(), FALSE, const_cast<char**>(opts), nullptr, nullptr));
      CPLPopErrorHandler();
      ASSERT_TRUE(out) << CPLGetLastErrorMsg();
    }
    const std::string bytes = readAll(p);
    ASSERT_GE(bytes.size(), 8u);
    if (f.version == 0) {
      EXPECT_FALSE(hasNetcdf3Signature(p));
    } else {
      ASSERT_TRUE(hasNetcdf3Signature(p));
      EXPECT_EQ(bytes[3], f.version);
      ++classic_written;
      // The metadata became global attributes of several nc_types: the
      // 4 bytes after each name (padded to 4) are its nc_type.
      const auto typeAfter = [&](const std::string& name) -> int {
        const std::size_t at = bytes.find(name + std::string((4 - name.size() % 4) % 4, '\0'));
        if (at == std::string::npos) return -1;
        const std::size_t t = at + (name.size() + 3) / 4 * 4;
        return static_cast<unsigned char>(bytes[t + 3]);
      };
      EXPECT_EQ(typeAfter("magvis_int"), 4);
      EXPECT_EQ(typeAfter("magvis_ints"), 4);
      EXPECT_EQ(typeAfter("magvis_float"), 5);
      EXPECT_EQ(typeAfter("magvis_double"), 6);
      EXPECT_EQ(typeAfter("magvis_text"), 2);
    }
    auto r = checkNetcdf3Header(p);
    EXPECT_TRUE(r) << r.error().message;
    auto g = GdalRaster::open(p);
    ASSERT_TRUE(g) << g.error().message;
    EXPECT_EQ(g->info().width, nx);
    EXPECT_EQ(g->info().height, ny);
  }
  EXPECT_GE(classic_written, 2);  // NC and NC2 at least
}

// Found by fuzz_map_gdal: the first variable of a GDAL-written header
// declares 2^32 - 1 dimensions; libnetcdf 4.9 allocated and zeroed by that
// count for over 30 s under the sanitizers. It is refused by the check, and
// GdalRaster::open refuses it with the check's message before GDAL opens it.
TEST_F(Netcdf3CheckTest, RefusesTheFuzzReproducerBeforeGdal) {
  MAGVIS_TEST_DATA(data, "fuzz/map_gdal-netcdf3-variables.tif");
  const std::string p = path("map_gdal-netcdf3-variables.tif");
  fs::copy_file(data, p, fs::copy_options::overwrite_existing);
  ASSERT_TRUE(hasNetcdf3Signature(p));
  expectRefused(
      p, {"a corrupt netCDF-3 header (", "variable 1 'crs'", "declares 4294967295 dimensions", "bytes are left"});

  const auto t0 = std::chrono::steady_clock::now();
  auto g = GdalRaster::open(p);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(g);
  EXPECT_NE(g.error().message.find(p + ": a corrupt netCDF-3 header (variable 1 'crs' declares 4294967295 dimensions"),
            std::string::npos)
      << g.error().message;
  EXPECT_LT(seconds, 2.0);
}

// Every prefix of a valid file that ends inside its header is refused (and
// read without a fault: the sanitizer build runs this test); shorter than
// the signature, it is not netCDF-3 and passes.
TEST_F(Netcdf3CheckTest, RefusesAHeaderTruncatedAtEveryByte) {
  for (int version : kVersions) {
    SCOPED_TRACE("CDF-" + std::to_string(version));
    const HeaderWriter w = validFile(version);
    const std::size_t header = w.at("end of header");
    const std::string p = path("truncated.nc");
    for (std::size_t n = 0; n < header; ++n) {
      SCOPED_TRACE(std::to_string(n) + " bytes of a " + std::to_string(header) + "-byte header");
      write("truncated.nc", w.bytes().substr(0, n));
      if (n < 4) {
        EXPECT_TRUE(checkNetcdf3Header(p));
        continue;
      }
      // Past the end of the file, or a count the bytes left cannot hold.
      auto r = checkNetcdf3Header(p);
      ASSERT_FALSE(r);
      const std::string& m = r.error().message;
      EXPECT_EQ(m.rfind(p + ": a corrupt netCDF-3 header (", 0), 0u) << m;
      EXPECT_TRUE(m.find("the header runs past the end of the file (" + std::to_string(n) + " bytes) at the ") !=
                      std::string::npos ||
                  m.find(" bytes are left") != std::string::npos)
          << m;
    }
    write("truncated.nc", w.bytes().substr(0, header));  // the header whole, without its data
    auto r = checkNetcdf3Header(p);
    EXPECT_TRUE(r) << r.error().message;
  }
}

// Counts the bytes left cannot hold, in every list and field that has one.
TEST_F(Netcdf3CheckTest, RefusesCountsTheFileCannotHold) {
  for (int version : kVersions) {
    SCOPED_TRACE("CDF-" + std::to_string(version));
    const HeaderWriter w = validFile(version);
    const int nb = nonNegBytes(version);
    // An attribute of 2^31 bytes.
    expectRefused(
        write("attr.nc", patched(w, w.at("attr flags nelems"), std::uint64_t{1} << 31, nb)),
        {"global attribute 2 'flags' declares 2147483648 values of type byte (1 byte each)", "bytes are left"});
    // 2^31 doubles in a variable's attribute.
    expectRefused(write("vattr.nc", patched(w, w.at("attr _FillValue nelems"), std::uint64_t{1} << 31, nb)),
                  {"attribute 2 '_FillValue' of variable 1 'z' declares 2147483648 values of type double"});
    expectRefused(write("dims.nc", patched(w, w.at("dim_list nelems"), 0xFFFFFFFF, nb)),
                  {"the header declares 4294967295 dimensions"});
    expectRefused(write("vars.nc", patched(w, w.at("var_list nelems"), 0xFFFFFFFF, nb)),
                  {"the header declares 4294967295 variables"});
    expectRefused(write("rank.nc", patched(w, w.at("var z ndims"), 0xFFFFFFFF, nb)),
                  {"variable 1 'z' declares 4294967295 dimensions"});
    if (version == 5) {
      expectRefused(write("rank64.nc", patched(w, w.at("var z ndims"), ~std::uint64_t{0}, nb)),
                    {"variable 1 'z' declares 18446744073709551615 dimensions"});
      // nelems * 8 overflows 64 bits: refused, not wrapped.
      expectRefused(write("wrap.nc", patched(w, w.at("attr _FillValue nelems"), std::uint64_t{1} << 61, nb)),
                    {"declares 2305843009213693952 values of type double"});
    }
  }
}

// A variable of more dimensions than netCDF allows (NC_MAX_VAR_DIMS), in a
// file that holds their dimids.
TEST_F(Netcdf3CheckTest, RefusesMoreDimensionsThanNetcdfAllows) {
  for (int version : kVersions) {
    SCOPED_TRACE("CDF-" + std::to_string(version));
    const auto file = [version](std::uint64_t rank) {
      HeaderWriter w(version);
      w.raw(std::string("CDF") + static_cast<char>(version));
      w.nonNeg(0);
      w.u32(0x0A);
      w.nonNeg(1);
      w.name("one");
      w.nonNeg(1);
      w.absent();
      w.u32(0x0B);
      w.nonNeg(1);
      w.name("many");
      w.nonNeg(rank);
      for (std::uint64_t k = 0; k < rank; ++k) w.nonNeg(0);
      w.absent();
      w.u32(6);
      w.nonNeg(8);
      w.begin(w.size() + (version == 1 ? 4 : 8));
      w.u64(0);
      return w.bytes();
    };
    auto r = checkNetcdf3Header(write("1024.nc", file(1024)));
    EXPECT_TRUE(r) << r.error().message;
    expectRefused(write("1025.nc", file(1025)),
                  {"variable 1 'many' declares 1025 dimensions, more than NC_MAX_VAR_DIMS (1024)"});
  }
}

TEST_F(Netcdf3CheckTest, RefusesUnknownTagsAndTypes) {
  for (int version : kVersions) {
    SCOPED_TRACE("CDF-" + std::to_string(version));
    const HeaderWriter w = validFile(version);
    expectRefused(write("dimtag.nc", patched(w, w.at("dim_list"), 0x0D, 4)),
                  {"the tag of the dim_list is 0x0000000D, not NC_DIMENSION (0x0000000A), with nelems 2"});
    expectRefused(write("gatttag.nc", patched(w, w.at("gatt_list"), 0x0B, 4)),
                  {"the tag of the gatt_list is 0x0000000B, not NC_ATTRIBUTE (0x0000000C)"});
    expectRefused(write("vartag.nc", patched(w, w.at("var_list"), 0x0A, 4)),
                  {"the tag of the var_list is 0x0000000A, not NC_VARIABLE (0x0000000B)"});
    expectRefused(write("vatttag.nc", patched(w, w.at("var z vatt_list"), 0xFFFFFFFF, 4)),
                  {"the tag of the vatt_list of variable 1 'z' is 0xFFFFFFFF"});
    expectRefused(write("atype.nc", patched(w, w.at("attr count type"), 12, 4)),
                  {"the nc_type of global attribute 4 'count' is 12, not one of CDF-" + std::to_string(version) +
                   "'s types (1 to " + (version == 5 ? "11" : "6") + ")"});
    expectRefused(write("atype0.nc", patched(w, w.at("attr count type"), 0, 4)), {"'count' is 0, not one of"});
    expectRefused(write("vtype.nc", patched(w, w.at("var z type"), 99, 4)), {"the nc_type of variable 1 'z' is 99"});
    // The CDF-5 types are not CDF-1's or CDF-2's.
    const std::string ubyte = patched(w, w.at("attr flags type"), 7, 4);
    if (version == 5) {
      auto r = checkNetcdf3Header(write("ubyte.nc", ubyte));
      EXPECT_TRUE(r) << r.error().message;
    } else {
      expectRefused(write("ubyte.nc", ubyte), {"the nc_type of global attribute 2 'flags' is 7"});
    }
  }
}

TEST_F(Netcdf3CheckTest, RefusesADimidOutOfRange) {
  for (int version : kVersions) {
    SCOPED_TRACE("CDF-" + std::to_string(version));
    const HeaderWriter w = validFile(version);
    const int nb = nonNegBytes(version);
    expectRefused(write("dimid.nc", patched(w, w.at("var z dimid 0"), 2, nb)),
                  {"variable 1 'z' has dimid 2 as its dimension 1, the header declares 2 dimensions (dimids 0 to 1)"});
    expectRefused(
        write("dimid_neg.nc", patched(w, w.at("var z dimid 0") + static_cast<std::size_t>(nb), 0xFFFFFFFF, nb)),
        {"has dimid 4294967295 as its dimension 2"});
    auto r = checkNetcdf3Header(write("dimid_ok.nc", patched(w, w.at("var z dimid 0"), 1, nb)));
    EXPECT_TRUE(r) << r.error().message;  // (x, x): a valid header
  }
}

TEST_F(Netcdf3CheckTest, RefusesANameLongerThanNcMaxName) {
  for (int version : kVersions) {
    SCOPED_TRACE("CDF-" + std::to_string(version));
    const HeaderWriter w = validFile(version);
    const int nb = nonNegBytes(version);
    expectRefused(write("dimname.nc", patched(w, w.at("dim y"), 1000, nb)),
                  {"the name of dimension 1 is 1000 bytes long, more than NC_MAX_NAME (256)"});
    expectRefused(write("attname.nc", patched(w, w.at("attr units"), 1000, nb)),
                  {"the name of attribute 1 of variable 1 'z' is 1000 bytes long"});
    expectRefused(write("varname.nc", patched(w, w.at("var z"), 257, nb)),
                  {"the name of variable 1 is 257 bytes long"});
    expectRefused(write("gattname.nc", patched(w, w.at("attr title"), 0xFFFFFFFF, nb)),
                  {"the name of global attribute 1 is 4294967295 bytes long"});
  }
}

// A name of NC_MAX_NAME bytes is the longest there is, and passes.
TEST_F(Netcdf3CheckTest, AcceptsANameOfNcMaxName) {
  HeaderWriter w(1);
  w.raw(std::string("CDF\x01", 4));
  w.nonNeg(0);
  w.u32(0x0A);
  w.nonNeg(1);
  w.name(std::string(256, 'd'));
  w.nonNeg(1);
  w.absent();
  w.absent();
  auto r = checkNetcdf3Header(write("maxname.nc", w.bytes()));
  EXPECT_TRUE(r) << r.error().message;
}

}  // namespace
}  // namespace magvis::io
