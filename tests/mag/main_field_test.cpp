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
#include "support/shared_dir.hpp"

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

// Table for the report: date, h [km], lat, lon, X, Y, Z, H, F, I, D, ... to 0.1 nT / 0.01°.
TEST(MainFieldConformance, OfficialTwelvePoints) {
  MAGVIS_REQUIRE_SHARED(dir, "data/geographiclib/magnetic");
  MAGVIS_REQUIRE_SHARED(table, "data/wmm/WMM2025_TEST_VALUE_TABLE_FOR_REPORT.txt");
  auto wmm = MainField::load("wmm2025", dir);
  ASSERT_TRUE(wmm) << wmm.error().message;
  const auto rows = readTable(table);
  ASSERT_EQ(rows.size(), 12u);
  for (const auto& r : rows) {
    const MainFieldValue v = wmm->at(r[0], {r[2] * c::kDegToRad, r[3] * c::kDegToRad, r[1] * 1e3});
    EXPECT_NEAR(v.B_n_nT.x(), r[4], 0.1);
    EXPECT_NEAR(v.B_n_nT.y(), r[5], 0.1);
    EXPECT_NEAR(v.B_n_nT.z(), r[6], 0.1);
    EXPECT_NEAR(v.horizontal_nT, r[7], 0.1);
    EXPECT_NEAR(v.total_nT, r[8], 0.1);
    EXPECT_NEAR(v.inclination_rad * c::kRadToDeg, r[9], 0.01);
    EXPECT_NEAR(v.declination_rad * c::kRadToDeg, r[10], 0.01);
  }
}

// High-precision values: year, h [km], lat, lon, D, I, H, X, Y, Z, F, ... to 0.01 nT.
TEST(MainFieldConformance, HundredHighPrecisionPoints) {
  MAGVIS_REQUIRE_SHARED(dir, "data/geographiclib/magnetic");
  MAGVIS_REQUIRE_SHARED(table, "data/wmm/WMM2025_FINAL_TEST_VALUES_HIGHPREC.txt");
  auto wmm = MainField::load("wmm2025", dir);
  ASSERT_TRUE(wmm) << wmm.error().message;
  const auto rows = readTable(table);
  ASSERT_EQ(rows.size(), 100u);
  double worst = 0.0;
  for (const auto& r : rows) {
    const MainFieldValue v = wmm->at(r[0], {r[2] * c::kDegToRad, r[3] * c::kDegToRad, r[1] * 1e3});
    const Vec3 ref(r[7], r[8], r[9]);
    worst = std::max(worst, (v.B_n_nT - ref).cwiseAbs().maxCoeff());
    EXPECT_NEAR(v.B_n_nT.x(), r[7], 0.01);
    EXPECT_NEAR(v.B_n_nT.y(), r[8], 0.01);
    EXPECT_NEAR(v.B_n_nT.z(), r[9], 0.01);
    EXPECT_NEAR(v.total_nT, r[10], 0.01);
    EXPECT_NEAR(v.horizontal_nT, r[6], 0.01);
  }
  std::printf("worst component error over 100 points: %.3g nT\n", worst);
  EXPECT_NEAR(wmm->validFromYear(), 2025.0, 1e-9);
  EXPECT_NEAR(wmm->validUntilYear(), 2030.0, 1e-9);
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
