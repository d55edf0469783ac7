#include "magvis/sim/sensors.hpp"

#include <cmath>

namespace magvis::sim {

Fogm::Fogm(double sigma, double tau_s, std::uint64_t seed) : sigma_(sigma), tau_(tau_s), rng_(seed) {
  x_ = sigma_ * n01_(rng_);
}

double Fogm::step(double dt_s) {
  const double a = std::exp(-dt_s / tau_);
  x_ = a * x_ + sigma_ * std::sqrt(1.0 - a * a) * n01_(rng_);
  return x_;
}

AircraftExtraField::AircraftExtraField(const AircraftExtraOptions& o, std::uint64_t seed)
    : drift_(o.permanent_drift_nT_per_h[0], o.permanent_drift_nT_per_h[1], o.permanent_drift_nT_per_h[2]),
      step_(o.load_step_nT[0], o.load_step_nT[1], o.load_step_nT[2]),
      on_mean_(o.load_on_mean_s),
      off_mean_(o.load_off_mean_s),
      rng_(seed) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Q_(i, j) = o.induced_quadratic[static_cast<std::size_t>(3 * i + j)];
  next_ = std::exponential_distribution<double>(1.0 / off_mean_)(rng_);
}

Vec3 AircraftExtraField::at(double t, const Vec3& B) {
  while (t >= next_) {
    on_ = !on_;
    ++switches_;
    next_ += std::exponential_distribution<double>(1.0 / (on_ ? on_mean_ : off_mean_))(rng_);
  }
  return drift_ * (t / 3600.0) + (on_ ? step_ : Vec3::Zero()) + Q_ * B.cwiseProduct(B) / 50000.0;
}

VecX tlCoefficientsOf(const AircraftFieldModel& m, double s, double rate_Hz) {
  // ĉᵀ I B = Bt Σ I_ij ĉi ĉj and the TL induced columns are Bt ĉi ĉj / s for
  // i ≤ j; ĉᵀ E Ḃ with Ḃ = rate · (per-sample difference), columns ĉi Ḃj / s.
  const Mat3& I = m.induced;
  const Mat3& E = m.eddy_s;
  VecX a(18);
  a << m.permanent_nT.x(), m.permanent_nT.y(), m.permanent_nT.z(),  //
      s * I(0, 0), s * (I(0, 1) + I(1, 0)), s * (I(0, 2) + I(2, 0)), s * I(1, 1), s * (I(1, 2) + I(2, 1)),
      s * I(2, 2),  //
      s * rate_Hz * E(0, 0), s * rate_Hz * E(0, 1), s * rate_Hz * E(0, 2), s * rate_Hz * E(1, 0), s * rate_Hz * E(1, 1),
      s * rate_Hz * E(1, 2), s * rate_Hz * E(2, 0), s * rate_Hz * E(2, 1), s * rate_Hz * E(2, 2);
  return a;
}

}  // namespace magvis::sim
