#pragma once
// WGS-84 geodesy in the local-level NED frame: LLA <-> ECEF <-> NED, radii of
// curvature, Earth and transport rates, normal gravity. Angles in radians,
// heights above the ellipsoid in metres. Ellipsoid work delegates to
// GeographicLib (Geocentric, NormalGravity).
//
// References: Groves 2013, "Principles of GNSS, Inertial, and Multisensor
// Integrated Navigation Systems", 2nd ed., ch. 2 (eqs. 2.105-2.106 radii,
// 2.112-2.113 LLA/ECEF, 2.123 Earth rate in NED, 5.44 transport rate).
#include "magvis/core/eigen.hpp"

namespace magvis::geo {

/// Geodetic position: latitude, longitude [rad], height above ellipsoid [m].
struct Lla {
  double lat_rad = 0.0;
  double lon_rad = 0.0;
  double h_m = 0.0;
};

/// Meridian radius of curvature R_N(L) [m] (Groves eq. 2.105).
double meridianRadius(double lat_rad);
/// Prime-vertical (transverse) radius of curvature R_E(L) [m] (Groves eq. 2.106).
double primeVerticalRadius(double lat_rad);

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
/// Transport rate ω_en resolved in NED [rad/s] for velocity v_eb_n (Groves eq. 5.44).
Vec3 transportRateNed(double lat_rad, double h_m, const Vec3& v_eb_n);
/// Normal gravity g_b_n (gravitation + centrifugal) resolved in NED [m/s^2], WGS-84
/// (GeographicLib::NormalGravity). g_D > 0; g_N is the small northward component.
Vec3 gravityNed(double lat_rad, double h_m);

}  // namespace magvis::geo
