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
}  // namespace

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

// A linear-Gaussian system (random walk in 17 states, noisy 3-D and 1-D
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
  // 95 % bounds of the mean of `runs` χ²(17) values: 17 ± 1.96 √(2·17/runs).
  const double half = 1.96 * std::sqrt(2.0 * 17.0 / runs);
  std::printf("NEES %.3f (95 %% bounds %.3f .. %.3f), NIS 3-D %.3f, 1-D %.3f\n", nees, 17 - half, 17 + half, nis3,
              nis1);
  EXPECT_GT(nees, 17.0 - half);
  EXPECT_LT(nees, 17.0 + half);
  EXPECT_NEAR(nis3, 3.0, 3 * 1.96 * std::sqrt(6.0 / (runs * steps)));
  EXPECT_NEAR(nis1, 1.0, 3 * 1.96 * std::sqrt(2.0 / (runs * steps)));
}

}  // namespace magvis::filter
