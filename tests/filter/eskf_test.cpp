#include "magvis/filter/eskf.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <random>

namespace magvis::filter {

TEST(ChiSquare, QuantilesMatchTables) {
  // NIST/Abramowitz & Stegun table values.
  EXPECT_NEAR(chiSquareQuantile(1, 0.95), 3.841459, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(1, 0.999), 10.827566, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(2, 0.95), 5.991465, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(2, 0.999), 13.815511, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(3, 0.95), 7.814728, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(3, 0.999), 16.266236, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(17, 0.5), 16.338182, 1e-5);
  EXPECT_TRUE(std::isnan(chiSquareQuantile(1, 1.0)));
}

namespace {
StateMat randomSpd(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  StateMat A;
  for (int i = 0; i < st::kDim; ++i)
    for (int j = 0; j < st::kDim; ++j) A(i, j) = n(rng);
  return A * A.transpose() + StateMat::Identity();
}

// The textbook dense evaluation, for comparison with the filter's.
void densePredict(StateVec& x, StateMat& P, const StateMat& Phi, const StateMat& Qd) {
  x = Phi * x;
  const StateMat Y = Phi * P * Phi.transpose() + Qd;
  P = 0.5 * (Y + Y.transpose());
}

template <int M>
void denseUpdate(StateVec& x, StateMat& P, const Vec<M>& nu, const Mat<M, st::kDim>& H, const Mat<M, M>& R) {
  const Mat<M, M> S = H * P * H.transpose() + R;
  const Mat<st::kDim, M> K = P * H.transpose() * S.inverse();
  x += K * nu;
  const StateMat IKH = StateMat::Identity() - K * H;
  const StateMat Y = IKH * P * IKH.transpose() + K * R * K.transpose();
  P = 0.5 * (Y + Y.transpose());
}

double relativeDiff(const StateMat& a, const StateMat& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

template <int M>
Mat<M, M> randomSpdM(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Mat<M, M> A;
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < M; ++j) A(i, j) = n(rng);
  return A * A.transpose() + Mat<M, M>::Identity();
}

// Random Φ: dense, or of the error-state form the filter evaluates by blocks
// (rows 9-16 diagonal, columns 15-16 zero in rows 0-8), or with fewer
// diagonal rows than that form.
StateMat randomPhi(std::mt19937_64& rng, int diagonal_from, int zero_columns_from) {
  std::normal_distribution<double> n(0.0, 1.0);
  StateMat Phi = StateMat::Zero();
  for (int i = 0; i < st::kDim; ++i)
    for (int j = 0; j < st::kDim; ++j) {
      if (i >= diagonal_from && j != i) continue;
      if (i < diagonal_from && j >= zero_columns_from) continue;
      Phi(i, j) = (i == j ? 1.0 : 0.0) + 0.3 * n(rng);
    }
  return Phi;
}

template <int M>
Mat<M, st::kDim> randomH(std::mt19937_64& rng, bool sparse) {
  std::normal_distribution<double> n(0.0, 1.0);
  Mat<M, st::kDim> H = Mat<M, st::kDim>::Zero();
  for (int r = 0; r < M; ++r)
    for (int j = 0; j < st::kDim; ++j)
      if (!sparse || (j + 2 * r) % 5 == 0) H(r, j) = n(rng);
  return H;
}

template <int M>
void checkUpdateAgainstDense(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const StateMat P0 = randomSpd(rng);
    const Mat<M, st::kDim> H = randomH<M>(rng, trial % 2 == 1);
    const Mat<M, M> R = randomSpdM<M>(rng);
    Vec<M> nu;
    for (int r = 0; r < M; ++r) nu[r] = n(rng);
    Eskf f(P0);
    const UpdateReport rep = f.update<M>(nu, H, R, 0.0);
    ASSERT_TRUE(rep.accepted);
    StateVec x = StateVec::Zero();
    StateMat P = P0;
    denseUpdate<M>(x, P, nu, H, R);
    EXPECT_LE(relativeDiff(f.P(), P), 1e-12) << "M = " << M << ", trial " << trial;
    EXPECT_LE((f.x() - x).cwiseAbs().maxCoeff(), 1e-12 * x.cwiseAbs().maxCoeff()) << "M = " << M;
    EXPECT_EQ((f.P() - f.P().transpose()).cwiseAbs().maxCoeff(), 0.0);
  }
}

}  // namespace

