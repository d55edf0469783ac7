#include "magvis/geo/wgs84.hpp"

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/NormalGravity.hpp>

#include <cmath>

#include "magvis/core/constants.hpp"

namespace magvis::geo {

namespace c = magvis::constants;

double meridianRadius(double lat_rad) {
  const double s = std::sin(lat_rad);
  const double d = 1.0 - c::kWgs84E2 * s * s;
  return c::kWgs84A * (1.0 - c::kWgs84E2) / (d * std::sqrt(d));
}

double primeVerticalRadius(double lat_rad) {
  const double s = std::sin(lat_rad);
  return c::kWgs84A / std::sqrt(1.0 - c::kWgs84E2 * s * s);
}

Vec3 llaToEcef(const Lla& lla) {
  Vec3 r;
  GeographicLib::Geocentric::WGS84().Forward(lla.lat_rad * c::kRadToDeg, lla.lon_rad * c::kRadToDeg,
                                             lla.h_m, r.x(), r.y(), r.z());
  return r;
}

Lla ecefToLla(const Vec3& r) {
  double lat_deg = 0.0, lon_deg = 0.0, h = 0.0;
  GeographicLib::Geocentric::WGS84().Reverse(r.x(), r.y(), r.z(), lat_deg, lon_deg, h);
  return {lat_deg * c::kDegToRad, lon_deg * c::kDegToRad, h};
}

Mat3 C_e_n(double lat_rad, double lon_rad) {
  const double sL = std::sin(lat_rad), cL = std::cos(lat_rad);
  const double sl = std::sin(lon_rad), cl = std::cos(lon_rad);
  Mat3 C;  // columns: north, east, down unit vectors in ECEF
  C << -sL * cl, -sl, -cL * cl,
       -sL * sl,  cl, -cL * sl,
        cL,      0.0, -sL;
  return C;
}

Vec3 llaToNed(const Lla& p, const Lla& ref) {
  return C_e_n(ref.lat_rad, ref.lon_rad).transpose() * (llaToEcef(p) - llaToEcef(ref));
}

Lla nedToLla(const Vec3& ned, const Lla& ref) {
  return ecefToLla(llaToEcef(ref) + C_e_n(ref.lat_rad, ref.lon_rad) * ned);
}

double metresPerRadianLat(double lat_rad, double h_m) { return meridianRadius(lat_rad) + h_m; }

double metresPerRadianLon(double lat_rad, double h_m) {
  return (primeVerticalRadius(lat_rad) + h_m) * std::cos(lat_rad);
}

Vec3 earthRateNed(double lat_rad) {
  return {c::kEarthRate * std::cos(lat_rad), 0.0, -c::kEarthRate * std::sin(lat_rad)};
}

Vec3 transportRateNed(double lat_rad, double h_m, const Vec3& v) {
  const double re = primeVerticalRadius(lat_rad) + h_m;
  const double rn = meridianRadius(lat_rad) + h_m;
  return {v.y() / re, -v.x() / rn, -v.y() * std::tan(lat_rad) / re};
}

Vec3 gravityNed(double lat_rad, double h_m) {
  double gy = 0.0, gz = 0.0;  // northward and upward components
  GeographicLib::NormalGravity::WGS84().Gravity(lat_rad * c::kRadToDeg, h_m, gy, gz);
  return {gy, 0.0, -gz};
}

}  // namespace magvis::geo
