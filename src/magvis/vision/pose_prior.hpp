#pragma once
// What the filter believes at a frame's exposure time: the prior both
// matchers of a fix search with (vision/fix_estimator.hpp, vision/area_fix.hpp).
#include "magvis/core/eigen.hpp"
#include "magvis/geo/wgs84.hpp"

namespace magvis::vision {

struct PosePrior {
  geo::Lla lla;                                  ///< aircraft position
  Mat3 cov_ned_m2 = Mat3::Identity();            ///< its covariance [m²]
  Mat3 C_n_b = Mat3::Identity();                 ///< attitude
  Mat3 cov_tilt_rad2 = Mat3::Identity() * 1e-6;  ///< attitude (tilt) covariance [rad²]
};

}  // namespace magvis::vision
