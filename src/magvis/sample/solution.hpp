#pragma once
// What the navigator puts out (ARCHITECTURE.md §1, §4): the navigation
// solution after an IMU sample, and the report of one filter update. Plain
// values shared by the engine, the session, the wire (net) and the files.
#include <cstdint>

#include "magvis/core/eigen.hpp"
#include "magvis/core/time.hpp"
#include "magvis/sample/nav_state.hpp"

namespace magvis {

/// Number of the filter's error states (filter/eskf.hpp: the 15 Pinson INS
/// error states, the magnetic bias, the barometer bias, the map error);
/// filter::st::kDim is checked against it at compile time.
constexpr int kFilterStates = 18;
/// Position, velocity and tilt errors (δp, δv, ψ): the first 9 error states.
constexpr int kNavErrorStates = 9;

enum class RejectReason : std::uint8_t { kNone, kGate, kNotPositive };

/// What one filter update did (ARCHITECTURE §4).
struct UpdateReport {
  bool accepted = false;
  int dim = 0;                     ///< measurement dimension (1..3)
  Vec3 innovation = Vec3::Zero();  ///< ν (first `dim` entries)
  Mat3 S = Mat3::Zero();           ///< innovation covariance (top-left dim×dim)
  double nis = 0.0;                ///< νᵀ S⁻¹ ν
  double gate = 0.0;               ///< the χ² threshold used (0: no gate)
  RejectReason reason = RejectReason::kNone;
};

/// The navigation solution after one IMU (or external INS) sample.
struct Solution {
  Time t;
  NavState state;
  /// 1σ of the error states (order and units of filter/eskf.hpp).
  Vec<kFilterStates> sigma = Vec<kFilterStates>::Zero();
  /// Covariance of the position, velocity and tilt errors (δp, δv, ψ; the
  /// first 9 error states), for the NEES of an evaluation of the solutions.
  Mat<kNavErrorStates, kNavErrorStates> cov_nav = Mat<kNavErrorStates, kNavErrorStates>::Zero();
  std::uint32_t health = 0;  ///< health bit flags (engine::HealthFlag)
  double mag_bias_nT = 0.0;  ///< estimated scalar magnetic bias [nT]
};

}  // namespace magvis
