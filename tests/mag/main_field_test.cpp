// WMM2025 through GeographicLib against NOAA's official test values.
#include "magvis/mag/main_field.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "support/test_data.hpp"

namespace magvis::mag {

namespace c = magvis::constants;

namespace {

// Rows of numbers from a NOAA test file; '#' lines are comments, NaN allowed.
std::vector<std::vector<double>> readTable(const std::string& path) {
  std::vector<std::vector<double>> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::vector<double> row;
    std::string tok;
    while (ss >> tok) row.push_back(tok == "NaN" ? std::nan("") : std::stod(tok));
    if (!row.empty()) rows.push_back(row);
  }
  return rows;
}

}  // namespace

using Row = std::vector<double>;

// Loads WMM2025 and a NOAA test table (year, height km, lat, lon, then the
// table's own columns), checks its row count and calls `check` with the model's
// value at each row's point. Fails when the vendored files are absent.
template <typename Check>
void forEachTablePoint(const std::string& table_rel, std::size_t rows_expected, Check check) {
  const std::string dir = ::magvis::test::bundledMagneticDir();
  MAGVIS_TEST_DATA(table, table_rel);
  auto wmm = MainField::load("wmm2025", dir);
  ASSERT_TRUE(wmm) << wmm.error().message;
  const auto rows = readTable(table);
  ASSERT_EQ(rows.size(), rows_expected) << table;
  for (const Row& r : rows) {
    check(wmm->at(r[0], {r[2] * c::kDegToRad, r[3] * c::kDegToRad, r[1] * 1e3}), r);
  }
}

// Table for the report: ..., X, Y, Z, H, F, I, D, ... to 0.1 nT / 0.01°.
TEST(MainFieldConformance, OfficialTwelvePoints) {
  forEachTablePoint("wmm/WMM2025_TEST_VALUE_TABLE_FOR_REPORT.txt", 12, [](const MainFieldValue& v, const Row& r) {
    EXPECT_NEAR(v.B_n_nT.x(), r[4], 0.1);
    EXPECT_NEAR(v.B_n_nT.y(), r[5], 0.1);
    EXPECT_NEAR(v.B_n_nT.z(), r[6], 0.1);
    EXPECT_NEAR(v.horizontal_nT, r[7], 0.1);
    EXPECT_NEAR(v.total_nT, r[8], 0.1);
    EXPECT_NEAR(v.inclination_rad * c::kRadToDeg, r[9], 0.01);
    EXPECT_NEAR(v.declination_rad * c::kRadToDeg, r[10], 0.01);
  });
}

// High-precision values: ..., D, I, H, X, Y, Z, F, ... to 0.01 nT.
TEST(MainFieldConformance, HundredHighPrecisionPoints) {
  double worst = 0.0;
  forEachTablePoint("wmm/WMM2025_FINAL_TEST_VALUES_HIGHPREC.txt", 100, [&](const MainFieldValue& v, const Row& r) {
    worst = std::max(worst, (v.B_n_nT - Vec3(r[7], r[8], r[9])).cwiseAbs().maxCoeff());
    EXPECT_NEAR(v.B_n_nT.x(), r[7], 0.01);
    EXPECT_NEAR(v.B_n_nT.y(), r[8], 0.01);
    EXPECT_NEAR(v.B_n_nT.z(), r[9], 0.01);
    EXPECT_NEAR(v.total_nT, r[10], 0.01);
    EXPECT_NEAR(v.horizontal_nT, r[6], 0.01);
  });
  std::printf("worst component error over 100 points: %.3g nT\n", worst);
}

TEST(MainFieldConformance, ValidityInterval) {
  const std::string dir = ::magvis::test::bundledMagneticDir();
  auto wmm = MainField::load("wmm2025", dir);
  ASSERT_TRUE(wmm) << wmm.error().message;
  EXPECT_NEAR(wmm->validFromYear(), 2025.0, 1e-9);
  EXPECT_NEAR(wmm->validUntilYear(), 2030.0, 1e-9);
}

// The dipole fallback: exact on an axial case; against the full model its
// total intensity is off by < 25 % RMS over a global grid of points, worst in
// the South Atlantic Anomaly (< 100 %).
TEST(MainField, DipoleFallback) {
  const MainField d = MainField::dipoleFallback();
  EXPECT_TRUE(d.isDipoleFallback());
  // On the equator at lon 0 and the reference radius the axial term gives
  // north = -g10·(a/r)³ and nearly no vertical part.
  const MainFieldValue v = d.at(2025.0, {0.0, 0.0, 6371200.0 - 6378137.0});
  EXPECT_NEAR(v.B_n_nT.x(), 29351.8, 1e-6);
  EXPECT_NEAR(v.B_n_nT.z(), -2.0 * -1410.8, 1e-6);  // Z = -B_r = -2 g11 cos(0)
  std::string warning;
  const MainField f = MainField::loadOrDipole("wmm2025", "/nonexistent/magnetic", &warning);
  EXPECT_TRUE(f.isDipoleFallback());
  EXPECT_NE(warning.find("simulation only"), std::string::npos);

  const std::string dir = ::magvis::test::bundledMagneticDir();
  const MainField wmm = MainField::loadOrDipole("wmm2025", dir, &warning);
  ASSERT_FALSE(wmm.isDipoleFallback());
  double worst = 0.0, sum2 = 0.0;
  int n = 0;
  for (double lat = -80.0; lat <= 80.0; lat += 20.0)
    for (double lon = -180.0; lon < 180.0; lon += 30.0, ++n) {
      const geo::Lla p{lat * c::kDegToRad, lon * c::kDegToRad, 1000.0};
      const double fw = wmm.at(2026.5, p).total_nT, fd = d.at(2026.5, p).total_nT;
      const double e = std::abs(fd - fw) / fw;
      worst = std::max(worst, e);
      sum2 += e * e;
    }
  const double rms = std::sqrt(sum2 / n);
  EXPECT_LT(rms, 0.25);
  EXPECT_LT(worst, 1.0);
  std::printf("dipole fallback: relative error in F over %d points: rms %.3f, worst %.3f\n", n, rms, worst);
}

TEST(MainField, MissingModelNamesFolderAndRemedy) {
  auto m = MainField::load("wmm2025", "/nonexistent/magnetic");
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("/nonexistent/magnetic"), std::string::npos);
  EXPECT_NE(m.error().message.find("geographiclib-get-magnetic wmm2025"), std::string::npos);
}

TEST(MainField, BodyAxesRotateWithAttitude) {
  const Vec3 B(20000.0, 1000.0, 45000.0);
  // Level, heading east: body forward sees the east component, right sees -north.
  const Vec3 b = toBody(B, geo::eulerToDcm(0.0, 0.0, c::kPi / 2));
  EXPECT_NEAR(b.x(), 1000.0, 1e-9);
  EXPECT_NEAR(b.y(), -20000.0, 1e-9);
  EXPECT_NEAR(b.z(), 45000.0, 1e-9);
  EXPECT_NEAR(toBody(B, geo::eulerToDcm(0.3, -0.2, 1.0)).norm(), B.norm(), 1e-9);
}

}  // namespace magvis::mag
