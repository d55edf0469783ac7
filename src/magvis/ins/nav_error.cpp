#include "magvis/ins/nav_error.hpp"

#include "magvis/geo/attitude.hpp"
#include "magvis/geo/wgs84.hpp"

namespace magvis::ins {

NavError navError(const NavState& truth, const NavState& est) {
  NavError e;
  e.dp_n = geo::llaToNed(truth.lla, est.lla);
  e.dv_n = truth.v_eb_n - est.v_eb_n;
  e.psi = geo::tiltBetween(est.C_n_b(), truth.C_n_b());
  return e;
}

NavState perturb(const NavState& truth, const Vec3& dp_n, const Vec3& dv_n, const Vec3& psi) {
  NavState est = truth;
  est.lla = geo::nedToLla(-dp_n, truth.lla);
  est.v_eb_n = truth.v_eb_n - dv_n;
  est.q_n_b = Quat(geo::applyTilt(truth.C_n_b(), psi)).normalized();
  return est;
}

}  // namespace magvis::ins
