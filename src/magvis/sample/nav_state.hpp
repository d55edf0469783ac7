#pragma once
// The navigation state as a value (ARCHITECTURE.md §1): a geodetic position,
// a velocity and an attitude at a time. Defined here, in the vocabulary that
// every module shares, so that a solution can travel between modules (the
// session, the wire, the files) without a parallel type; geo::Lla and
// ins::NavState name these same types.
#include "magvis/core/eigen.hpp"
#include "magvis/core/time.hpp"

namespace magvis {

/// Geodetic position (WGS-84): latitude, longitude [rad], height above the ellipsoid [m].
struct Lla {
  double lat_rad = 0.0;
  double lon_rad = 0.0;
  double h_m = 0.0;
};

/// Full navigation state of the strapdown INS.
struct NavState {
  Time t;
  Lla lla;                        ///< geodetic position
  Vec3 v_eb_n = Vec3::Zero();     ///< velocity w.r.t. Earth, NED [m/s]
  Quat q_n_b = Quat::Identity();  ///< attitude body -> NED (Hamilton)
  Mat3 C_n_b() const { return q_n_b.toRotationMatrix(); }
};

}  // namespace magvis
