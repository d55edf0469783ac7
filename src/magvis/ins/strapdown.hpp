#pragma once
// Strapdown inertial navigation in the local-level NED frame on the WGS-84
// ellipsoid, driven by IMU increments (Δθ, Δv).
//
// One step, from t_{k-1} to t_k (dt = t_k - t_{k-1}):
//  1. Coning correction of the attitude increment, two-sample form with the
//     previous interval:   φ = Δθ_k + (1/12) Δθ_{k-1} × Δθ_k
//     (Savage 1998 eq. 7.1.1.1-15; Titterton & Weston 2004 §11.2.2).
//  2. Velocity rotation + sculling correction of the velocity increment:
//     Δv' = Δv_k + ½ Δθ_k × Δv_k + (1/12)(Δθ_{k-1} × Δv_k + Δv_{k-1} × Δθ_k)
//     (Savage 1998 eq. 7.2.2.2-22; Titterton & Weston 2004 §11.2.3).
//  3. Specific-force increment in NED, with the navigation-frame rotation
//     ζ = ω_in_n dt over the interval:  Δv_f_n = (I - ½[ζ×]) C_n_b(k-1) Δv'
//     (Groves 2013 eq. 5.86, Savage 1998 eq. 7.2.2.2-2).
//  4. Velocity:  v_k = v_{k-1} + Δv_f_n + (g_n - (2 ω_ie_n + ω_en_n) × v) dt,
//     gravity and Coriolis at the interval midpoint (Groves 2013 eq. 5.54).
//  5. Position (curvilinear, trapezoidal; Groves 2013 eq. 5.56).
//  6. Attitude:  C_n_b(k) = exp(-[ζ×]) C_n_b(k-1) exp([φ×])  (Groves 2013 eq. 5.78
//     in the exact rotation-vector form), kept as a unit Hamilton quaternion.
// Midpoint quantities (latitude, height, velocity) come from a predictor pass
// followed by one corrector pass.
#include <limits>

#include "magvis/core/eigen.hpp"
#include "magvis/core/time.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/sample/imu_sample.hpp"
#include "magvis/sample/nav_state.hpp"

namespace magvis::ins {

/// Full navigation state of the strapdown INS (the vocabulary's type,
/// sample/nav_state.hpp).
using NavState = magvis::NavState;

struct StrapdownOptions {
  bool coning = true;    ///< apply the two-sample coning correction
  bool sculling = true;  ///< apply the rotation + sculling correction
};

class Strapdown {
 public:
  explicit Strapdown(const NavState& initial, StrapdownOptions options = {});

  /// Advances the state by one IMU interval (to imu.t), using imu.dt.
  /// The increments must already have the bias estimates removed.
  void step(const ImuSample& imu);

  const NavState& state() const { return state_; }
  /// Replaces the state (closed-loop feedback). Keeps the previous increments
  /// for the coning/sculling corrections.
  void setState(const NavState& s) { state_ = s; }
  /// Forgets the previous increments (after a gap, the corrections restart).
  void resetHistory() { have_prev_ = false; }

  /// Mean specific force over the last interval, resolved in NED [m/s²].
  const Vec3& f_ib_n() const { return f_ib_n_; }
  /// Mean angular rate over the last interval, body axes [rad/s].
  const Vec3& w_ib_b() const { return w_ib_b_; }

 private:
  NavState state_;
  StrapdownOptions options_;
  bool have_prev_ = false;
  Vec3 prev_dtheta_ = Vec3::Zero();
  Vec3 prev_dv_ = Vec3::Zero();
  Vec3 f_ib_n_ = Vec3::Zero();
  Vec3 w_ib_b_ = Vec3::Zero();
  // sin and cos of the latitude trig_lat_ (the last step's end), reused by
  // the next step while the state is not replaced.
  double trig_lat_ = std::numeric_limits<double>::quiet_NaN();
  double trig_sin_ = 0.0, trig_cos_ = 1.0;
};

/// Removes bias estimates from an IMU sample: Δθ - b_g dt, Δv - b_a dt.
ImuSample removeBias(const ImuSample& imu, const Vec3& accel_bias, const Vec3& gyro_bias);

}  // namespace magvis::ins
