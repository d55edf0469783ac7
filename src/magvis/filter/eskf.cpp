#include "magvis/filter/eskf.hpp"

#include "magvis/core/chi_square.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace magvis::filter {

double chiSquareQuantile(int dof, double p) { return magvis::chiSquareQuantile(static_cast<double>(dof), p); }

void Eskf::predict(const StateMat& Phi, const StateMat& Qd) {
  x_ = Phi * x_;
  const StateMat P = Phi * P_ * Phi.transpose() + Qd;
  P_ = 0.5 * (P + P.transpose());
}

template <int M>
UpdateReport Eskf::update(const Vec<M>& nu, const Mat<M, st::kDim>& H, const Mat<M, M>& R, double gate_prob) {
  static_assert(M >= 1 && M <= 3, "measurement dimension 1..3");
  UpdateReport r;
  r.dim = M;
  r.innovation.head<M>() = nu;
  const Mat<st::kDim, M> PHt = P_ * H.transpose();
  const Mat<M, M> S = H * PHt + R;
  r.S.topLeftCorner<M, M>() = S;
  const Eigen::LLT<Mat<M, M>> llt(S);
  if (llt.info() != Eigen::Success) {
    r.reason = RejectReason::kNotPositive;
    return r;
  }
  r.nis = nu.dot(llt.solve(nu));
  if (gate_prob > 0.0 && gate_prob < 1.0) {
    r.gate = chiSquareQuantile(M, gate_prob);
    if (!(r.nis <= r.gate)) {
      r.reason = RejectReason::kGate;
      return r;
    }
  }
  // K = P Hᵀ S⁻¹, as the solve S Kᵀ = H P.
  const Mat<st::kDim, M> K = llt.solve(PHt.transpose()).transpose();
  x_ += K * nu;
  const StateMat IKH = StateMat::Identity() - K * H;
  const StateMat P = IKH * P_ * IKH.transpose() + K * R * K.transpose();
  P_ = 0.5 * (P + P.transpose());
  r.accepted = true;
  return r;
}

template UpdateReport Eskf::update<1>(const Vec<1>&, const Mat<1, st::kDim>&, const Mat<1, 1>&, double);
template UpdateReport Eskf::update<2>(const Vec<2>&, const Mat<2, st::kDim>&, const Mat<2, 2>&, double);
template UpdateReport Eskf::update<3>(const Vec<3>&, const Mat<3, st::kDim>&, const Mat<3, 3>&, double);

}  // namespace magvis::filter
