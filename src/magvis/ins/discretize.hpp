#pragma once
// Discretization of a linear time-invariant (over dt) error model
// ẋ = F x + G w,  E[w wᵀ] = Q δ(t-τ):
//   Φ = exp(F dt)
//   Q_d = ∫₀^dt exp(F s) G Q Gᵀ exp(Fᵀ s) ds
// Methods:
//  - kVanLoan: exact, from the exponential of the 2N×2N block matrix
//      M = [[-F, G Q Gᵀ], [0, Fᵀ]] dt,  Φ = (e^M)₂₂ᵀ,  Q_d = Φ (e^M)₁₂
//    (Van Loan 1978; Brown & Hwang 2012 §3.9).
//  - kTrapezoidal: Φ = exp(F dt) and Q_d ≈ ½ (Φ G Q Gᵀ Φᵀ + G Q Gᵀ) dt
//    (Groves 2013 eq. 3.33 family), error O(dt³).
//  - kSeries: Φ = Σ_{n≤order} (F dt)ⁿ/n! and trapezoidal Q_d; for the
//    real-time path where ‖F dt‖ ≪ 1 (checked against exp in the tests).
// exp() is Eigen's MatrixFunctions (Padé with scaling and squaring).
#include <unsupported/Eigen/MatrixFunctions>

#include "magvis/core/eigen.hpp"

namespace magvis::ins {

enum class Discretization { kVanLoan, kTrapezoidal, kSeries };

template <int N>
struct Discrete {
  Mat<N, N> Phi;
  Mat<N, N> Qd;
};

template <int N>
Mat<N, N> seriesExp(const Mat<N, N>& A, int order) {
  Mat<N, N> term = Mat<N, N>::Identity();
  Mat<N, N> sum = term;
  for (int n = 1; n <= order; ++n) {
    term = (term * A / static_cast<double>(n)).eval();
    sum += term;
  }
  return sum;
}

/// Φ and Q_d for ẋ = F x + G w over dt [s]; GQGt = G Q Gᵀ.
template <int N>
Discrete<N> discretize(const Mat<N, N>& F, const Mat<N, N>& GQGt, double dt,
                       Discretization method = Discretization::kVanLoan, int series_order = 3) {
  Discrete<N> out;
  switch (method) {
    case Discretization::kVanLoan: {
      Mat<2 * N, 2 * N> M = Mat<2 * N, 2 * N>::Zero();
      M.template topLeftCorner<N, N>() = -F * dt;
      M.template topRightCorner<N, N>() = GQGt * dt;
      M.template bottomRightCorner<N, N>() = F.transpose() * dt;
      const Mat<2 * N, 2 * N> E = M.exp();
      out.Phi = E.template bottomRightCorner<N, N>().transpose();
      out.Qd = out.Phi * E.template topRightCorner<N, N>();
      out.Qd = (0.5 * (out.Qd + out.Qd.transpose())).eval();
      return out;
    }
    case Discretization::kTrapezoidal:
      out.Phi = (F * dt).exp();
      break;
    case Discretization::kSeries:
      out.Phi = seriesExp<N>(F * dt, series_order);
      break;
  }
  out.Qd = 0.5 * (out.Phi * GQGt * out.Phi.transpose() + GQGt) * dt;
  return out;
}

/// P ← Φ P Φᵀ + Q_d, kept exactly symmetric.
template <int N>
void propagateCovariance(Mat<N, N>& P, const Discrete<N>& d) {
  P = d.Phi * P * d.Phi.transpose() + d.Qd;
  P = (0.5 * (P + P.transpose())).eval();
}

}  // namespace magvis::ins
