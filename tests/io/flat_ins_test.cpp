#include "magvis/io/flat_ins.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <tuple>
#include <unistd.h>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/io/flat_flight.hpp"

namespace magvis::io {

namespace {

namespace c = magvis::constants;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// 60 s at 10 Hz of level flight at constant NED velocity (dv/dt = 0), the INS
// 20 m north of the truth, in the MagNav.jl minimal layout (degrees, NED) or
// the SGL one (radians, north-west-up).
FlatColumns flight(bool sgl) {
  const int n = 601;
  const double lat0 = 39.1 * c::kDegToRad, lon0 = -95.3 * c::kDegToRad, h = 1000.0;
  const Vec3 v(60.0, -80.0, 0.0);
  FlatColumns f;
  f.tt = VecX::LinSpaced(n, 1000.0, 1060.0);
  VecX lat(n), lon(n), ilat(n), ilon(n), alt = VecX::Constant(n, h);
  for (int i = 0; i < n; ++i) {
    const double t = f.tt[i] - f.tt[0];
    lat[i] = lat0 + v.x() * t / geo::metresPerRadianLat(lat0, h);
    lon[i] = lon0 + v.y() * t / geo::metresPerRadianLon(lat0, h);
    ilat[i] = lat[i] + 20.0 / geo::metresPerRadianLat(lat0, h);
    ilon[i] = lon[i];
  }
  const double to = sgl ? 1.0 : c::kRadToDeg;
  f.columns = {{"ins_lat", ilat * to},
               {"ins_lon", ilon * to},
               {"ins_alt", alt},
               {"ins_roll", VecX::Constant(n, 2.0)},
               {"ins_pitch", VecX::Constant(n, 1.0)},
               {"ins_yaw", VecX::Constant(n, -53.13)},
               {"ins_vn", VecX::Constant(n, v.x())},
               {sgl ? "ins_vw" : "ins_ve", VecX::Constant(n, sgl ? -v.y() : v.y())},
               {sgl ? "ins_vu" : "ins_vd", VecX::Constant(n, -0.0)},
               {"lat", lat * c::kRadToDeg},
               {"lon", lon * c::kRadToDeg},
               {"alt", alt},
               {"mag_1_c", VecX::LinSpaced(n, 52000.0, 52060.0)},
               {"igrf", VecX::Constant(n, 51900.0)}};
  return f;
}

void set(FlatColumns& f, const std::string& name, Eigen::Index i, double v) {
  for (auto& [n, col] : f.columns)
    if (n == name) col[i] = v;
}

}  // namespace

class FlatInsTest : public ::testing::Test {
 protected:
  std::string path_ = (std::filesystem::temp_directory_path() /
                       ("magvis_flat_ins_test_" + std::to_string(::getpid()) + ".h5"))
                          .string();
  void TearDown() override { std::remove(path_.c_str()); }
  Result<FlatInsFlight> write(const FlatColumns& f, const FlatInsOptions& o = {}) {
    EXPECT_TRUE(writeFlatColumns(path_, f).ok());
    return readFlatInsFlight(path_, o);
  }
};

// GIVEN a minimal-layout flight in degrees WHEN read THEN the INS is in
// radians, NED, the convention is named, and the specific force is the
// navigation equation's for a constant velocity: (2ω_ie + ω_en) × v − g.
TEST_F(FlatInsTest, ReadsTheMagnavMinimalLayout) {
  FlatInsOptions o;
  o.core = "igrf";
  auto r = write(flight(false), o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->convention, FlatInsConvention::kMagnavMinimal);
  EXPECT_FALSE(r->specific_force_in_file);
  ASSERT_EQ(r->ins.size(), 601u);
  EXPECT_NEAR(r->period_s, 0.1, 1e-12);
  EXPECT_NEAR(r->ins[0].lat_rad, 39.1 * c::kDegToRad + 20.0 / geo::metresPerRadianLat(39.1 * c::kDegToRad, 1000.0),
              1e-12);
  EXPECT_NEAR(r->ins[7].v_eb_n.y(), -80.0, 1e-12);
  for (std::size_t i : {std::size_t{0}, std::size_t{300}, std::size_t{600}}) {
    const InsSolutionSample& s = r->ins[i];
    const Vec3 w = 2.0 * geo::earthRateNed(s.lat_rad) + geo::transportRateNed(s.lat_rad, s.h_m, s.v_eb_n);
    const Vec3 expected = w.cross(s.v_eb_n) - geo::gravityNed(s.lat_rad, s.h_m);
    EXPECT_LT((s.f_ib_n - expected).norm(), 1e-9) << i;
    EXPECT_NEAR(s.f_ib_n.z(), -9.80, 0.01);
  }
  // The core field dataset is subtracted, nothing else changed.
  EXPECT_NEAR(r->mag_nT[0], 100.0, 1e-9);
  EXPECT_NEAR(r->mag_nT[600], 160.0, 1e-9);
  ASSERT_EQ(r->truth.size(), 601u);
  EXPECT_FALSE(r->truth_has_velocity);
}

// GIVEN the same flight in the SGL layout (radians, north-west-up)
// THEN it reads to the same samples as the minimal layout.
TEST_F(FlatInsTest, SglLayoutReadsToTheSameSamples) {
  auto a = write(flight(false));
  ASSERT_TRUE(a.ok()) << a.error().message;
  auto b = write(flight(true));
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(b->convention, FlatInsConvention::kSgl);
  ASSERT_EQ(a->ins.size(), b->ins.size());
  for (std::size_t i = 0; i < a->ins.size(); i += 37) {
    EXPECT_NEAR(a->ins[i].lat_rad, b->ins[i].lat_rad, 1e-14);
    EXPECT_NEAR(a->ins[i].lon_rad, b->ins[i].lon_rad, 1e-14);
    EXPECT_LT((a->ins[i].v_eb_n - b->ins[i].v_eb_n).norm(), 1e-12);
    EXPECT_LT((a->ins[i].f_ib_n - b->ins[i].f_ib_n).norm(), 1e-9);
    EXPECT_LT(a->ins[i].q_n_b.angularDistance(b->ins[i].q_n_b), 1e-12);
  }
}

// GIVEN units that contradict the layout THEN the read fails naming the dataset
// and the unit, and nothing is converted silently.
TEST_F(FlatInsTest, UnitsThatContradictTheLayoutAreRefused) {
  FlatColumns sgl_in_degrees = flight(true);
  for (auto& [n, col] : sgl_in_degrees.columns)
    if (n == "ins_lat" || n == "ins_lon") col *= c::kRadToDeg;
  auto r = write(sgl_in_degrees);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, "'ins_lat'")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "radian")) << r.error().message;

  // Minimal layout whose INS is in radians: in range for degrees, but it agrees
  // with the truth only in radians.
  FlatColumns minimal_in_radians = flight(false);
  for (auto& [n, col] : minimal_in_radians.columns)
    if (n == "ins_lat" || n == "ins_lon") col *= c::kDegToRad;
  auto m = write(minimal_in_radians);
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(contains(m.error().message, "'ins_lat' agrees with 'lat' [deg] only if it is in radians"))
      << m.error().message;
}

