#include "magvis/mag/map_error.hpp"

#include <algorithm>
#include <cmath>

#include "magvis/core/constants.hpp"
#include "magvis/mag/continuation.hpp"

namespace magvis::mag {

double UnresolvedPower::sigmaNT(double dz_m) const {
  if (!valid) return 0.0;
  const double b = std::max(b_m + 2.0 * dz_m, min_b_m), k = k_nyquist;
  const double var = 2.0 * constants::kPi * std::exp(log_A - b * k) * (k / b + 1.0 / (b * b));
  return std::isfinite(var) && var > 0.0 ? std::sqrt(var) : 0.0;
}

Result<UnresolvedPower> fitUnresolvedPower(const Map& map) {
  std::vector<std::uint8_t> valid;
  auto values = fillHoles(map.grid(), &valid);
  if (!values) return Error{"unresolved power: " + values.error().message};
  const GridSpacing sp = spacingMetres(map.grid());
  auto spec = radialSpectrum(*values, map.grid().ny, map.grid().nx, sp.dx_m, sp.dy_m);
  if (!spec) return Error{"unresolved power: " + spec.error().message};
  UnresolvedPower u;
  u.k_nyquist = spec->nyquist_rad_m;
  u.min_b_m = std::max(sp.dx_m, sp.dy_m);
  // Weighted least squares of ln P on k over the band (weights: wavenumbers per bin).
  double sw = 0.0, sk = 0.0, sy = 0.0, skk = 0.0, sky = 0.0;
  int bins = 0;
  for (std::size_t i = 0; i < spec->k_rad_m.size(); ++i) {
    const double k = spec->k_rad_m[i], p = spec->density_nT2_m2[i];
    if (k < 0.2 * u.k_nyquist || k > 0.5 * u.k_nyquist || spec->count[i] == 0) continue;
    if (!(p > 0.0)) return u;
    const double w = spec->count[i], y = std::log(p);
    sw += w, sk += w * k, sy += w * y, skk += w * k * k, sky += w * k * y;
    ++bins;
  }
  if (bins < 3) return u;
  const double det = sw * skk - sk * sk;
  if (!(det > 0.0)) return u;
  const double slope = (sw * sky - sk * sy) / det;
  u.log_A = (sy - slope * sk) / sw;
  u.b_m = std::max(-slope, u.min_b_m);
  // With the slope floored the line goes through the band's centre of mass.
  if (-slope < u.min_b_m) u.log_A = sy / sw + u.b_m * sk / sw;
  u.valid = std::isfinite(u.log_A) && std::isfinite(u.b_m);
  return u;
}

double continuedErrorFactor(double dz, double L) {
  if (!(dz > 0.0) || !(L > 0.0)) return 1.0;
  // By parts, g² = 1 − a ∫₀^∞ e^{−a u} (1 + u²)^{−1/2} du, and with u = sinh t
  // the integral is ∫₀^T e^{−a sinh t} dt (T: e^{−40} left), a smooth
  // integrand at every a; Simpson's rule.
  const double a = 2.0 * dz / L;
  const double T = std::asinh(40.0 / a);
  constexpr int n = 2000;
  const double h = T / n;
  double s = 0.0;
  for (int i = 0; i <= n; ++i) s += std::exp(-a * std::sinh(i * h)) * (i == 0 || i == n ? 1.0 : (i % 2 ? 4.0 : 2.0));
  return std::sqrt(std::clamp(1.0 - a * s * h / 3.0, 0.0, 1.0));
}

ContinuedErrorTable::ContinuedErrorTable(double L, double max_dz, double step) : step_m_(step), length_m_(L) {
  // Nodes at dz = (i q)²: g falls steeply at the map (g² ≈ 1 − a ln(1/a)),
  // smoothly in √dz.
  const double top = std::max(max_dz, step);
  const auto n = static_cast<std::size_t>(std::ceil(top / step)) + 2;
  q_ = std::sqrt(top) / static_cast<double>(n - 2);
  g_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = static_cast<double>(i) * q_;
    g_[i] = continuedErrorFactor(r * r, L);
  }
}

double ContinuedErrorTable::at(double dz) const {
  if (!(dz > 0.0) || g_.empty()) return 1.0;
  const double x = std::sqrt(dz) / q_;
  const auto i = static_cast<std::size_t>(x);
  if (i + 1 >= g_.size()) return continuedErrorFactor(dz, length_m_);
  const double w = x - static_cast<double>(i);
  return g_[i] + w * (g_[i + 1] - g_[i]);
}

}  // namespace magvis::mag
