#pragma once
// A marginalized (Rao-Blackwellized) particle filter for an error state whose
// horizontal position error is what a map measurement makes non-linear:
// the two horizontal position errors x_n in particles, every other error
// state x_l (velocity, attitude, the sensor biases, the map's error...)
// analytic, a Gaussian per particle (Schön, Gustafsson & Nordlund 2005,
// "Marginalized particle filters for mixed linear/nonlinear state-space
// models"; Canciani 2016 on magnetic anomaly navigation).
//
// Model (the ESKF's discrete error model, the state split as x = [x_n; x_l]
// by the indices of the two position states):
//   x(k+1) = Φ x(k) + w,  w ~ N(0, Q_d)  (any Φ and Q_d: the cross terms
//            between x_n and x_l, in Φ and in Q_d, are kept)
//   y      = g(x_n) + H_l x_l + e,  e ~ N(0, R)  (g: the map at the particle's
//            position; or H_n x_n for a position fix)
// Because Φ, Q_d, H_l and R do not depend on the particle, the covariance P
// of x_l given a particle's x_n is the same for all particles: one Riccati
// recursion, shared; each particle keeps its own mean x̂_l. So the cost per
// particle is a matrix-vector product of the linear substate's size, not a
// Kalman filter of its own (a per-particle covariance would be needed only
// if H_l or Φ depended on x_n, e.g. a map gradient entering H_l; the map's
// value enters g, not H_l).
//
// Time update, exact for a linear-Gaussian transition: for particle i the
// prediction of [x_n; x_l] is Gaussian with mean
//   m_n = Φ_nn x_n + Φ_nl x̂_l,  m_l = Φ_ln x_n + Φ_ll x̂_l
// and covariance [[N, Mᵀ], [M, V]], N = Φ_nl P Φ_nlᵀ + Q_nn,
// M = Φ_ll P Φ_nlᵀ + Q_ln, V = Φ_ll P Φ_llᵀ + Q_ll; x_n is drawn from its
// marginal N(m_n, N) and x̂_l conditioned on the draw:
//   x̂_l ← m_l + G (x_n − m_n),  G = M N⁻¹,  P ← V − G N Gᵀ.
// Measurement update: S = H_l P H_lᵀ + R, each particle weighted by
// N(y; g(x_n) + H_l x̂_l, S) (log weights), then x̂_l += K (y − ŷ),
// K = P H_lᵀ S⁻¹, P ← P − K S Kᵀ. Particles off the map (g undefined) keep
// their weight times the smallest on-map likelihood (they are not known to
// be worse than the worst particle that could be scored).
// Resampling: systematic, when the effective sample size 1/Σw² falls below
// `resample_ess` × N; then roughening (Gordon, Salmond & Smith 1993): each
// particle's x_n moved by N(0, (K E_j N^(-1/2))²) per axis, E_j the spread
// (max − min) of the particles along axis j and K = `roughening`.
//
// Determinism: the particles are processed in fixed chunks of kChunk, each
// chunk drawing from its own generator seeded by (seed, step, chunk); the
// result is the same bit for bit whatever the number of threads.
#include <cstdint>
#include <functional>
#include <vector>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"

namespace magvis::filter {

struct MpfOptions {
  int particles = 2000;
  double resample_ess = 0.5;  ///< resample when the effective sample size is below this share of the particles
  double roughening = 0.2;    ///< Gordon's K (0: none)
  std::uint64_t seed = 1;
  int threads = 1;  ///< worker threads for the particles (the result does not depend on it)
};

/// What one measurement update did.
struct MpfUpdate {
  bool used = false;  ///< false: no particle could be scored (all off the map), nothing changed
  int off_map = 0;    ///< particles without a predicted measurement
  double ess = 0.0;   ///< effective sample size after the update, before any resampling
  bool resampled = false;
  double log_likelihood = 0.0;  ///< log of the mean likelihood of the measurement over the particles
};

class MarginalizedParticleFilter {
 public:
  static constexpr int kChunk = 256;  ///< particles per generator (and per task)

  /// The full error state of dimension n ≥ 3 with the two horizontal
  /// position errors at indices `pos_n`, `pos_e`; the prior N(x0, P0): the
  /// particles drawn from its x_n marginal, each x̂_l conditioned on its draw.
  static Result<MarginalizedParticleFilter> create(const VecX& x0, const MatX& P0, int pos_n, int pos_e,
                                                   const MpfOptions& o = {});
  /// The same with the horizontal position error uniform over the box
  /// [−half_n, half_n] × [−half_e, half_e] [m] around x0's (x_l's prior
  /// Gaussian, independent of it).
  static Result<MarginalizedParticleFilter> createInBox(const VecX& x0, const MatX& P0, int pos_n, int pos_e,
                                                        double half_n_m, double half_e_m, const MpfOptions& o = {});

  int size() const { return n_; }  ///< the full state's dimension
  int particles() const { return static_cast<int>(w_.size()); }

  /// x ← Φ x + w, w ~ N(0, Qd), both n × n.
  void predict(const MatX& Phi, const MatX& Qd);

  /// The predicted measurement of a particle from its horizontal position
  /// error x_n (N, E) [m]: false when there is none (off the map).
  using Predict = std::function<bool(const Vec2& xn, VecX& g)>;
  /// y (m values) = g(x_n) + H x + e, e ~ N(0, R); H (m × n) must be zero in
  /// the two position columns (x_n enters through g alone).
  Result<MpfUpdate> update(const VecX& y, const Predict& g, const MatX& H, const MatX& R);

  /// The weighted mean and covariance of the full error state (the
  /// particles' spread of x_n and x̂_l, plus the shared P).
  VecX mean() const;
  MatX covariance() const;
  /// The horizontal position error's mean and covariance alone.
  Vec2 positionMean() const;
  Mat2 positionCovariance() const;
  double ess() const;  ///< effective sample size 1/Σw²

  /// The particles (x_n, weight) as they are, for tests and plots.
  const std::vector<Vec2>& positions() const { return xn_; }
  const std::vector<double>& weights() const { return w_; }
  std::uint64_t step() const { return step_; }

 private:
  MarginalizedParticleFilter() = default;
  void resample();
  // Runs fn(chunk, first, last) over the particles' chunks on the threads.
  void forChunks(const std::function<void(int, int, int)>& fn) const;

  MpfOptions o_;
  int n_ = 0, pn_ = 0, pe_ = 1;
  std::vector<int> lin_;    ///< indices of the linear states in the full state
  std::vector<Vec2> xn_;    ///< particles' x_n
  std::vector<VecX> xl_;    ///< particles' x̂_l
  std::vector<double> w_;   ///< normalised weights
  MatX P_;                  ///< shared covariance of x_l given x_n
  std::uint64_t step_ = 0;  ///< draws so far (seeds the chunks' generators)
};

}  // namespace magvis::filter