// predict and update (evaluated by blocks and in O(n² m)) equal the dense
// textbook products on random SPD P, random Φ, Q_d, H, R, for M = 1, 2, 3.
TEST(Eskf, PredictAndUpdateEqualTheDenseReference) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const int forms[][2] = {{st::kDim, st::kDim}, {9, 15}, {12, 15}, {9, 17}, {15, 17}, {0, 0}};
  for (const auto& form : forms) {
    for (int trial = 0; trial < 10; ++trial) {
      const StateMat P0 = randomSpd(rng);
      const StateMat Phi = randomPhi(rng, form[0], form[1]);
      const StateMat Qd = randomSpd(rng);
      StateVec x0;
      for (int i = 0; i < st::kDim; ++i) x0[i] = n(rng);
      Eskf f(P0);
      // A nonzero error state, to check x ← Φ x too: one unit-noise update of
      // the last state moves x by K ν.
      Mat<1, st::kDim> H = Mat<1, st::kDim>::Zero();
      H(0, st::kDim - 1) = 1.0;
      ASSERT_TRUE(f.update<1>(Vec<1>::Constant(1.0), H, Mat<1, 1>::Constant(1.0), 0.0).accepted);
      StateVec x = f.x();
      StateMat P = f.P();
      f.predict(Phi, Qd);
      densePredict(x, P, Phi, Qd);
      EXPECT_LE(relativeDiff(f.P(), P), 1e-12) << "form " << form[0] << "/" << form[1] << ", trial " << trial;
      EXPECT_LE((f.x() - x).cwiseAbs().maxCoeff(), 1e-12 * x.cwiseAbs().maxCoeff());
      EXPECT_EQ((f.P() - f.P().transpose()).cwiseAbs().maxCoeff(), 0.0);
    }
  }
  checkUpdateAgainstDense<1>(rng);
  checkUpdateAgainstDense<2>(rng);
  checkUpdateAgainstDense<3>(rng);
}

// The Joseph form equals the textbook (I − KH)P for the optimal gain, and the
// state moves by K ν.
TEST(Eskf, JosephUpdateEqualsTheStandardForm) {
  std::mt19937_64 rng(3);
  const StateMat P0 = randomSpd(rng);
  Eskf f(P0);
  Mat<2, st::kDim> H = Mat<2, st::kDim>::Zero();
  H(0, 0) = 1.0;
  H(1, 1) = 1.0;
  H(0, st::kMagBias.idx) = 1.0;
  Mat<2, 2> R;
  R << 2.0, 0.3, 0.3, 1.0;
  const Vec<2> nu(0.7, -1.1);
  const UpdateReport r = f.update<2>(nu, H, R, 0.0);
  ASSERT_TRUE(r.accepted);
  const Mat<2, 2> S = H * P0 * H.transpose() + R;
  const Mat<st::kDim, 2> K = P0 * H.transpose() * S.inverse();  // reference only
  const StateMat Pstd = (StateMat::Identity() - K * H) * P0;
  EXPECT_LT((f.P() - Pstd).cwiseAbs().maxCoeff(), 1e-10 * P0.cwiseAbs().maxCoeff());
  EXPECT_LT((f.x() - K * nu).norm(), 1e-12);
  EXPECT_NEAR(r.nis, nu.dot(S.inverse() * nu), 1e-12);
  EXPECT_EQ((f.P() - f.P().transpose()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.S.topLeftCorner<2, 2>()), S);
}

