// Solution files (io/solution_writer.hpp): every row in the HDF5 /solution
// table with its 23 named columns, more rows than one chunk; the CSV keeps
// every k-th row with angles in degrees; unwritable paths are refused naming
// the path.
#include "magvis/io/solution_writer.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"

namespace magvis::io {
namespace {

namespace fs = std::filesystem;

class SolutionWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("magvis_solution_writer_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

/// Row i: every field a distinct function of i; the innovation NaN in row 0
/// (before the first magnetometer update).
struct SolutionRow {
  Solution s;
  Vec3 euler_rad;
  double mag_innovation_nT = std::nan(""), mag_sqrt_s_nT = std::nan("");
  // The fields as the file has them.
  Time t;
  double lat_rad = 0.0, lon_rad = 0.0, h_m = 0.0, mag_bias_nT = 0.0;
  Vec3 v_eb_n;
  Vec<9> sigma;
  std::uint32_t health = 0;
};

SolutionRow row(int i) {
  SolutionRow r;
  Solution& s = r.s;
  s.t = milliseconds(10 * i);
  s.state.t = s.t;
  s.state.lla = {0.68 + 1e-7 * i, -1.66 - 2e-7 * i, 300.0 + 0.5 * i};
  s.state.v_eb_n = Vec3(60.0 + (i % 50), -1.0, 0.25 * (i % 7));
  s.state.q_n_b = Quat(geo::eulerToDcm(0.01 * (i % 100), -0.02, 0.5 + 1e-4 * i)).normalized();
  for (int k = 0; k < kFilterStates; ++k) s.sigma[k] = 0.1 * (k + 1) + 1e-4 * i;
  s.mag_bias_nT = -3.5 + 0.01 * i;
  s.health = static_cast<std::uint32_t>(i % 4);
  if (i > 0) {
    r.mag_innovation_nT = 0.2 * i - 1.0;
    r.mag_sqrt_s_nT = 0.4 + 0.001 * i;
  }
  r.euler_rad = geo::dcmToEuler(s.state.C_n_b());
  EXPECT_LT((r.euler_rad - Vec3(0.01 * (i % 100), -0.02, 0.5 + 1e-4 * i)).norm(), 1e-12);
  r.t = s.t;
  r.lat_rad = s.state.lla.lat_rad;
  r.lon_rad = s.state.lla.lon_rad;
  r.h_m = s.state.lla.h_m;
  r.v_eb_n = s.state.v_eb_n;
  r.sigma = s.sigma.head<9>();
  r.mag_bias_nT = s.mag_bias_nT;
  r.health = s.health;
  return r;
}

Result<void> put(SolutionWriter& w, const SolutionRow& r) { return w.write(r.s, r.mag_innovation_nT, r.mag_sqrt_s_nT); }

std::vector<double> expectedColumns(const SolutionRow& r) {
  std::vector<double> v{r.t.seconds(), r.lat_rad,    r.lon_rad,       r.h_m,           r.v_eb_n.x(),
                        r.v_eb_n.y(),  r.v_eb_n.z(), r.euler_rad.x(), r.euler_rad.y(), r.euler_rad.z()};
  for (int k = 0; k < 9; ++k) v.push_back(r.sigma[k]);
  v.push_back(r.mag_bias_nT);
  v.push_back(static_cast<double>(r.health));
  v.push_back(r.mag_innovation_nT);
  v.push_back(r.mag_sqrt_s_nT);
  return v;
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, sep)) out.push_back(cell);
  return out;
}

// GIVEN 5000 rows (more than the 4096-row chunk) and a CSV of every 1000th
// THEN the HDF5 table has all of them, bit for bit, and the column names; the
//      CSV has rows 0, 1000, …, 4000 with angles in degrees to 10 digits.
TEST_F(SolutionWriterTest, EveryRowInTheTableAndEveryKthInTheCsv) {
  const int n = 5000;
  {
    auto w = SolutionWriter::create(path("sol.h5"), path("sol.csv"), 1000);
    ASSERT_TRUE(w) << w.error().message;
    for (int i = 0; i < n; ++i) ASSERT_TRUE(put(**w, row(i)));
    EXPECT_EQ((*w)->rows(), static_cast<std::size_t>(n));
    ASSERT_TRUE((*w)->finish());
  }
  auto f = H5File::open(path("sol.h5"));
  ASSERT_TRUE(f) << f.error().message;
  auto fmt = f->readStringAttribute("/", "format");
  ASSERT_TRUE(fmt);
  EXPECT_EQ(*fmt, "magvis-solution");
  auto cols = f->readStringAttribute("/solution", "columns");
  ASSERT_TRUE(cols);
  EXPECT_EQ(*cols,
            "t_s,lat_rad,lon_rad,h_m,vn,ve,vd,roll,pitch,yaw,sigma_n_m,sigma_e_m,sigma_d_m,sigma_vn,sigma_ve,sigma_vd,"
            "sigma_roll,sigma_pitch,sigma_yaw,mag_bias_nT,health,mag_innovation_nT,mag_sqrt_s_nT");
  auto a = f->read("/solution");
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->dims, (std::vector<std::size_t>{static_cast<std::size_t>(n), 23}));
  for (int i : {0, 1, 2047, 4095, 4096, 4999}) {
    const std::vector<double> e = expectedColumns(row(i));
    for (std::size_t k = 0; k < 23; ++k) {
      const double v = a->data[static_cast<std::size_t>(i) * 23 + k];
      if (std::isnan(e[k]))
        EXPECT_TRUE(std::isnan(v)) << "row " << i << ", column " << k;
      else
        EXPECT_EQ(v, e[k]) << "row " << i << ", column " << k;
    }
  }

