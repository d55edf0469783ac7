// Survey XYZ to the flat layout (io/xyz_convert.hpp): a generated file with
// comments, dummies, several lines and every mapped SGL column converts to
// MagNav.jl's names with the same numbers; --lines selects; Geosoft line
// headers stand in for a LINE column; bad lines stop it with their number and
// leave no output.
#include "magvis/io/xyz_convert.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "magvis/io/flat_table.hpp"
#include "magvis/io/h5.hpp"

namespace magvis::io {
namespace {

namespace fs = std::filesystem;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// The SGL columns and the names they must become (docs/file-formats.md).
const std::vector<std::pair<std::string, std::string>> kMapped{{"LINE", "line"},
                                                               {"FLIGHT", "flight"},
                                                               {"TIME", "tt"},
                                                               {"UTM-X", "utm_x"},
                                                               {"UTM-Y", "utm_y"},
                                                               {"UTM-Z", "utm_z"},
                                                               {"MSL-Z", "msl"},
                                                               {"LAT", "lat"},
                                                               {"LONG", "lon"},
                                                               {"BARO", "baro"},
                                                               {"RADAR", "radar"},
                                                               {"TOPO", "topo"},
                                                               {"DEM", "dem"},
                                                               {"DRAPE", "drape"},
                                                               {"PITCH", "pitch"},
                                                               {"ROLL", "roll"},
                                                               {"AZIMUTH", "yaw"},
                                                               {"DIURNAL", "diurnal"},
                                                               {"COMPMAG1", "mag_1_c"},
                                                               {"LAGMAG1", "mag_1_lag"},
                                                               {"DCMAG1", "mag_1_dc"},
                                                               {"IGRFMAG1", "mag_1_igrf"},
                                                               {"UNCOMPMAG1", "mag_1_uc"},
                                                               {"UNCOMPMAG2", "mag_2_uc"},
                                                               {"UNCOMPMAG3", "mag_3_uc"},
                                                               {"UNCOMPMAG4", "mag_4_uc"},
                                                               {"UNCOMPMAG5", "mag_5_uc"},
                                                               {"FLUXA_X", "flux_a_x"},
                                                               {"FLUXA_TOT", "flux_a_t"},
                                                               {"FLUXB_X", "flux_b_x"},
                                                               {"FLUXB_Y", "flux_b_y"},
                                                               {"FLUXB_Z", "flux_b_z"},
                                                               {"FLUXB_TOT", "flux_b_t"},
                                                               {"FLUXC_Z", "flux_c_z"},
                                                               {"FLUXD_TOT", "flux_d_t"},
                                                               {"OGS_MAG", "ogs_mag"},
                                                               {"OGS_HGT", "ogs_alt"},
                                                               {"INS_ACC_X", "ins_acc_x"},
                                                               {"INS_WANDER", "ins_wander"},
                                                               {"INS_LAT", "ins_lat"},
                                                               {"INS_LON", "ins_lon"},
                                                               {"INS_HGT", "ins_alt"},
                                                               {"INS_VEL_N", "ins_vn"},
                                                               {"INS_VEL_W", "ins_vw"},
                                                               {"INS_VEL_V", "ins_vu"},
                                                               {"PITCHRT", "pitch_rt"},
                                                               {"LONG_ACC", "lon_acc"},
                                                               {"NORM_ACC", "alt_acc"},
                                                               {"TRUE_AS", "tas"},
                                                               {"TOT_P", "total_p"},
                                                               {"CUR_ACLo", "cur_ac_lo"},
                                                               {"CUR_IHTR", "cur_heat"},
                                                               {"CUR_BAT1", "cur_bat_1"},
                                                               {"V_BAT2", "vol_bat_2"},
                                                               {"V_RESn", "vol_res_n"},
                                                               {"V_SERVO", "vol_srvo"},
                                                               {"MyOwnColumn", "myowncolumn"}};

class XyzTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("magvis_xyz_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& n) const { return (dir_ / n).string(); }
  fs::path dir_;
};

// Rows of three lines, every 7th value a dummy; returns the values written (NaN for dummies).
std::vector<std::vector<double>> writeXyz(const std::string& p) {
  std::ofstream f(p);
  f << "/ ------------------------------------------\n/ SGL survey, generated for a test\n/\n/ ";
  for (const auto& c : kMapped) f << "  " << c.first;
  f << "\n";
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-5e4, 5e4);
  std::vector<std::vector<double>> rows;
  const double lines[] = {1003.01, 1003.02, 1003.04};
  int k = 0;
  for (double line : lines) {
    if (k > 0) f << "/ line " << line << " starts\n";  // comments after the data began are only comments
    for (int i = 0; i < 40; ++i, ++k) {
      std::vector<double> r;
      char buf[40];
      for (std::size_t c = 0; c < kMapped.size(); ++c) {
        double v = c == 0 ? line : c == 2 ? 1000.0 + 0.1 * k : u(rng);
        const bool dummy = c > 2 && (k * 31 + static_cast<int>(c)) % 7 == 0;
        if (dummy) {
          f << " *";
          v = std::nan("");
        } else {
          std::snprintf(buf, sizeof buf, " %.17g", v);
          f << buf;
        }
        r.push_back(v);
      }
      f << (k % 5 == 0 ? "\r\n" : "\n");  // CRLF now and then
      rows.push_back(r);
    }
  }
  return rows;
}

TEST_F(XyzTest, EveryMappedColumnConvertsWithTheSameNumbers) {
  const auto rows = writeXyz(path("flight.xyz"));
  auto s = convertXyz(path("flight.xyz"), path("flight.h5"), XyzOptions{{}, 16, {}});  // chunks of 16 rows
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->rows, 120u);
  EXPECT_EQ(s->lines, (std::vector<std::string>{"1003.01", "1003.02", "1003.04"}));
  std::uint64_t dummies = 0;
  for (const auto& r : rows)
    for (double v : r) dummies += std::isnan(v);
  EXPECT_EQ(s->dummies, dummies);
  EXPECT_FALSE(fs::exists(path("flight.h5.partial")));
  auto t = FlatTable::open(path("flight.h5"));
  ASSERT_TRUE(t) << t.error().message;
  ASSERT_EQ(s->columns.size(), kMapped.size());
  for (std::size_t c = 0; c < kMapped.size(); ++c) {
    EXPECT_EQ(s->columns[c].second, kMapped[c].second) << kMapped[c].first;
    EXPECT_EQ(xyzFieldName(kMapped[c].first), kMapped[c].second);
    auto col = t->column(kMapped[c].second);
    ASSERT_TRUE(col) << col.error().message;
    ASSERT_EQ(col->size(), 120);
    for (Eigen::Index i = 0; i < col->size(); ++i) {
      const double want = rows[static_cast<std::size_t>(i)][c];
      if (std::isnan(want))
        EXPECT_TRUE(std::isnan((*col)[i])) << kMapped[c].first << " row " << i;
      else
        EXPECT_EQ((*col)[i], want) << kMapped[c].first << " row " << i;
    }
  }
}

