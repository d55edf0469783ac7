#pragma once
// The error-state Kalman filter core: the one owner of the covariance P.
//
// State layout (compile time): the 15 Pinson INS error states of
// ins/error_state.hpp (same order, units, and the sign truth = estimate +
// error), then one FOGM magnetic bias [nT], one barometer bias [m] and the
// map's error at the aircraft [nT]:
//
//  idx   block      meaning
//  0-14  (ins::es)  δp N,E,D [m], δv N,E,D [m/s], ψ [rad], δb_a [m/s²], δb_g [rad/s]
//  15    kMagBias   δb_mag: scalar-magnetometer bias (temporal variation, map level) [nT]
//  16    kBaroBias  δb_baro: barometer bias [m]
//  17    kMapError  δm: the map's error where the aircraft is, a Gauss-Markov
//                   process over the distance flown [nT] (engine/navigator.hpp)
//
// predict:  P ← Φ P Φᵀ + Q_d                          (Groves 2013 eq. 3.15)
// update:   ν = z − h(x̂),  S = H P Hᵀ + R (factored by LLT, never inverted),
//           K = P Hᵀ S⁻¹ (as a solve), x ← x + K ν,
//           P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ        (Joseph form, eq. 3.58)
//           and P symmetrized; gated when ν ᵀ S⁻¹ ν exceeds the χ² quantile
//           of the measurement dimension at the gate probability.
// The error state x is injected into the full state by the navigator, which
// then calls resetErrors() (closed loop); P is unchanged by the reset (the
// reset Jacobian is the identity to first order for this error definition).
//
// Evaluation (same formulas, fewer operations; P is kept exactly symmetric,
// the initial P included, and both steps rely on it):
//  - predict: the trailing rows of Φ that hold only their diagonal entry (the
//    bias states of a Gauss-Markov model) and the trailing columns that are
//    zero in the other rows are found at each call; with t leading rows Φ_T,
//    M = Φ_T P (t×n), (Φ P Φᵀ)_TT = M Φ_Tᵀ, (Φ P Φᵀ)_Tj = M_:j φ_j and
//    (Φ P Φᵀ)_ij = φ_i P_ij φ_j for the diagonal rows. A Φ without such rows
//    takes the same path with t = n (the dense product).
//  - update: only the columns of H with a nonzero entry enter P Hᵀ and H P,
//    and the Joseph form is evaluated in O(n² m) as
//      A = P − K (H P),  P ← A + (K R − A Hᵀ) Kᵀ
//    (= A − A Hᵀ Kᵀ + K R Kᵀ = (I − K H) P (I − K H)ᵀ + K R Kᵀ exactly, without
//    forming I − K H), then symmetrized.
//  - the χ² gate quantile is computed once per dimension and gate probability.
#include <cstdint>
#include <limits>

#include "magvis/core/eigen.hpp"
#include "magvis/core/state_block.hpp"
#include "magvis/ins/error_state.hpp"
#include "magvis/sample/solution.hpp"

namespace magvis::filter {

namespace st {
constexpr Block kPos = ins::es::kPos;
constexpr Block kVel = ins::es::kVel;
constexpr Block kAtt = ins::es::kAtt;
constexpr Block kAccBias = ins::es::kAccBias;
constexpr Block kGyroBias = ins::es::kGyroBias;
constexpr Block kMagBias{15, 1};
constexpr Block kBaroBias{16, 1};
constexpr Block kMapError{17, 1};
constexpr int kDim = 18;
}  // namespace st

using StateVec = Vec<st::kDim>;
using StateMat = Mat<st::kDim, st::kDim>;

/// χ² quantile for the gate (core/chi_square.hpp).
double chiSquareQuantile(int dof, double p);

static_assert(st::kDim == kFilterStates, "sample/solution.hpp: kFilterStates is the filter's state count");

/// What one update did (ARCHITECTURE §4): the vocabulary's types (sample/solution.hpp).
using RejectReason = magvis::RejectReason;
using UpdateReport = magvis::UpdateReport;

class Eskf {
 public:
  /// P0 is symmetrized (a symmetric P0 is kept as it is).
  explicit Eskf(const StateMat& P0) : P_(0.5 * (P0 + P0.transpose())) { x_.setZero(); }

  const StateVec& x() const { return x_; }
  const StateMat& P() const { return P_; }
  void resetErrors() { x_.setZero(); }
  /// Replaces P (initialization, or a user reset); symmetrized.
  void setP(const StateMat& P) { P_ = 0.5 * (P + P.transpose()); }
  /// P_ii += q: process noise of one state between predictions (P stays symmetric).
  void addVariance(int i, double q) { P_(i, i) += q; }

  /// P ← Φ P Φᵀ + Q_d; also x ← Φ x (zero in closed loop between updates).
  void predict(const StateMat& Phi, const StateMat& Qd);

  /// Measurement update of dimension M ∈ {1, 2, 3}. gate_prob ≤ 0 or ≥ 1:
  /// no gate. Returns the report; the state changes only when accepted.
  template <int M>
  UpdateReport update(const Vec<M>& innovation, const Mat<M, st::kDim>& H, const Mat<M, M>& R, double gate_prob);

 private:
  StateVec x_;
  StateMat P_;
  // χ² gate per measurement dimension (index M): the probability it was computed for.
  double gate_prob_[4] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
                          std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  double gate_[4] = {0.0, 0.0, 0.0, 0.0};
};

}  // namespace magvis::filter
