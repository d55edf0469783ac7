// The sign convention of ins/error_state.hpp: truth = estimate + error.
#include "magvis/ins/nav_error.hpp"

#include <gtest/gtest.h>

#include "magvis/geo/attitude.hpp"
#include "magvis/geo/wgs84.hpp"

namespace magvis::ins {

NavState someTruth() {
  NavState t;
  t.lla = {0.8, -1.2, 2500.0};
  t.v_eb_n = Vec3(120.0, -35.0, 3.0);
  t.q_n_b = Quat(geo::eulerToDcm(0.2, -0.05, 2.0));
  return t;
}

TEST(NavError, PerturbAndMeasureAreInverse) {
  const NavState truth = someTruth();
  const Vec3 dp(12.0, -7.0, 3.0), dv(0.3, -0.2, 0.05), psi(2e-4, -1e-4, 3e-3);
  const NavError e = navError(truth, perturb(truth, dp, dv, psi));
  EXPECT_NEAR((e.dp_n - dp).norm(), 0.0, 1e-4);  // NED at estimate vs truth: O(|dp|²/R)
  EXPECT_NEAR((e.dv_n - dv).norm(), 0.0, 1e-12);
  EXPECT_NEAR((e.psi - psi).norm(), 0.0, 1e-12);
}

// Injecting the error into the estimate (p̂ += δp, v̂ += δv, Ĉ ← exp([ψ×]) Ĉ)
// recovers the truth: the error is truth minus estimate, not the reverse.
TEST(NavError, InjectionRecoversTruth) {
  const NavState truth = someTruth();
  const Vec3 dp(30.0, 20.0, -10.0), dv(1.0, 0.5, -0.2), psi(1e-3, 2e-3, -5e-3);
  const NavState est = perturb(truth, dp, dv, psi);
  const NavError e = navError(truth, est);
  const geo::Lla p = geo::nedToLla(e.dp_n, est.lla);
  EXPECT_NEAR(geo::llaToNed(p, truth.lla).norm(), 0.0, 1e-6);
  EXPECT_NEAR((est.v_eb_n + e.dv_n - truth.v_eb_n).norm(), 0.0, 1e-12);
  EXPECT_NEAR((geo::removeTilt(est.C_n_b(), e.psi) - truth.C_n_b()).norm(), 0.0, 1e-12);
  // A north error means the estimate is south of the truth.
  EXPECT_LT(est.lla.lat_rad, truth.lla.lat_rad);
}

}  // namespace magvis::ins