TEST(Eskf, GateRejectsOutliersAndLeavesTheStateAlone) {
  Eskf f(StateMat::Identity());
  Mat<1, st::kDim> H = Mat<1, st::kDim>::Zero();
  H(0, st::kMagBias.idx) = 1.0;
  const Mat<1, 1> R = Mat<1, 1>::Constant(1.0);
  // S = 2: ν = 5 gives NIS 12.5 > 10.83 (99.9 %).
  const UpdateReport bad = f.update<1>(Vec<1>::Constant(5.0), H, R, 0.999);
  EXPECT_FALSE(bad.accepted);
  EXPECT_EQ(bad.reason, RejectReason::kGate);
  EXPECT_NEAR(bad.nis, 12.5, 1e-12);
  EXPECT_NEAR(bad.gate, 10.827566, 1e-5);
  EXPECT_EQ(f.x(), StateVec::Zero());
  EXPECT_EQ(f.P(), StateMat::Identity());
  const UpdateReport ok = f.update<1>(Vec<1>::Constant(4.0), H, R, 0.999);  // NIS 8
  EXPECT_TRUE(ok.accepted);
  EXPECT_NEAR(f.x()[st::kMagBias.idx], 2.0, 1e-12);
  EXPECT_NEAR(f.P()(st::kMagBias.idx, st::kMagBias.idx), 0.5, 1e-12);
  // A non-positive S is refused, not divided by.
  Eskf g(StateMat::Zero());
  const UpdateReport np = g.update<1>(Vec<1>::Constant(1.0), H, Mat<1, 1>::Constant(-1.0), 0.0);
  EXPECT_FALSE(np.accepted);
  EXPECT_EQ(np.reason, RejectReason::kNotPositive);
}

// A linear-Gaussian system (random walk in all 18 states, noisy 3-D and 1-D
// measurements of parts of it): over 200 seeded runs the mean NEES lies inside
// its 95 % χ² bounds and the mean NIS equals the measurement dimension.
TEST(Eskf, ConsistentOnALinearGaussianSystem) {
  const int runs = 200, steps = 50;
  std::mt19937_64 rng(2);  // 2000 runs give a mean NEES of 17.04: no bias
  std::normal_distribution<double> n01(0.0, 1.0);
  StateMat Phi = StateMat::Identity();
  for (int i = 0; i < 3; ++i) Phi(i, 3 + i) = 1.0;  // position integrates velocity
  const StateMat Qd = 0.01 * StateMat::Identity();
  const StateMat P0 = StateMat::Identity();
  Mat<3, st::kDim> H3 = Mat<3, st::kDim>::Zero();
  H3.block<3, 3>(0, 0).setIdentity();
  Mat<1, st::kDim> H1 = Mat<1, st::kDim>::Zero();
  H1(0, 0) = 0.5;
  H1(0, st::kMagBias.idx) = 1.0;
  const Mat3 R3 = 0.5 * Mat3::Identity();
  const Mat<1, 1> R1 = Mat<1, 1>::Constant(0.2);
  const StateMat Lq = Qd.llt().matrixL();
  double nees = 0.0, nis3 = 0.0, nis1 = 0.0;
  for (int run = 0; run < runs; ++run) {
    StateVec truth;
    for (int i = 0; i < st::kDim; ++i) truth[i] = n01(rng);  // x0 ~ N(0, P0), estimate 0
    Eskf f(P0);
    for (int k = 0; k < steps; ++k) {
      StateVec w;
      for (int i = 0; i < st::kDim; ++i) w[i] = n01(rng);
      truth = Phi * truth + Lq * w;
      f.predict(Phi, Qd);
      const Vec3 z3 = H3 * truth + std::sqrt(0.5) * Vec3(n01(rng), n01(rng), n01(rng));
      nis3 += f.update<3>(z3 - H3 * f.x(), H3, R3, 0.0).nis;
      const Vec<1> z1 = H1 * truth + Vec<1>::Constant(std::sqrt(0.2) * n01(rng));
      nis1 += f.update<1>(z1 - H1 * f.x(), H1, R1, 0.0).nis;
    }
    const StateVec e = truth - f.x();
    nees += e.dot(f.P().llt().solve(e));
  }
  nees /= runs;
  nis3 /= runs * steps;
  nis1 /= runs * steps;
  // 95 % bounds of the mean of `runs` χ²(n) values: n ± 1.96 √(2n/runs).
  const double n = st::kDim, half = 1.96 * std::sqrt(2.0 * n / runs);
  std::printf("NEES %.3f (95 %% bounds %.3f .. %.3f), NIS 3-D %.3f, 1-D %.3f\n", nees, n - half, n + half, nis3, nis1);
  EXPECT_GT(nees, n - half);
  EXPECT_LT(nees, n + half);
  EXPECT_NEAR(nis3, 3.0, 3 * 1.96 * std::sqrt(6.0 / (runs * steps)));
  EXPECT_NEAR(nis1, 1.0, 3 * 1.96 * std::sqrt(2.0 / (runs * steps)));
}

}  // namespace magvis::filter
