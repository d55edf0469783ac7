#include "magvis/geo/wgs84.hpp"

#include <GeographicLib/NormalGravity.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "magvis/core/constants.hpp"

namespace magvis::geo {

namespace c = magvis::constants;

TEST(Wgs84, RadiiAtEquatorAndPole) {
  // a(1-e²) and a at the equator; a/√(1-e²) at the pole (both radii).
  EXPECT_NEAR(meridianRadius(0.0), c::kWgs84A * (1.0 - c::kWgs84E2), 1e-6);
  EXPECT_NEAR(primeVerticalRadius(0.0), c::kWgs84A, 1e-6);
  const double polar = c::kWgs84A / std::sqrt(1.0 - c::kWgs84E2);
  EXPECT_NEAR(meridianRadius(c::kPi / 2), polar, 1e-6);
  EXPECT_NEAR(primeVerticalRadius(c::kPi / 2), polar, 1e-6);
  EXPECT_NEAR(meridianRadius(0.0), 6335439.327, 1e-3);  // textbook value
}

TEST(Wgs84, EcefKnownPointsAndRoundTrip) {
  const Vec3 r = llaToEcef({0.0, 0.0, 0.0});
  EXPECT_NEAR(r.x(), c::kWgs84A, 1e-9);
  EXPECT_NEAR(r.y(), 0.0, 1e-9);
  const Vec3 pole = llaToEcef({c::kPi / 2, 0.0, 100.0});
  EXPECT_NEAR(pole.z(), 6356752.314245 + 100.0, 1e-5);
  const Lla p{45.3 * c::kDegToRad, -93.2 * c::kDegToRad, 1234.5};
  const Lla q = ecefToLla(llaToEcef(p));
  EXPECT_NEAR(q.lat_rad, p.lat_rad, 1e-13);
  EXPECT_NEAR(q.lon_rad, p.lon_rad, 1e-13);
  EXPECT_NEAR(q.h_m, p.h_m, 1e-7);
}

TEST(Wgs84, NedOffsetsMatchRadiiForSmallSteps) {
  const Lla ref{39.2 * c::kDegToRad, -95.3 * c::kDegToRad, 300.0};
  const double dlat = 1e-6, dlon = 2e-6;
  const Vec3 ned = llaToNed({ref.lat_rad + dlat, ref.lon_rad + dlon, ref.h_m - 5.0}, ref);
  EXPECT_NEAR(ned.x(), dlat * metresPerRadianLat(ref.lat_rad, ref.h_m), 2e-3);
  EXPECT_NEAR(ned.y(), dlon * metresPerRadianLon(ref.lat_rad, ref.h_m), 2e-3);
  EXPECT_NEAR(ned.z(), 5.0, 1e-3);
  const Lla back = nedToLla(ned, ref);
  EXPECT_NEAR(back.lat_rad, ref.lat_rad + dlat, 1e-14);
  EXPECT_NEAR(back.lon_rad, ref.lon_rad + dlon, 1e-14);
}

TEST(Wgs84, EarthAndTransportRate) {
  const double L = 45.0 * c::kDegToRad;
  const Vec3 w = earthRateNed(L);
  EXPECT_NEAR(w.norm(), c::kEarthRate, 1e-18);
  EXPECT_NEAR(w.x(), c::kEarthRate * std::cos(L), 1e-18);
  EXPECT_NEAR(w.z(), -c::kEarthRate * std::sin(L), 1e-18);
  // Flying east at v: ω_en = (v/(R_E+h), 0, -v tanL/(R_E+h)).
  const Vec3 r = transportRateNed(L, 1000.0, Vec3(0.0, 200.0, 0.0));
  const double re = primeVerticalRadius(L) + 1000.0;
  EXPECT_NEAR(r.x(), 200.0 / re, 1e-15);
  EXPECT_NEAR(r.y(), 0.0, 1e-15);
  EXPECT_NEAR(r.z(), -200.0 * std::tan(L) / re, 1e-15);
}

TEST(Wgs84, NormalGravityMatchesSomiglianaAtSurface) {
  // Somigliana: γ = γ_e (1 + k sin²L) / √(1 - e² sin²L), WGS-84 constants.
  const double ge = 9.7803253359, k = 0.00193185265241;
  for (double deg : {0.0, 30.0, 45.0, 60.0, 90.0}) {
    const double s = std::sin(deg * c::kDegToRad);
    const double expected = ge * (1 + k * s * s) / std::sqrt(1 - c::kWgs84E2 * s * s);
    const Vec3 g = gravityNed(deg * c::kDegToRad, 0.0);
    EXPECT_NEAR(g.z(), expected, 1e-9) << deg;
    EXPECT_NEAR(g.y(), 0.0, 1e-15);
  }
  // Free-air gradient ≈ 3.086e-6 /s²: 1 km up loses ~3.08 mm/s².
  const double dg = gravityNed(0.7, 0.0).z() - gravityNed(0.7, 1000.0).z();
  EXPECT_NEAR(dg, 3.08e-3, 0.02e-3);
}

// The closed form equals GeographicLib's normal gravity (same field, its own
// evaluation) to rounding, from below the ellipsoid to 100 km, at every
// latitude; the sin/cos form is the same function.
TEST(Wgs84, NormalGravityEqualsGeographicLib) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> lat(-0.5 * c::kPi, 0.5 * c::kPi), h(-1000.0, 100000.0);
  double worst = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double L = k < 4 ? k * 0.5 * c::kPi / 3.0 : lat(rng), H = k % 4 == 0 ? 0.0 : h(rng);
    double gy = 0.0, gz = 0.0;
    GeographicLib::NormalGravity::WGS84().Gravity(L * c::kRadToDeg, H, gy, gz);
    const Vec3 ref(gy, 0.0, -gz);
    const Vec3 g = gravityNed(L, H);
    worst = std::max(worst, (g - ref).norm() / ref.norm());
    ASSERT_EQ(g, gravityNedFromSinCos(std::sin(L), std::cos(L), H));
  }
  std::printf("normal gravity against GeographicLib: %.3g relative at most\n", worst);
  EXPECT_LT(worst, 3e-15);
}

}  // namespace magvis::geo
