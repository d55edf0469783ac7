#include "magvis/filter/eskf.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace magvis::filter {

namespace {

// Regularized lower incomplete gamma P(a, x) by its series / continued fraction
// (Press et al., Numerical Recipes §6.2), enough for a bisection on x.
double gammaP(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double gln = std::lgamma(a);
  if (x < a + 1.0) {
    double sum = 1.0 / a, del = sum, ap = a;
    for (int n = 0; n < 500; ++n) {
      ap += 1.0;
      del *= x / ap;
      sum += del;
      if (std::abs(del) < std::abs(sum) * 1e-16) break;
    }
    return sum * std::exp(-x + a * std::log(x) - gln);
  }
  double b = x + 1.0 - a, c = 1.0 / 1e-300, d = 1.0 / b, h = d;
  for (int i = 1; i < 500; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-16) break;
  }
  return 1.0 - std::exp(-x + a * std::log(x) - gln) * h;
}

}  // namespace

double chiSquareQuantile(int dof, double p) {
  if (!(p > 0.0 && p < 1.0) || dof < 1) return std::numeric_limits<double>::quiet_NaN();
  // F(x) = P(k/2, x/2); bisection on a bracket that always holds the quantile.
  const double a = 0.5 * dof;
  double lo = 0.0, hi = 1.0;
  while (gammaP(a, 0.5 * hi) < p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (gammaP(a, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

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