TEST_F(XyzTest, LinesAreSelectedAndLineHeadersStandInForALineColumn) {
  writeXyz(path("flight.xyz"));
  auto s = convertXyz(path("flight.xyz"), path("sel.h5"), XyzOptions{{"1003.02", "1003.040"}, 65536, {}});
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->rows, 80u);
  EXPECT_EQ(s->rows_skipped, 40u);
  EXPECT_EQ(s->lines, (std::vector<std::string>{"1003.02", "1003.04"}));
  // Geosoft's own layout: no LINE column, "Line N" headers.
  {
    std::ofstream f(path("geosoft.xyz"));
    f << "/ TIME MAG\nLine 10\n1.0 50000.5\n2.0 *\nTie 90.5\n3.0 50002.25\n";
  }
  auto g = convertXyz(path("geosoft.xyz"), path("geosoft.h5"));
  ASSERT_TRUE(g) << g.error().message;
  auto t = FlatTable::open(path("geosoft.h5"));
  ASSERT_TRUE(t);
  auto line = t->column("line");
  ASSERT_TRUE(line) << line.error().message;
  EXPECT_EQ(*line, (VecX(3) << 10.0, 10.0, 90.5).finished());
  EXPECT_TRUE(std::isnan((*t->column("mag"))[1]));
}