TEST_F(FlatInsTest, AMissingDatasetIsNamed) {
  FlatColumns f = flight(false);
  f.columns.erase(f.columns.begin() + 8);  // ins_vd
  auto r = write(f);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, "no dataset 'ins_vd' while the file has the other INS velocity components"))
      << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "MagNav.jl minimal layout")) << r.error().message;
}

// GIVEN MagNav.jl's minimal layout without the INS velocities (and with its own
// ins_tt) THEN the velocity is derived from the positions by central
// differences, to the fixture's velocity within 1e-6 m/s, the specific force
// follows from it, and
// the notes say so; an ins_tt that differs from tt is refused with its row.
TEST_F(FlatInsTest, WithoutVelocitiesTheyAreDerivedFromThePositions) {
  FlatColumns f = flight(false);
  f.columns.erase(f.columns.begin() + 6, f.columns.begin() + 9);  // ins_vn, ins_ve, ins_vd
  f.columns.emplace_back("ins_tt", f.tt);
  auto r = write(f);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->velocity_in_file);
  // The fixture moves at a constant rate of latitude and longitude, 60 and
  // -80 m/s at lat0: at row i that is 60·(R_N + h)(L_i)/(R_N + h)(L_0) north
  // and likewise east.
  const double lat0 = 39.1 * c::kDegToRad, h = 1000.0;  // the fixture's truth origin
  for (std::size_t i : {std::size_t{0}, std::size_t{1}, std::size_t{300}, std::size_t{600}}) {
    const double L = r->ins[i].lat_rad;
    EXPECT_NEAR(r->ins[i].v_eb_n.x(), 60.0 * geo::metresPerRadianLat(L, h) / geo::metresPerRadianLat(lat0, h), 1e-6)
        << i;
    EXPECT_NEAR(r->ins[i].v_eb_n.y(), -80.0 * geo::metresPerRadianLon(L, h) / geo::metresPerRadianLon(lat0, h), 1e-6)
        << i;
    EXPECT_NEAR(r->ins[i].v_eb_n.z(), 0.0, 1e-9) << i;
    EXPECT_NEAR(r->ins[i].f_ib_n.z(), -9.80, 0.01) << i;
  }
  bool said = false;
  for (const std::string& n : r->notes) said = said || contains(n, "INS velocity: derived from the INS positions");
  EXPECT_TRUE(said);
  set(f, "ins_tt", 42, 1004.25);
  auto bad = write(f);
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(contains(bad.error().message, "'ins_tt' row 42 is 1004.25 s, 'tt' is 1004.2 s")) << bad.error().message;
}

