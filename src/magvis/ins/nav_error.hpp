#pragma once
// The navigation part of the error state between a true and an estimated
// NavState, in the convention of ins/error_state.hpp (truth = estimate + error).
#include "magvis/ins/strapdown.hpp"

namespace magvis::ins {

struct NavError {
  Vec3 dp_n;  ///< position error N, E, D [m], resolved at the estimate
  Vec3 dv_n;  ///< velocity error N, E, D [m/s]
  Vec3 psi;   ///< tilt: C_true = exp([ψ×]) Ĉ [rad]
  double horizontal() const { return dp_n.head<2>().norm(); }
};

NavError navError(const NavState& truth, const NavState& estimate);

/// The estimate that is in error by (dp, dv, ψ) from the truth: the inverse of
/// navError (used to seed simulated initial errors).
NavState perturb(const NavState& truth, const Vec3& dp_n, const Vec3& dv_n, const Vec3& psi);

}  // namespace magvis::ins