// GIVEN 10 000 data lines and an earlier output WHEN the stop predicate turns
// true at its first question (input line 4096) THEN the conversion returns
// incomplete, the earlier output is untouched, and OUT.partial is a valid
// file with the 4093 rows before that line and complete = 0.
TEST_F(XyzTest, AStopLeavesTheRowsSoFarInAValidPartialFile) {
  {
    std::ofstream f(path("long.xyz"));
    f << "/ TIME MAG\nLine 10\n";
    for (int i = 0; i < 10000; ++i) f << i << ' ' << 50000 + i << '\n';
  }
  { std::ofstream(path("long.h5")) << "earlier\n"; }
  XyzOptions o;
  int asked = 0;
  o.stop = [&asked] { return ++asked >= 1; };
  auto r = convertXyz(path("long.xyz"), path("long.h5"), o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(r->complete);
  EXPECT_EQ(r->written, path("long.h5.partial"));
  EXPECT_EQ(r->rows, 4093u);  // lines 3 .. 4095
  std::ifstream earlier(path("long.h5"));
  std::string text;
  std::getline(earlier, text);
  EXPECT_EQ(text, "earlier");
  auto h = H5File::open(path("long.h5.partial"));
  ASSERT_TRUE(h) << h.error().message;
  auto c = h->readScalarAttribute("/", "complete");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(*c, 0.0);
  auto tt = h->read("/tt");
  ASSERT_TRUE(tt) << tt.error().message;
  ASSERT_EQ(tt->dims, (std::vector<std::size_t>{4093}));
  EXPECT_EQ(tt->data.back(), 4092.0);
}

TEST_F(XyzTest, BadLinesStopItWithTheirNumberAndLeaveNoOutput) {
  const auto attempt = [&](const std::string& text) {
    { std::ofstream(path("bad.xyz")) << text; }
    auto r = convertXyz(path("bad.xyz"), path("bad.h5"));
    EXPECT_FALSE(fs::exists(path("bad.h5")));
    EXPECT_FALSE(fs::exists(path("bad.h5.partial")));
    return r ? std::string() : r.error().message;
  };
  const std::string p = path("bad.xyz");
  std::string e = attempt("/ TIME LAT\n1 2\n3 4x\n");
  EXPECT_TRUE(contains(e, p + ": line 3, column 'LAT': '4x' is not a number")) << e;
  e = attempt("/ TIME LAT\n1 2\n3\n");
  EXPECT_TRUE(contains(e, p + ": line 3 has 1 values, the column names 2")) << e;
  e = attempt("1 2\n");
  EXPECT_TRUE(contains(e, p + ": line 1: data before any column names")) << e;
  e = attempt("/ TIME LAT\n1 2\nGARBAGE here\n");
  EXPECT_TRUE(contains(e, p + ": line 3: 'GARBAGE here' is neither a comment")) << e;
  e = attempt("/ TIME time\n1 2\n");
  EXPECT_TRUE(contains(e, "columns 'time' and an earlier one both become 'tt'")) << e;
  // Found by fuzz_xyz: a column "TIM/X" became the dataset path /tim/x (a
  // group /tim), and the converted file had a column that did not read.
  e = attempt("/ TIM/X LAT\n1 2\n");
  EXPECT_TRUE(contains(e, p + ": line 2: the column names before it include 'TIM/X', which cannot name a dataset"))
      << e;
  e = attempt("/ . LAT\n1 2\n");
  EXPECT_TRUE(contains(e, "include '.', which cannot name a dataset")) << e;
  // An existing output is left alone when the conversion fails.
  { std::ofstream(path("bad.h5")) << "old"; }
  { std::ofstream(path("bad.xyz")) << "/ TIME\n1\nx\n"; }
  EXPECT_FALSE(convertXyz(path("bad.xyz"), path("bad.h5")));
  std::ifstream old(path("bad.h5"));
  std::string content;
  old >> content;
  EXPECT_EQ(content, "old");
}

}  // namespace
}  // namespace magvis::io
