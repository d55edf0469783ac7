#pragma once
// WGS-84 geodesy in the local-level NED frame: LLA <-> ECEF <-> NED, radii of
// curvature, Earth and transport rates, normal gravity. Angles in radians,
// heights above the ellipsoid in metres. LLA/ECEF conversion delegates to
// GeographicLib (Geocentric); normal gravity is the closed form of the WGS-84
// level ellipsoid's field (equal to GeographicLib::NormalGravity to a few
// units of the last place, see gravityNed).
//
// References: Groves 2013, "Principles of GNSS, Inertial, and Multisensor
// Integrated Navigation Systems", 2nd ed., ch. 2 (eqs. 2.105-2.106 radii,
// 2.112-2.113 LLA/ECEF, 2.123 Earth rate in NED, 5.44 transport rate);
// Heiskanen & Moritz 1967, "Physical Geodesy", ch. 1 (ellipsoidal
// coordinates) and ch. 2 (the level ellipsoid, its normal potential and
// normal gravity).
//
// The *FromSin* / *FromSinCos* forms take sin, cos (and tan) of the latitude
// already at hand (the strapdown step, the Pinson model) and give exactly the
// values of the functions of the latitude: those are defined through them.
#include <cmath>

#include "magvis/core/constants.hpp"
#include "magvis/core/eigen.hpp"
#include "magvis/sample/nav_state.hpp"

namespace magvis::geo {

/// Geodetic position: latitude, longitude [rad], height above ellipsoid [m]
/// (the vocabulary's type, sample/nav_state.hpp).
using Lla = magvis::Lla;

/// Meridian radius of curvature R_N(L) [m] (Groves eq. 2.105).
double meridianRadius(double lat_rad);
/// Prime-vertical (transverse) radius of curvature R_E(L) [m] (Groves eq. 2.106).
double primeVerticalRadius(double lat_rad);
/// The same from s = sin L.
inline double meridianRadiusFromSin(double s) {
  const double d = 1.0 - constants::kWgs84E2 * s * s;
  return constants::kWgs84A * (1.0 - constants::kWgs84E2) / (d * std::sqrt(d));
}
inline double primeVerticalRadiusFromSin(double s) {
  return constants::kWgs84A / std::sqrt(1.0 - constants::kWgs84E2 * s * s);
}

/// Geodetic LLA -> ECEF position r_eb_e [m].
Vec3 llaToEcef(const Lla& lla);
/// ECEF position r_eb_e [m] -> geodetic LLA.
Lla ecefToLla(const Vec3& r_eb_e);

/// C_e_n: rotation taking NED vectors at (lat, lon) into ECEF (Groves eq. 2.150 transposed).
Mat3 C_e_n(double lat_rad, double lon_rad);
/// NED offset [m] of `p` from the origin `ref`, resolved in the NED frame at `ref`.
Vec3 llaToNed(const Lla& p, const Lla& ref);
/// Inverse of llaToNed: the LLA at NED offset `ned` [m] from `ref`.
Lla nedToLla(const Vec3& ned, const Lla& ref);

/// Metres north/east per radian of latitude/longitude at (lat, h): R_N + h and (R_E + h) cos L.
double metresPerRadianLat(double lat_rad, double h_m);
double metresPerRadianLon(double lat_rad, double h_m);

/// Earth rotation rate ω_ie resolved in NED [rad/s] (Groves eq. 2.123).
Vec3 earthRateNed(double lat_rad);
/// The same from sin L, cos L.
inline Vec3 earthRateNedFromSinCos(double sin_lat, double cos_lat) {
  return {constants::kEarthRate * cos_lat, 0.0, -constants::kEarthRate * sin_lat};
}
/// Transport rate ω_en resolved in NED [rad/s] for velocity v_eb_n (Groves eq. 5.44).
Vec3 transportRateNed(double lat_rad, double h_m, const Vec3& v_eb_n);
/// The same from the radii R_N(L), R_E(L) and tan L.
inline Vec3 transportRateNedFromRadii(double R_N, double R_E, double tan_lat, double h_m, const Vec3& v) {
  const double re = R_E + h_m;
  const double rn = R_N + h_m;
  return {v.y() / re, -v.x() / rn, -v.y() * tan_lat / re};
}
/// Normal gravity g_b_n (gravitation + centrifugal) resolved in NED [m/s^2] of
/// the WGS-84 level ellipsoid (a, f, GM, ω of constants.hpp). g_D > 0; g_N is
/// the small northward component (zero on the ellipsoid, a level surface).
/// Evaluated in closed form in ellipsoidal coordinates (u, β) — x = √(u²+E²)
/// cos β cos λ, y = √(u²+E²) cos β sin λ, z = u sin β, E² = a² e² — from the
/// potential of the level ellipsoid (Somigliana-Pizzetti)
///   U = (GM/E) atan(E/u) + ½ω²a² (q(u)/q₀)(sin²β − ⅓) + ½ω²(u² + E²) cos²β,
///   q(u) = ½[(1 + 3u²/E²) atan(E/u) − 3u/E],  q₀ = q(b),
/// as g = ∇U = (∂U/∂u)/h_u ê_u + (∂U/∂β)/h_β ê_β, with the scale factors
/// h_u = √((u² + E² sin²β)/(u² + E²)) and h_β = √(u² + E² sin²β) of the
/// coordinate lines, rotated into the geodetic NED frame. q and dq/du are
/// evaluated as power series in (E/u)² (E/u ≈ 0.08 near the Earth), free of
/// the cancellation of the closed forms. Agrees with
/// GeographicLib::NormalGravity to 2e-15 relative (tests/geo/wgs84_test.cpp).
Vec3 gravityNed(double lat_rad, double h_m);
/// The same from sin L, cos L.
Vec3 gravityNedFromSinCos(double sin_lat, double cos_lat, double h_m);

}  // namespace magvis::geo
