// Flat flight tables in HDF5, CSV and MATLAB v5 (io/flat_table.hpp): the same
// columns written in each read back bit for bit; MagNav.jl's MATLAB-companion
// structs (traj, ins_data); CSV refusals with the line and the column.
#include "magvis/io/flat_table.hpp"

#include <gtest/gtest.h>
#include <matio.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "magvis/io/flat_flight.hpp"

namespace magvis::io {
namespace {

namespace fs = std::filesystem;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

class FlatTableTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("magvis_flat_table_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& n) const { return (dir_ / n).string(); }
  fs::path dir_;
};

// Doubles of every exponent, signs, subnormals, NaN and ±inf.
FlatColumns awkwardColumns() {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> e(-300, 300);
  const int n = 257;
  FlatColumns f;
  f.tt = VecX::LinSpaced(n, 1000.0, 1025.6);
  VecX a(n), b(n);
  for (int i = 0; i < n; ++i) {
    a[i] = u(rng) * std::pow(10.0, e(rng));
    b[i] = 39.1 + 1e-7 * i + u(rng) * 1e-13;
  }
  a[3] = std::numeric_limits<double>::quiet_NaN();
  a[4] = std::numeric_limits<double>::infinity();
  a[5] = -std::numeric_limits<double>::infinity();
  a[6] = std::numeric_limits<double>::denorm_min();
  a[7] = -0.0;
  f.columns = {{"mag_1_c", a}, {"lat", b}};
  return f;
}

bool sameBits(const VecX& x, const VecX& y) {
  if (x.size() != y.size()) return false;
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!(std::isnan(x[i]) && std::isnan(y[i])) && std::memcmp(&x[i], &y[i], sizeof(double)) != 0) return false;
  return true;
}

TEST_F(FlatTableTest, TheSameColumnsInEveryFormatReadBackBitForBit) {
  const FlatColumns f = awkwardColumns();
  for (const char* name : {"f.h5", "f.csv", "f.mat", "F.CSV"}) {
    ASSERT_TRUE(writeFlatColumns(path(name), f)) << name;
    auto t = FlatTable::open(path(name));
    ASSERT_TRUE(t) << t.error().message;
    const FlatFormat want = flatFormatFor(name);
    EXPECT_EQ(t->format(), want) << name;
    EXPECT_EQ(t->names(), (std::vector<std::string>{"lat", "mag_1_c", "tt"})) << name;
    auto r = readFlatColumns(path(name), {"mag_1_c", "lat"});
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_TRUE(sameBits(r->tt, f.tt)) << name;
    EXPECT_TRUE(sameBits((*r)["mag_1_c"], f.columns[0].second)) << name;
    EXPECT_TRUE(sameBits((*r)["lat"], f.columns[1].second)) << name;
  }
  // Told apart by content, not by name: a CSV file called .h5 reads as CSV.
  fs::copy_file(path("f.csv"), path("csv_named.h5"));
  auto t = FlatTable::open(path("csv_named.h5"));
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_EQ(t->format(), FlatFormat::kCsv);
}

// MagNav.jl's MATLAB companion writes struct traj (the truth, by name) and
// struct ins_data (the INS without the ins_ prefix).
// Found by fuzz_flight_flat: matio allocates the byte count a MATLAB data
// element declares before reading it (4 GiB asked for by one corrupt tag in a
// 3 KB file). The tags are checked first: an element larger than what holds
// it is refused naming the file, its offset and its count.
TEST_F(FlatTableTest, MatlabElementLargerThanTheFileIsRefused) {
  const std::string p = path("flight.mat");
  ASSERT_TRUE(writeFlatTable(p, FlatFormat::kMat5,
                             {{"tt", VecX::LinSpaced(4, 0.0, 0.3)}, {"mag_1_c", VecX::Constant(4, 51000.0)}}));
  ASSERT_TRUE(FlatTable::open(p));
  {
    // The first variable's dimensions element (tag at 152: type 5, 8 bytes)
    // now declares 0xFFFFF708 bytes.
    std::fstream f(p, std::ios::binary | std::ios::in | std::ios::out);
    char tag[8];
    f.seekg(152);
    f.read(tag, 8);
    ASSERT_EQ(tag[0], 5);
    const unsigned char count[4] = {0x08, 0xF7, 0xFF, 0xFF};
    f.seekp(156);
    f.write(reinterpret_cast<const char*>(count), 4);
  }
  auto t = FlatTable::open(p);
  ASSERT_FALSE(t);
  EXPECT_TRUE(contains(t.error().message, p + ": MATLAB data element at offset 152 declares 4294965000 bytes, "))
      << t.error().message;
  EXPECT_TRUE(contains(t.error().message, " remain in the matrix holding it")) << t.error().message;
}

// Found by fuzz_flight_flat (after the tags were checked): matio allocates
// the product of a matrix's dimensions before reading its values (1.4 TB
// asked for); dimensions with more values than the matrix's bytes are refused.
TEST_F(FlatTableTest, MatlabDimensionsLargerThanTheMatrixAreRefused) {
  const std::string p = path("flight.mat");
  ASSERT_TRUE(writeFlatTable(p, FlatFormat::kMat5,
                             {{"tt", VecX::LinSpaced(4, 0.0, 0.3)}, {"mag_1_c", VecX::Constant(4, 51000.0)}}));
  {
    // The first variable's dimensions (4, 1) at 160 become (2147483647, 1).
    std::fstream f(p, std::ios::binary | std::ios::in | std::ios::out);
    const unsigned char rows[4] = {0xFF, 0xFF, 0xFF, 0x7F};
    f.seekp(160);
    f.write(reinterpret_cast<const char*>(rows), 4);
  }
  auto t = FlatTable::open(p);
  ASSERT_FALSE(t);
  EXPECT_TRUE(contains(t.error().message, p + ": MATLAB matrix at offset 128 declares dimensions 2147483647 x 1 in "))
      << t.error().message;
}

TEST_F(FlatTableTest, MagnavMatlabStructsReadAsColumns) {
  const std::string p = path("companion.mat");
  {
    mat_t* mat = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT5);
    ASSERT_NE(mat, nullptr);
    double tt[3] = {0.0, 0.1, 0.2}, lat[3] = {39.1, 39.2, 39.3}, ilat[3] = {39.15, 39.25, 39.35};
    std::size_t d3[2] = {3, 1}, d1[2] = {1, 1};
    const char* traj_fields[] = {"tt", "lat"};
    const char* ins_fields[] = {"lat"};
    matvar_t* traj = Mat_VarCreateStruct("traj", 2, d1, traj_fields, 2);
    Mat_VarSetStructFieldByName(traj, "tt", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d3, tt, 0));
    Mat_VarSetStructFieldByName(traj, "lat", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d3, lat, 0));
    matvar_t* ins = Mat_VarCreateStruct("ins_data", 2, d1, ins_fields, 1);
    Mat_VarSetStructFieldByName(ins, "lat", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d3, ilat, 0));
    ASSERT_EQ(Mat_VarWrite(mat, traj, MAT_COMPRESSION_NONE), 0);
    ASSERT_EQ(Mat_VarWrite(mat, ins, MAT_COMPRESSION_NONE), 0);
    Mat_VarFree(traj);
    Mat_VarFree(ins);
    Mat_Close(mat);
  }
  auto r = readFlatColumns(p, {"lat", "ins_lat"});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->tt[2], 0.2);
  EXPECT_EQ((*r)["lat"][1], 39.2);
  EXPECT_EQ((*r)["ins_lat"][2], 39.35);
}