// GIVEN a NaN velocity on one row, a NaN magnetometer value and a time
// reversal THEN the rows stay as they are for the engine to reject: the NaN
// row's specific force is NaN, its neighbours' are still finite and right.
TEST_F(FlatInsTest, BadRowsAreKeptNotRepaired) {
  FlatColumns f = flight(false);
  set(f, "ins_vn", 100, std::numeric_limits<double>::quiet_NaN());
  set(f, "mag_1_c", 200, std::numeric_limits<double>::quiet_NaN());
  std::swap(f.tt[300], f.tt[301]);
  auto r = write(f);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(std::isfinite(r->ins[100].v_eb_n.x()));
  EXPECT_FALSE(r->ins[100].f_ib_n.allFinite());
  EXPECT_NEAR(r->ins[99].f_ib_n.z(), -9.80, 0.01);
  EXPECT_NEAR(r->ins[101].f_ib_n.z(), -9.80, 0.01);
  EXPECT_FALSE(std::isfinite(r->mag_nT[200]));
  EXPECT_GT(r->ins[300].t, r->ins[301].t);
  EXPECT_NEAR(r->period_s, 0.1, 1e-12);
}

// GIVEN a time that is not one (NaN, 1e30 s, -inf) in any row THEN the
// reader refuses it naming the file, 'tt', the row and the value: it is never
// rounded into a nanosecond time (NaN became INT64_MIN, a solution at -9.2e9 s).
TEST_F(FlatInsTest, TimesThatAreNotOnesAreRefusedWithTheRowAndValue) {
  for (const auto& [row, value, text] : std::vector<std::tuple<Eigen::Index, double, std::string>>{
           {0, std::numeric_limits<double>::quiet_NaN(), "'tt' row 0: nan is not a time"},
           {50, 1e30, "'tt' row 50: 1e+30 is not a time"},
           {600, -std::numeric_limits<double>::infinity(), "'tt' row 600: -inf is not a time"}}) {
    FlatColumns f = flight(false);
    f.tt[row] = value;
    auto r = write(f);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_TRUE(contains(r.error().message, path_ + ": " + text + " (finite seconds within ±1e+09 s)"))
        << r.error().message;
  }
}

// GIVEN the rows in reverse time order, or a median step of 10 ns (an INS
// rate of 1e8 Hz, for which the engine's delayed-fusion history could not be
// allocated) THEN the reader refuses the file with the rows and values.
TEST_F(FlatInsTest, ABackwardsOrTooFastTimeBaseIsRefused) {
  FlatColumns rev = flight(false);
  rev.tt.reverseInPlace();
  auto r = write(rev);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, path_ + ": 'tt' runs backwards, from 1060 s in row 0 to 1000 s in row 600"))
      << r.error().message;
  FlatColumns fast = flight(false);
  fast.tt = VecX::LinSpaced(fast.tt.size(), 0.0, 600e-8);
  auto ns = write(fast);
  ASSERT_FALSE(ns.ok());
  EXPECT_TRUE(contains(ns.error().message,
                       path_ + ": 'tt': the INS period (the median time step) is 1e-08 s, a rate of 1e+08 Hz"))
      << ns.error().message;
  // 10 kHz is taken.
  FlatColumns top = flight(false);
  top.tt = VecX::LinSpaced(top.tt.size(), 0.0, 600e-4);
  auto ok = write(top);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
}

// GIVEN a flat file without 'tt' THEN the error says that is what it lacks.
TEST_F(FlatInsTest, AFileWithoutTtSaysSo) {
  // The columns without tt (through the table writer, which adds none).
  ASSERT_TRUE(writeFlatTable(path_, FlatFormat::kHdf5, flight(false).columns).ok());
  auto t = readFlatInsFlight(path_);
  ASSERT_FALSE(t.ok());
  EXPECT_TRUE(contains(t.error().message, path_ + ": no dataset 'tt' (time [s])")) << t.error().message;
  EXPECT_FALSE(isFlatInsFlight(path_));
  EXPECT_EQ(whyNotAFlatInsFlight(path_), "no dataset 'tt' (time [s])");
  ASSERT_TRUE(writeFlatColumns(path_, flight(false)).ok());
  EXPECT_EQ(whyNotAFlatInsFlight(path_), "");
}

}  // namespace magvis::io
