#include "magvis/filter/eskf.hpp"

#include "magvis/core/chi_square.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace magvis::filter {

double chiSquareQuantile(int dof, double p) { return magvis::chiSquareQuantile(static_cast<double>(dof), p); }

namespace {

constexpr int n = st::kDim;

// The first row t of the trailing rows of Φ that hold only their diagonal
// entry (n: none).
int diagonalRowsFrom(const StateMat& Phi) {
  int t = n;
  for (; t > 0; --t) {
    const int i = t - 1;
    for (int j = 0; j < n; ++j)
      if (j != i && Phi(i, j) != 0.0) return t;
  }
  return t;
}

// The first column c of the trailing columns that are zero in rows 0..t-1.
int zeroColumnsFrom(const StateMat& Phi, int t) {
  int c = n;
  for (; c > 0; --c) {
    const int j = c - 1;
    for (int i = 0; i < t; ++i)
      if (Phi(i, j) != 0.0) return c;
  }
  return c;
}

// x ← Φ x and P ← Φ P Φᵀ + Q_d for a Φ whose rows T.. hold only their
// diagonal entry and whose columns C.. are zero in rows 0..T-1.
template <int T, int C>
void predictBlocks(const StateMat& Phi, const StateMat& Qd, StateVec& x, StateMat& P) {
  const Mat<T, C> PhiT = Phi.template topLeftCorner<T, C>();
  StateVec y;
  y.template head<T>().noalias() = PhiT.lazyProduct(x.template head<C>());
  for (int i = T; i < n; ++i) y[i] = Phi(i, i) * x[i];
  x = y;
  const Mat<T, n> M = smallProduct(PhiT, P.template topRows<C>());  // Φ_T P
  StateMat X;
  X.template topLeftCorner<T, T>() = smallProduct(M.template leftCols<C>(), PhiT.transpose());
  for (int j = T; j < n; ++j) {
    const double pj = Phi(j, j);
    X.col(j).template head<T>() = M.col(j) * pj;
    X.row(j).template head<T>() = X.col(j).template head<T>().transpose();  // P is symmetric
    for (int i = T; i < n; ++i) X(i, j) = Phi(i, i) * P(i, j) * pj;
  }
  X += Qd;
  P = 0.5 * (X + X.transpose());
}

}  // namespace

void Eskf::predict(const StateMat& Phi, const StateMat& Qd) {
  // The error-state layout: position, velocity and attitude (rows 0-8) depend
  // on the INS states 0-14; the INS biases and the two sensor biases are
  // Gauss-Markov processes (diagonal rows). The blocks are taken one row and
  // one column larger (10 × 16: the first bias row is diagonal, column 15 is
  // zero in rows 0-9), as even sizes vectorize.
  constexpr int kNavRows = st::kAccBias.idx + 1, kInsCols = st::kMagBias.idx + 1;
  const int t = diagonalRowsFrom(Phi);
  if (t <= kNavRows && zeroColumnsFrom(Phi, t) <= kInsCols)
    predictBlocks<kNavRows, kInsCols>(Phi, Qd, x_, P_);
  else
    predictBlocks<n, n>(Phi, Qd, x_, P_);
}

template <int M>
UpdateReport Eskf::update(const Vec<M>& nu, const Mat<M, st::kDim>& H, const Mat<M, M>& R, double gate_prob) {
  static_assert(M >= 1 && M <= 3, "measurement dimension 1..3");
  UpdateReport r;
  r.dim = M;
  r.innovation.head<M>() = nu;
  // The columns of H with a nonzero entry; the others contribute exact zeros.
  int nz[n];
  int nnz = 0;
  for (int j = 0; j < n; ++j)
    if (!H.col(j).isZero(0.0)) nz[nnz++] = j;
  Mat<n, M> PHt = Mat<n, M>::Zero();
  for (int q = 0; q < nnz; ++q) PHt.noalias() += P_.col(nz[q]) * H.col(nz[q]).transpose();
  Mat<M, M> HPHt = Mat<M, M>::Zero();
  for (int q = 0; q < nnz; ++q) HPHt.noalias() += H.col(nz[q]) * PHt.row(nz[q]);
  const Mat<M, M> S = HPHt + R;
  r.S.topLeftCorner<M, M>() = S;
  const Eigen::LLT<Mat<M, M>> llt(S);
  if (llt.info() != Eigen::Success) {
    r.reason = RejectReason::kNotPositive;
    return r;
  }
  r.nis = nu.dot(llt.solve(nu));
  if (gate_prob > 0.0 && gate_prob < 1.0) {
    if (!(gate_prob_[M] == gate_prob)) {
      gate_[M] = chiSquareQuantile(M, gate_prob);
      gate_prob_[M] = gate_prob;
    }
    r.gate = gate_[M];
    if (!(r.nis <= r.gate)) {
      r.reason = RejectReason::kGate;
      return r;
    }
  }
  // K = P Hᵀ S⁻¹, as the solve S Kᵀ = H P.
  const Mat<n, M> K = llt.solve(PHt.transpose()).transpose();
  x_ += K * nu;
  // Joseph form: A = P − K (H P), P ← A + (K R − A Hᵀ) Kᵀ. H P = (P Hᵀ)ᵀ, P
  // being symmetric (the same sums).
  const Mat<M, n> HP = PHt.transpose();
  Mat<n, M> AHt = Mat<n, M>::Zero();
  for (int q = 0; q < nnz; ++q) {
    const int j = nz[q];
    const Vec<n> a = P_.col(j) - K * HP.col(j);  // column j of A
    AHt.noalias() += a * H.col(j).transpose();
  }
  const Mat<n, M> B = K * R - AHt;
  StateMat X;
  for (int j = 0; j < n; ++j) {
    auto xj = X.col(j);
    xj = P_.col(j);
    for (int k = 0; k < M; ++k) xj.noalias() += B.col(k) * K(j, k) - K.col(k) * HP(k, j);
  }
  P_ = 0.5 * (X + X.transpose());
  r.accepted = true;
  return r;
}

template UpdateReport Eskf::update<1>(const Vec<1>&, const Mat<1, st::kDim>&, const Mat<1, 1>&, double);
template UpdateReport Eskf::update<2>(const Vec<2>&, const Mat<2, st::kDim>&, const Mat<2, 2>&, double);
template UpdateReport Eskf::update<3>(const Vec<3>&, const Mat<3, st::kDim>&, const Mat<3, 3>&, double);

}  // namespace magvis::filter
