#pragma once
// Measurement models of the aiding sensors for the error-state filter
// (layout and signs: filter/eskf.hpp). Each gives the innovation ν = z − ĥ,
// the Jacobian H of h with respect to the error state (truth = estimate +
// error) and the noise R; the filter gates and fuses.
//
// Scalar magnetometer (seed §2.1 / ARCHITECTURE §4):
//   z = compensated scalar − |B_main(p̂)|  (the anomaly),
//   h = map(p) + b_mag + m,  H = [∂map/∂N, ∂map/∂E, −∂map/∂Up | 0 … | 1 (mag bias) | 0 | 1 (map error)]
//   (δp_D is down, the map stack's vertical gradient is up; m the map's error
//   where the aircraft is).
// Position fix: z − ĥ = the N, E, D offset of the fix from p̂; H = [I₃ 0 …]; R = its covariance.
// Barometer: h = height + b_baro; δh = −δp_D, so H = [0 0 −1 … | 1 (baro bias)].
#include <limits>

#include "magvis/core/eigen.hpp"
#include "magvis/filter/eskf.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/map_stack.hpp"

namespace magvis::filter {

template <int M>
struct Measurement {
  Vec<M> innovation = Vec<M>::Zero();
  Mat<M, st::kDim> H = Mat<M, st::kDim>::Zero();
  Mat<M, M> R = Mat<M, M>::Identity();
  bool valid = false;  ///< false: no update possible (e.g. off the map)
};

/// The scalar anomaly measurement at the estimated position p̂ with the current
/// magnetic-bias estimate (the bias and the map-error estimates together).
/// The map is read bicubically (mag/map.hpp): a bilinear map's gradient is
/// constant across a cell and jumps at its edges, and those jumps, taken for
/// the field's own, made the filter and its bound (Crlb) overconfident along
/// the track (docs/mag.md). Invalid off the map. Above the highest level the
/// highest is read; below the lowest, the field is continued down to first
/// order with its vertical gradient, and the second-order term left is in R
/// with the sensor's σ and the field finer than the map's cells there
/// (mag/map_error.hpp). `map_error`, when given, receives what the map-error
/// state needs there.
struct MapErrorAt {
  double map_sigma_nT = std::numeric_limits<double>::quiet_NaN();  ///< the map's own 1σ (NaN: none)
  double continuation_nT = 0.0;  ///< the continuation's 1σ at the height read (mag/map_stack.hpp)
};
Measurement<1> scalarMagMeasurement(double anomaly_nT, const geo::Lla& p_hat, double mag_bias_nT,
                                    const mag::MapStack& maps, double sigma_nT, MapErrorAt* map_error = nullptr);

/// The same measurement statistically linearized over the horizontal
/// position uncertainty (the stochastic linearization of terrain-aided
/// navigation, SITAN: Hostetler & Andreas 1983): the map is read at the 5 × 5
/// Gauss-Hermite points of N(p̂, P_NE), and a plane is fitted to them with the
/// quadrature weights. Its slope is H's horizontal part, its value at p̂ the
/// prediction (so the innovation carries the map's curvature), and the
/// weighted misfit of the plane is added to R: the part of the map an EKF's
/// tangent plane cannot represent over where the aircraft may be. With P_NE
/// small against the map's cells this is the local measurement again.
/// Invalid when any point is off the map. `linearization_var_nT2`, when
/// given, receives the misfit added to R.
Measurement<1> scalarMagMeasurementStatistical(double anomaly_nT, const geo::Lla& p_hat, double mag_bias_nT,
                                               const mag::MapStack& maps, double sigma_nT, const Mat2& P_ne_m2,
                                               MapErrorAt* map_error = nullptr,
                                               double* linearization_var_nT2 = nullptr);

/// A position fix (lat, lon, h) with its NED covariance; positionFixMeasurement2
/// is the horizontal-only fix (N, E).
Measurement<3> positionFixMeasurement(const geo::Lla& fix, const Mat3& cov_ned_m2, const geo::Lla& p_hat);
Measurement<2> positionFixMeasurement2(const geo::Lla& fix, const Mat2& cov_ne_m2, const geo::Lla& p_hat);

/// Barometric height z [m] with the current baro-bias estimate.
Measurement<1> baroMeasurement(double alt_m, const geo::Lla& p_hat, double baro_bias_m, double sigma_m);

}  // namespace magvis::filter