TEST_F(FlatTableTest, CsvRefusalsNameTheLineAndTheColumn) {
  const auto write = [&](const std::string& text) {
    std::ofstream(path("bad.csv")) << text;
    auto t = FlatTable::open(path("bad.csv"));
    return t ? std::string() : t.error().message;
  };
  const std::string p = path("bad.csv");
  std::string e = write("tt,lat\n0,39.1\n0.1,39.1x\n");
  EXPECT_TRUE(contains(e, p + ": line 3, column 'lat': '39.1x' is not a number")) << e;
  e = write("tt,lat\n0,39.1,7\n");
  EXPECT_TRUE(contains(e, p + ": line 2 has 3 fields, the header 2")) << e;
  e = write("tt,lat,tt\n");
  EXPECT_TRUE(contains(e, "column 'tt' is named twice")) << e;
  e = write("tt,,lat\n");
  EXPECT_TRUE(contains(e, "column 2 of the header has no name")) << e;
  e = write("\n\n");
  EXPECT_TRUE(contains(e, "no header row")) << e;
  // Empty fields and NaN in any case are NaN; CRLF line ends and blank lines are fine.
  EXPECT_EQ(write("tt,lat\r\n0,\r\n\r\n0.1,nan\r\n0.2,NaN\r\n"), "");
  auto r = readFlatColumns(p, {"lat"});
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->tt.size(), 3);
  EXPECT_TRUE(std::isnan((*r)["lat"][0]) && std::isnan((*r)["lat"][1]) && std::isnan((*r)["lat"][2]));
  auto missing = FlatTable::open(path("none.csv"));
  ASSERT_FALSE(missing);
  EXPECT_TRUE(contains(missing.error().message, path("none.csv") + ": cannot be opened")) << missing.error().message;
}

// GIVEN a CSV written by a tool that starts it with a UTF-8 byte order mark
// (EF BB BF, as spreadsheet exports do) THEN the mark is not part of the
// first column's name: the file reads as the same file without it.
TEST_F(FlatTableTest, CsvWithAUtf8ByteOrderMarkReadsAsWithout) {
  std::ofstream(path("bom.csv"), std::ios::binary) << "\xEF\xBB\xBFtt,lat\n0,39.1\n0.1,39.2\n";
  auto t = FlatTable::open(path("bom.csv"));
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_TRUE(t->has("tt"));
  EXPECT_EQ(t->names(), (std::vector<std::string>{"lat", "tt"}));
  auto r = readFlatColumns(path("bom.csv"), {"lat"});
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->tt.size(), 2);
  EXPECT_EQ(r->tt[1], 0.1);
  EXPECT_EQ((*r)["lat"][1], 39.2);
  // Only at the start of the file: elsewhere the bytes are what they are.
  std::ofstream(path("mid.csv"), std::ios::binary) << "tt,\xEF\xBB\xBFlat\n0,39.1\n";
  auto m = FlatTable::open(path("mid.csv"));
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_FALSE(m->has("lat"));
}

}  // namespace
}  // namespace magvis::io
