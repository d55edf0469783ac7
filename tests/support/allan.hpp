#pragma once
// Sensor error statistics for tests: overlapping Allan deviation, sample
// autocorrelation and a first-order Gauss-Markov (FOGM) fit.
//
// Allan variance (IEEE Std 952-1997 Annex C; El-Sheimy, Hou & Niu 2008, IEEE
// Trans. Instrum. Meas. 57(1), the overlapping estimator): with
// θ_k = Σ_{i<k} y_i dt the integral of a rate series y sampled at dt
// (θ_0 = 0, L = N + 1 points) and τ = m dt,
//   σ²(τ) = 1 / (2 τ² (L − 2m)) · Σ_{k=0}^{L−2m−1} (θ_{k+2m} − 2 θ_{k+m} + θ_k)².
// IMU increments (Δθ, Δv) are already y dt, so their running sum is θ.
// White rate noise of density N gives σ(τ) = N / √τ (slope −1/2 in log-log).
//
// FOGM b_k = φ b_{k−1} + w_k with φ = e^{−dt/τ} (Groves 2013 §14.2.7) has
// autocorrelation ρ(k) = e^{−k dt/τ}. fitFogm() takes σ as the sample standard
// deviation and τ = −dt / ln ρ̂(1) (the lag-one estimate: its relative spread is
// ≈ √(2τ/T) for a record of span T, independent of dt); it also reports the lag
// where ρ̂ falls to 1/e, interpolated linearly between neighbouring lags
// (spread ≈ 2.1 √(τ/T)), as a cross-check.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace magvis::test {

/// θ_0 = 0, θ_k = Σ_{i<k} increments_i (k = 1..N): the integral of the rate.
inline std::vector<double> cumulativeSum(const std::vector<double>& increments) {
  std::vector<double> theta(increments.size() + 1, 0.0);
  double s = 0.0;
  for (std::size_t k = 0; k < increments.size(); ++k) {
    s += increments[k];
    theta[k + 1] = s;
  }
  return theta;
}

/// Overlapping Allan deviation at τ = m dt from the integral θ (θ_0 first);
/// NaN when the record is shorter than two clusters (L ≤ 2m) or m = 0.
inline double allanDeviationOfIntegral(const std::vector<double>& theta, double dt, std::size_t m) {
  const std::size_t len = theta.size();
  if (m == 0 || len <= 2 * m) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t terms = len - 2 * m;
  double sum = 0.0;
  for (std::size_t k = 0; k < terms; ++k) {
    const double d = theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k];
    sum += d * d;
  }
  const double tau = static_cast<double>(m) * dt;
  return std::sqrt(sum / (2.0 * tau * tau * static_cast<double>(terms)));
}

/// Overlapping Allan deviation of a series of increments (y_k dt, e.g. Δθ [rad]
/// or Δv [m/s]) for each cluster size in `m`; σ in rate units (rad/s, m/s²).
inline std::vector<double> allanDeviationOfIncrements(const std::vector<double>& increments, double dt,
                                                      const std::vector<std::size_t>& m) {
  const std::vector<double> theta = cumulativeSum(increments);
  std::vector<double> out;
  out.reserve(m.size());
  for (const std::size_t mi : m) out.push_back(allanDeviationOfIntegral(theta, dt, mi));
  return out;
}

/// Overlapping Allan deviation of a rate series y_k sampled at dt, for each
/// cluster size in `m` (τ = m dt).
inline std::vector<double> allanDeviation(const std::vector<double>& rate, double dt,
                                          const std::vector<std::size_t>& m) {
  std::vector<double> increments(rate.size());
  for (std::size_t k = 0; k < rate.size(); ++k) increments[k] = rate[k] * dt;
  return allanDeviationOfIncrements(increments, dt, m);
}

inline double sampleMean(const std::vector<double>& x) {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0.0;
  for (const double v : x) s += v;
  return s / static_cast<double>(x.size());
}

/// Sample standard deviation (divisor N − 1).
inline double sampleStd(const std::vector<double>& x) {
  if (x.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  const double mean = sampleMean(x);
  double s = 0.0;
  for (const double v : x) s += (v - mean) * (v - mean);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

/// Sample autocorrelation of x at `lag`, centred on the sample mean, the usual
/// biased estimator ρ̂(k) = Σ_{i<N−k} (x_i − x̄)(x_{i+k} − x̄) / Σ_i (x_i − x̄)²;
/// NaN for a constant or empty series.
inline double autocorrelation(const std::vector<double>& x, std::size_t lag) {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double mean = sampleMean(x);
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) den += (x[i] - mean) * (x[i] - mean);
  for (std::size_t i = 0; i + lag < x.size(); ++i) num += (x[i] - mean) * (x[i + lag] - mean);
  return den > 0.0 ? num / den : std::numeric_limits<double>::quiet_NaN();
}

struct FogmFit {
  double sigma;             ///< sample standard deviation [units of x]
  double rho1;              ///< ρ̂(1) [-]
  double tau_s;             ///< −dt / ln ρ̂(1) [s]; NaN unless 0 < ρ̂(1) < 1
  double tau_one_over_e_s;  ///< lag where ρ̂ falls to 1/e, interpolated [s]; NaN if never
};

/// FOGM σ and τ from a record x sampled at dt (see the header comment for the
/// estimators). The 1/e crossing is located by doubling the lag until ρ̂ < 1/e,
/// then bisecting, so it costs O(N log(τ/dt)); lags beyond N/2 are not tried.
inline FogmFit fitFogm(const std::vector<double>& x, double dt) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  FogmFit fit{sampleStd(x), nan, nan, nan};
  if (!(fit.sigma > 0.0)) return fit;
  fit.rho1 = autocorrelation(x, 1);
  if (fit.rho1 > 0.0 && fit.rho1 < 1.0) fit.tau_s = -dt / std::log(fit.rho1);

  const double target = std::exp(-1.0);
  const std::size_t max_lag = x.size() / 2;
  std::size_t lo = 0, hi = 1;  // ρ̂(lo) ≥ 1/e (ρ̂(0) = 1); find hi with ρ̂(hi) < 1/e
  double rho_lo = 1.0, rho_hi = fit.rho1;
  while (!(rho_hi < target)) {
    if (hi >= max_lag) return fit;
    lo = hi;
    rho_lo = rho_hi;
    hi = std::min(2 * hi, max_lag);
    rho_hi = autocorrelation(x, hi);
  }
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    const double rho_mid = autocorrelation(x, mid);
    if (rho_mid < target) {
      hi = mid;
      rho_hi = rho_mid;
    } else {
      lo = mid;
      rho_lo = rho_mid;
    }
  }
  const double frac = (rho_lo - target) / (rho_lo - rho_hi);
  fit.tau_one_over_e_s = (static_cast<double>(lo) + frac) * dt;
  return fit;
}

}  // namespace magvis::test