  std::ifstream csv(path("sol.csv"));
  ASSERT_TRUE(csv);
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  const std::vector<std::string> header = split(line, ',');
  ASSERT_EQ(header.size(), 23u);
  EXPECT_EQ(header[1], "lat_deg");
  EXPECT_EQ(header[7], "roll_deg");
  EXPECT_EQ(header[16], "sigma_roll_deg");
  std::vector<std::vector<std::string>> rows;
  while (std::getline(csv, line)) rows.push_back(split(line, ','));
  ASSERT_EQ(rows.size(), 5u);
  const double d = constants::kRadToDeg;
  for (std::size_t j = 0; j < rows.size(); ++j) {
    const SolutionRow r = row(static_cast<int>(1000 * j));
    ASSERT_EQ(rows[j].size(), 23u) << "CSV row " << j;
    // 10 significant digits.
    EXPECT_NEAR(std::stod(rows[j][0]), r.t.seconds(), 1e-9 * std::max(1.0, r.t.seconds()));
    EXPECT_NEAR(std::stod(rows[j][1]), r.lat_rad * d, 1e-9 * std::abs(r.lat_rad * d));
    EXPECT_NEAR(std::stod(rows[j][3]), r.h_m, 1e-9 * r.h_m);
    EXPECT_NEAR(std::stod(rows[j][9]), r.euler_rad.z() * d, 1e-9 * std::abs(r.euler_rad.z() * d));
    EXPECT_NEAR(std::stod(rows[j][12]), r.sigma[2], 1e-9);                       // metres stay metres
    EXPECT_NEAR(std::stod(rows[j][18]), r.sigma[8] * d, 1e-9 * r.sigma[8] * d);  // tilt σ in degrees
    EXPECT_EQ(rows[j][20], std::to_string(r.health));
  }
  EXPECT_EQ(rows[0][21], "nan");  // no magnetometer update yet
  EXPECT_NEAR(std::stod(rows[1][21]), row(1000).mag_innovation_nT, 1e-9 * 199.0);
}

TEST_F(SolutionWriterTest, NoCsvWhenEveryIsZero) {
  {
    auto w = SolutionWriter::create(path("only.h5"), path("none.csv"), 0);
    ASSERT_TRUE(w) << w.error().message;
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(put(**w, row(i)));
    ASSERT_TRUE((*w)->finish());
  }
  EXPECT_FALSE(fs::exists(path("none.csv")));
  auto f = H5File::open(path("only.h5"));
  ASSERT_TRUE(f);
  auto a = f->read("/solution");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->dims, (std::vector<std::size_t>{3, 23}));
  EXPECT_EQ(a->data[2 * 23 + 3], row(2).h_m);
}

// GIVEN a writer with rows WHEN it is destroyed without finish() (a failed
// or abandoned run) THEN there is neither solution file, under its name or
// its partial one; before finish() only the partial names exist.
TEST_F(SolutionWriterTest, NoFileUnderItsNameBeforeFinish) {
  {
    auto w = SolutionWriter::create(path("cut.h5"), path("cut.csv"), 1);
    ASSERT_TRUE(w) << w.error().message;
    for (int i = 0; i < 10; ++i) ASSERT_TRUE(put(**w, row(i)));
    EXPECT_TRUE(fs::exists(path("cut.h5.partial")));
    EXPECT_TRUE(fs::exists(path("cut.csv.partial")));
    EXPECT_FALSE(fs::exists(path("cut.h5")));
    EXPECT_FALSE(fs::exists(path("cut.csv")));
  }
  for (const char* n : {"cut.h5", "cut.csv", "cut.h5.partial", "cut.csv.partial"})
    EXPECT_FALSE(fs::exists(path(n))) << n;
}

TEST_F(SolutionWriterTest, RefusesUnwritablePathsNamingThem) {
  const std::string h5 = path("missing_dir/sol.h5");
  auto a = SolutionWriter::create(h5, "", 0);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find(h5), std::string::npos) << a.error().message;
  const std::string csv = path("missing_dir/sol.csv");
  auto b = SolutionWriter::create(path("ok.h5"), csv, 10);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find(csv + ": cannot open for writing"), std::string::npos) << b.error().message;
}

}  // namespace
}  // namespace magvis::io
