#pragma once
// Sensor error processes and the aircraft magnetic field for simulation.
//
// FOGM: first-order Gauss-Markov process x' = −x/τ + w, propagated exactly,
//   x_k = e^{−Δt/τ} x_{k−1} + σ √(1 − e^{−2Δt/τ}) n_k   (Groves 2013 §14.2.7),
// started from its stationary distribution N(0, σ²).
//
// Aircraft field, vector model in body axes (seed §2.1.4): permanent p [nT],
// induced I·B and eddy-current E·Ḃ (B the Earth's field in body axes [nT], Ḃ
// its rate [nT/s]):  B_ac = p + I B + E Ḃ.  A scalar magnetometer sees its
// projection on the Earth field, ĉ·B_ac (ĉ = B/|B|), which is exactly the
// Tolles-Lawson model with the coefficients tlCoefficientsOf() returns.
//
// Terms outside that model (AircraftExtraField, scenario aircraft_extra): a
// permanent moment drifting linearly in time d·t, a load whose body field s
// switches on and off (on and off times exponential with their means, from
// off at t = 0), and a quadratic induced response Q (B ∘ B) / 50 000 nT:
//   B_extra(t) = d t / 3600 + [load on] s + Q (B ∘ B) / 50 000.
#include <cstdint>
#include <random>

#include "magvis/core/eigen.hpp"
#include "magvis/mag/tolles_lawson.hpp"
#include "magvis/sim/scenario.hpp"

namespace magvis::sim {

class Fogm {
 public:
  Fogm(double sigma, double tau_s, std::uint64_t seed);
  /// Advances by dt [s] and returns the new value.
  double step(double dt_s);
  double value() const { return x_; }

 private:
  double sigma_, tau_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
  double x_ = 0.0;
};

struct AircraftFieldModel {
  Vec3 permanent_nT = Vec3::Zero();
  Mat3 induced = Mat3::Zero();  ///< [nT/nT]
  Mat3 eddy_s = Mat3::Zero();   ///< [nT per nT/s]
  Vec3 field(const Vec3& B_b_nT, const Vec3& Bdot_b_nT_per_s) const {
    return permanent_nT + induced * B_b_nT + eddy_s * Bdot_b_nT_per_s;
  }
};

class AircraftExtraField {
 public:
  AircraftExtraField(const AircraftExtraOptions& o, std::uint64_t seed);
  /// The extra body field [nT] at time t [s] (non-decreasing from call to
  /// call) for the Earth's field in body axes B_b [nT].
  Vec3 at(double t_s, const Vec3& B_b_nT);
  bool loadOn() const { return on_; }
  int switches() const { return switches_; }

 private:
  Vec3 drift_, step_;
  Mat3 Q_;
  double on_mean_, off_mean_, next_;
  bool on_ = false;
  int switches_ = 0;
  std::mt19937_64 rng_;
};

/// Tolles-Lawson coefficients (permanent + induced + eddy, 18, MagNav.jl order)
/// equivalent to ĉ·B_ac for per-sample differences at `rate_Hz`.
VecX tlCoefficientsOf(const AircraftFieldModel& m, double bt_scale_nT, double rate_Hz);

}  // namespace magvis::sim
