// `magvis run` on flat flights that carry only an INS solution, end to end
// through the command line, on a simulated flight exported in the MagNav.jl
// layout (`magvis simulate --magnav`).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>
#include <string>

#include "magvis/core/constants.hpp"
#include "magvis/io/flat_flight.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/io/map_file.hpp"
#include "support/run_magvis.hpp"

namespace magvis {

namespace {

namespace fs = std::filesystem;
using test::runMagvis;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A number from summary.json ("key": value); NaN when absent or null.
double jsonValue(const std::string& dir, const std::string& key) {
  std::ifstream f(dir + "/summary.json");
  std::stringstream ss;
  ss << f.rdbuf();
  std::smatch m;
  const std::string s = ss.str();
  if (!std::regex_search(s, m, std::regex("\"" + key + "\": ([-0-9.e+]+)"))) return std::nan("");
  return std::stod(m[1]);
}

// The names of every root dataset of an exported flat file.
const std::vector<std::string> kColumns{
    "alt",     "baro",    "diurnal",   "dt",       "flux_a_t", "flux_a_x", "flux_a_y", "flux_a_z", "igrf", "ins_alt",
    "ins_lat", "ins_lon", "ins_pitch", "ins_roll", "ins_vd",   "ins_ve",   "ins_vn",   "ins_yaw",  "lat",  "line",
    "lon",     "mag_1_c", "mag_1_uc",  "pitch",    "roll",     "vd",       "ve",       "vn",       "yaw"};

std::pair<std::string, VecX>* column(io::FlatColumns& f, const std::string& name) {
  for (auto& c : f.columns)
    if (c.first == name) return &c;
  return nullptr;
}

}  // namespace

class RunFlatTest : public ::testing::Test {
 protected:
  // 1200 s of the ideal scenario (climb, box at 3 km, descent, survey at 300 m; the map is the truth), once.
  static void SetUpTestSuite() {
    dir_ = (fs::temp_directory_path() / ("magvis_run_flat_" + std::to_string(::getpid()))).string();
    fs::create_directories(dir_);
    const auto r = runMagvis("simulate '" MAGVIS_SOURCE_DIR "/scenarios/ideal.yaml' -q --duration 1200 -o '" + dir_ +
                             "/flight.h5' --magnav '" + dir_ + "/magnav.h5'");
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string dir_;
  std::string flat() const { return dir_ + "/magnav.h5"; }
  std::string map() const { return dir_ + "/flight.h5"; }
};
std::string RunFlatTest::dir_;

// GIVEN the MagNav.jl-layout export (free INS, compensated scalar, igrf, diurnal)
// WHEN run open loop THEN the convention is detected and said, every row is
// fused, and the magnetometer-aided solution is at least twice as accurate as
// the INS alone, with a finite CRLB beside it.
TEST_F(RunFlatTest, OpenLoopOnTheMagnavLayoutBeatsTheInsAlone) {
  const auto r = runMagvis("run '" + flat() + "' --map '" + map() + "' --diurnal diurnal -o '" + dir_ + "/open'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "open loop on the INS solution (magvis filter)")) << r.output;
  EXPECT_TRUE(contains(r.output, "convention: MagNav.jl minimal layout (ins_lat/ins_lon in degrees")) << r.output;
  EXPECT_TRUE(contains(r.output, "magnetometer: mag_1_c - igrf - diurnal")) << r.output;
  EXPECT_TRUE(contains(r.output, "ins_solution  fused 12001\n")) << r.output;
  EXPECT_TRUE(contains(r.output, "scalar_mag    fused 12001\n")) << r.output;
  const double drms = jsonValue(dir_ + "/open", "drms_m"), ins = jsonValue(dir_ + "/open", "ins_drms_m");
  std::printf("open loop DRMS %.2f m, INS alone %.2f m, CRLB %.2f m, NEES %.2f\n", drms, ins,
              jsonValue(dir_ + "/open", "crlb_drms_m"), jsonValue(dir_ + "/open", "nees_mean"));
  EXPECT_LT(drms, 0.5 * ins);
  EXPECT_GT(ins, 20.0);
  EXPECT_TRUE(std::isfinite(jsonValue(dir_ + "/open", "crlb_drms_m")));
  EXPECT_TRUE(fs::file_size(dir_ + "/open/errors.csv") > 10000);
}

// GIVEN the same flight rewritten in the SGL convention (radians, north-west-up)
// THEN the run says so and gives the same accuracy to 1e-6.
TEST_F(RunFlatTest, TheSglConventionGivesTheSameSolution) {
  auto f = io::readFlatColumns(flat(), kColumns);
  ASSERT_TRUE(f.ok()) << f.error().message;
  column(*f, "ins_lat")->second *= constants::kDegToRad;
  column(*f, "ins_lon")->second *= constants::kDegToRad;
  auto* ve = column(*f, "ins_ve");
  ve->first = "ins_vw";
  ve->second = -ve->second;
  auto* vd = column(*f, "ins_vd");
  vd->first = "ins_vu";
  vd->second = -vd->second;
  ASSERT_TRUE(io::writeFlatColumns(dir_ + "/sgl.h5", *f).ok());
  const auto a = runMagvis("run '" + flat() + "' --map '" + map() + "' -o '" + dir_ + "/deg'");
  const auto b = runMagvis("run '" + dir_ + "/sgl.h5' --map '" + map() + "' -o '" + dir_ + "/sgl'");
  ASSERT_EQ(a.status, 0) << a.output;
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_TRUE(contains(b.output, "convention: SGL layout (ins_lat/ins_lon in radians, ins_vn/ins_vw/ins_vu)"))
      << b.output;
  const double da = jsonValue(dir_ + "/deg", "drms_m"), db = jsonValue(dir_ + "/sgl", "drms_m");
  EXPECT_NEAR(db, da, 1e-6 * da);
}

// GIVEN the export rewritten as MagNav.jl's minimal layout documents it: no
// velocities (ins_vn, ins_ve, ins_vd and the truth's vn, ve, vd removed), its
// own ins_tt THEN the run says it derived them, reports the CRLB, and its
// open-loop DRMS is within 5 % of the run with them; the same file as CSV and
// as MATLAB v5 gives the same run bit for bit.
TEST_F(RunFlatTest, TheMinimalLayoutWithoutVelocitiesRunsAsWell) {
  auto f = io::readFlatColumns(flat(), kColumns);
  ASSERT_TRUE(f.ok()) << f.error().message;
  io::FlatColumns m;
  m.tt = f->tt;
  for (const auto& c : f->columns)
    if (c.first != "ins_vn" && c.first != "ins_ve" && c.first != "ins_vd" && c.first != "vn" && c.first != "ve" &&
        c.first != "vd")
      m.columns.push_back(c);
  m.columns.emplace_back("ins_tt", f->tt);
  ASSERT_TRUE(io::writeFlatColumns(dir_ + "/minimal.h5", m).ok());
  const auto a = runMagvis("run '" + flat() + "' --map '" + map() + "' -o '" + dir_ + "/with_v'");
  const auto b = runMagvis("run '" + dir_ + "/minimal.h5' --map '" + map() + "' -o '" + dir_ + "/without_v'");
  ASSERT_EQ(a.status, 0) << a.output;
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_TRUE(contains(b.output, "INS velocity: derived from the INS positions by central differences")) << b.output;
  EXPECT_TRUE(contains(b.output, "truth: lat, lon, alt, velocity from the positions, roll, pitch, yaw")) << b.output;
  // The truth's velocity derived too: the CRLB is reported.
  EXPECT_TRUE(std::isfinite(jsonValue(dir_ + "/without_v", "crlb_drms_m")));
  const double da = jsonValue(dir_ + "/with_v", "drms_m"), db = jsonValue(dir_ + "/without_v", "drms_m");
  std::printf("open loop DRMS with the INS velocities %.3f m, derived from the positions %.3f m (%+.2f %%)\n", da, db,
              100.0 * (db / da - 1.0));
  EXPECT_NEAR(db, da, 0.05 * da);
  // The same minimal flight as CSV and as MATLAB v5: the same run, bit for bit.
  ASSERT_TRUE(io::writeFlatColumns(dir_ + "/minimal.csv", m).ok());
  ASSERT_TRUE(io::writeFlatColumns(dir_ + "/minimal.mat", m).ok());
  const auto read = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  for (const char* ext : {"csv", "mat"}) {
    const std::string out = dir_ + "/without_v_" + ext;
    const auto c = runMagvis("run '" + dir_ + "/minimal." + ext + "' --map '" + map() + "' -o '" + out + "'");
    ASSERT_EQ(c.status, 0) << c.output;
    EXPECT_EQ(jsonValue(out, "drms_m"), db) << ext;
    EXPECT_EQ(read(out + "/errors.csv"), read(dir_ + "/without_v/errors.csv")) << ext;
    EXPECT_EQ(read(out + "/solution.csv"), read(dir_ + "/without_v/solution.csv")) << ext;
  }
}

// GIVEN the flight's map written as a MagNav.jl HDF5 map, a CSV folder and a
// MATLAB v5 file THEN the three runs are the same, bit for bit.
TEST_F(RunFlatTest, TheSameMapAsHdf5CsvFolderAndMatGivesTheSameRun) {
  auto m = io::readFlightMap(map());
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_TRUE(io::writeMapH5(dir_ + "/map.h5", *m));
  ASSERT_TRUE(io::writeMapCsv(dir_ + "/map_csv", *m));
  ASSERT_TRUE(io::writeMapMat(dir_ + "/map.mat", *m));
  const auto read = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  std::string first;
  for (const char* name : {"map.h5", "map_csv", "map.mat"}) {
    const std::string out = dir_ + "/map_run_" + name;
    const auto r = runMagvis("run '" + flat() + "' --map '" + dir_ + "/" + name + "' -o '" + out + "'");
    ASSERT_EQ(r.status, 0) << r.output;
    const std::string errors = read(out + "/errors.csv");
    EXPECT_GT(errors.size(), 10000u) << name;
    if (first.empty())
      first = errors;
    else
      EXPECT_EQ(errors, first) << name;
  }
}

// GIVEN NaN magnetometer values, a NaN INS row, two rows swapped (late by one
// row, inside the 2 s horizon), a row 10 s in the past and a 5 s gap
// THEN the swapped rows are fused at their own times, the others rejected and
// counted by reason, and the run goes on.
TEST_F(RunFlatTest, BadRowsAreCountedAndTheRunGoesOn) {
  auto f = io::readFlatColumns(flat(), kColumns);
  ASSERT_TRUE(f.ok()) << f.error().message;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 5000; i < 5003; ++i) column(*f, "mag_1_c")->second[i] = nan;
  column(*f, "ins_vn")->second[6000] = nan;
  std::swap(f->tt[7000], f->tt[7001]);
  f->tt[9000] -= 10.0;
  // The gap: rows 8000..8049 removed from every column.
  const auto drop = [](VecX& v) {
    VecX out(v.size() - 50);
    out << v.head(8000), v.tail(v.size() - 8050);
    v = out;
  };
  drop(f->tt);
  for (auto& c : f->columns) drop(c.second);
  ASSERT_TRUE(io::writeFlatColumns(dir_ + "/bad.h5", *f).ok());
  const auto r = runMagvis("run '" + dir_ + "/bad.h5' --map '" + map() + "' -o '" + dir_ + "/bad'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "ins_solution  fused 11949, non_finite 1, out_of_horizon 1\n")) << r.output;
  EXPECT_TRUE(contains(r.output, "scalar_mag    fused 11947, non_finite 3, out_of_horizon 1\n")) << r.output;
  EXPECT_TRUE(contains(r.output, "baro          fused 11950, out_of_horizon 1\n")) << r.output;
  EXPECT_TRUE(std::isfinite(jsonValue(dir_ + "/bad", "drms_m")));
  EXPECT_LT(jsonValue(dir_ + "/bad", "final_err_m"), 50.0);
}

// GIVEN --mode magnav THEN MagNav.jl's 18-state EKF runs in its own update
// order over every row and reports its accuracy and real-time factor.
TEST_F(RunFlatTest, MagnavCompatRunsOverEveryRow) {
  const auto r = runMagvis("run '" + flat() + "' --map '" + map() + "' --diurnal diurnal --mode magnav -o '" + dir_ +
                           "/mn'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "MagnavCompat: MagNav.jl's 18-state EKF")) << r.output;
  EXPECT_TRUE(contains(r.output, "ins_solution  fused 12001\n")) << r.output;
  EXPECT_TRUE(contains(r.output, "scalar_mag    fused 12001\n")) << r.output;
  EXPECT_EQ(jsonValue(dir_ + "/mn", "nees_dof"), 2.0);
  EXPECT_GT(jsonValue(dir_ + "/mn", "realtime_factor"), 1.0);
  // MagNav.jl's filter has no gate: it is not held to magvis's accuracy here,
  // only to converge again on the survey lines.
  EXPECT_LT(jsonValue(dir_ + "/mn", "final_err_m"), 60.0);
}

TEST_F(RunFlatTest, ClosedLoopOnAFlatFileIsRefused) {
  const auto r = runMagvis("run '" + flat() + "' --map '" + map() + "' --mode closed -o '" + dir_ + "/x'");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.output, "a flat flight has only an INS solution, no raw IMU")) << r.output;
  const auto m = runMagvis("run '" + flat() + "' -o '" + dir_ + "/x'");
  EXPECT_EQ(m.status, 2);
  EXPECT_TRUE(contains(m.output, "a flat flight carries no map: give --map")) << m.output;
}

}  // namespace magvis
