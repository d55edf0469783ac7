// The Cramér-Rao bound (engine/crlb.hpp) on a stationary truth: the posterior
// of the position block is the information sum of prior and fix, a fix never
// increases P, more measurements give a smaller P (Riccati monotonicity), the
// horizontal value is √(P_NN + P_EE), and a horizontal fix (has_height false)
// leaves the down channel alone.
#include "magvis/engine/crlb.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/synthetic_map.hpp"

namespace magvis::engine {
namespace {

namespace st = filter::st;

constexpr double kDt = 0.1;  // truth (IMU) interval [s]

/// A 4 × 4 km synthetic map at 300 m continued to 500 m (for magnetometer updates).
std::shared_ptr<const mag::MapStack> maps() {
  static const std::shared_ptr<const mag::MapStack> s = [] {
    mag::SyntheticMapOptions o;
    o.extent_north_m = o.extent_east_m = 4000.0;
    auto base = mag::synthesizeMap(o);
    EXPECT_TRUE(base);
    auto levels = mag::MapStack::build(*base, {300.0, 500.0});
    EXPECT_TRUE(levels);
    return std::make_shared<const mag::MapStack>(*levels);
  }();
  return s;
}

/// Stationary, level, in the middle of the map at 400 m: the specific force
/// balances gravity.
TruthSample stationary() {
  const mag::MapGrid& g = maps()->levels().front().grid();
  TruthSample t;
  t.lat_rad = g.lat0_rad + 0.5 * (g.ny - 1) * g.dlat_rad;
  t.lon_rad = g.lon0_rad + 0.5 * (g.nx - 1) * g.dlon_rad;
  t.h_m = 400.0;
  t.f_ib_b = -geo::gravityNed(t.lat_rad, t.h_m);
  return t;
}

NavigatorOptions everyImu() {
  NavigatorOptions o;
  o.propagation = CovariancePropagation::kEveryImu;  // P() is current after every truth()
  return o;
}

Mat3 posBlock(const filter::StateMat& P) { return P.block<3, 3>(st::kPos.idx, st::kPos.idx); }

double relDiff(const MatX& a, const MatX& b) { return (a - b).norm() / b.norm(); }

// GIVEN the initial covariance (diagonal, 3 m per position axis)
// WHEN one 3-D fix of covariance diag(4, 1, 16) m² is fused
// THEN each position variance is 9 r / (9 + r) and no other state changes.
TEST(Crlb, FirstFixIsThePriorPlusTheFixInformation) {
  Crlb c(NavigatorOptions{}, maps());
  const filter::StateMat P0 = c.P();
  ASSERT_DOUBLE_EQ(P0(0, 0), 9.0);
  c.positionFix(Vec3(4.0, 1.0, 16.0).asDiagonal().toDenseMatrix());
  EXPECT_NEAR(c.P()(0, 0), 9.0 * 4.0 / 13.0, 1e-12);
  EXPECT_NEAR(c.P()(1, 1), 9.0 * 1.0 / 10.0, 1e-12);
  EXPECT_NEAR(c.P()(2, 2), 9.0 * 16.0 / 25.0, 1e-12);
  EXPECT_NEAR((c.P().bottomRightCorner<14, 14>() - P0.bottomRightCorner<14, 14>()).cwiseAbs().maxCoeff(), 0.0, 1e-15);
}

// GIVEN 1200 s of stationary truth with a 3-D fix of a full covariance R every second
// THEN after every fix (P⁺_pp)⁻¹ = (P⁻_pp)⁻¹ + R⁻¹ (the Kalman posterior of
//      the position block, H = [I 0]) to 1e-9 relative, the trace never
//      increases at a fix, every position variance is below the fix's, and
//      the bound settles below σ (1 % over the last 300 s: the slow bias
//      states are still converging then, by 0.3 %).
TEST(Crlb, FixesAddInformationAndSettleBelowTheFixSigma) {
  Crlb c(everyImu(), maps());
  Mat3 R;
  R << 4.0, 0.8, -0.4, 0.8, 3.0, 0.3, -0.4, 0.3, 6.0;
  const TruthSample t = stationary();
  double worst_info = 0.0, h_900 = 0.0;
  for (int k = 1; k <= 12000; ++k) {
    c.truth(t, kDt);
    if (k % 10 != 0) continue;
    const filter::StateMat Pm = c.P();
    c.positionFix(R);
    const filter::StateMat& Pp = c.P();
    const Mat3 info_expected = posBlock(Pm).inverse() + R.inverse();
    worst_info = std::max(worst_info, relDiff(posBlock(Pp).inverse(), info_expected));
    ASSERT_LE(Pp.trace(), Pm.trace()) << "fix " << k / 10;
    for (int i = 0; i < 3; ++i) ASSERT_LT(Pp(i, i), R(i, i)) << "fix " << k / 10 << ", axis " << i;
    if (k == 9000) h_900 = c.horizontal();
  }
  std::printf("information identity: worst relative error %.3g; horizontal bound %.4f m at 900 s, %.4f m at 1200 s "
              "(N %.4f, E %.4f, D %.4f m)\n",
              worst_info, h_900, c.horizontal(), std::sqrt(c.P()(0, 0)), std::sqrt(c.P()(1, 1)),
              std::sqrt(c.P()(2, 2)));
  EXPECT_LE(worst_info, 1e-9);
  // σ of the fix per horizontal axis is 2 and √3 m: √(P_NN + P_EE) < √7.
  EXPECT_LT(c.horizontal(), std::sqrt(R(0, 0) + R(1, 1)));
  EXPECT_LE(c.horizontal(), h_900);
  EXPECT_NEAR(c.horizontal(), h_900, 0.01 * h_900);
}

TEST(Crlb, HorizontalIsTheRootOfTheNorthAndEastVariances) {
  Crlb c(everyImu(), maps());
  Mat3 R = Vec3(2.0, 5.0, 3.0).asDiagonal();
  for (int k = 0; k < 50; ++k) c.truth(stationary(), kDt);
  c.positionFix(R);
  EXPECT_DOUBLE_EQ(c.horizontal(), std::sqrt(c.P()(0, 0) + c.P()(1, 1)));
  EXPECT_NE(c.P()(0, 0), c.P()(1, 1));  // the two axes differ: a swapped index would show
}

// GIVEN two bounds over the same truth, B fed everything A is plus extra
//      magnetometer, barometer and horizontal fixes
// THEN P_A − P_B stays positive semi-definite (its least eigenvalue ≥ −1e-9
//      of the trace), so tr P_B ≤ tr P_A, and no single update raises tr P.
TEST(Crlb, MoreMeasurementsNeverIncreaseTheBound) {
  Crlb a(everyImu(), maps()), b(everyImu(), maps());
  const TruthSample t = stationary();
  PositionFix horizontal;
  horizontal.has_height = false;
  horizontal.cov_ned_m2 = Vec3(9.0, 9.0, 25.0).asDiagonal();
  double least = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= 1200; ++k) {
    a.truth(t, kDt);
    b.truth(t, kDt);
    if (k % 50 == 0) {
      a.positionFix(Mat3(Vec3(4.0, 4.0, 9.0).asDiagonal()));
      b.positionFix(Mat3(Vec3(4.0, 4.0, 9.0).asDiagonal()));
    }
    const double before = b.P().trace();
    if (k % 10 == 0) b.magnetometer();
    if (k % 7 == 0) b.baro();
    if (k % 33 == 0) b.positionFix(horizontal);
    ASSERT_LE(b.P().trace(), before + 1e-12 * before) << "step " << k;
    if (k % 25 == 0) {
      const filter::StateMat D = a.P() - b.P();
      const Eigen::SelfAdjointEigenSolver<filter::StateMat> es(0.5 * (D + D.transpose()));
      least = std::min(least, es.eigenvalues().minCoeff() / a.P().trace());
    }
  }
  std::printf("least eigenvalue of P_A - P_B / tr P_A: %.3g; horizontal A %.3f m, B %.3f m; mag bias sigma A %.3f, "
              "B %.3f nT\n",
              least, a.horizontal(), b.horizontal(), std::sqrt(a.P()(st::kMagBias.idx, st::kMagBias.idx)),
              std::sqrt(b.P()(st::kMagBias.idx, st::kMagBias.idx)));
  EXPECT_GE(least, -1e-9);
  EXPECT_LT(b.P().trace(), a.P().trace());
  // The extra magnetometer updates made the magnetic bias observable in B only.
  EXPECT_LT(b.P()(st::kMagBias.idx, st::kMagBias.idx), 0.5 * a.P()(st::kMagBias.idx, st::kMagBias.idx));
}

// --- horizontal fixes (PositionFix overload) --------------------------------

TEST(Crlb, AFixWithHeightEqualsTheMat3Overload) {
  Crlb a(everyImu(), maps()), b(everyImu(), maps());
  for (int k = 0; k < 100; ++k) {
    a.truth(stationary(), kDt);
    b.truth(stationary(), kDt);
  }
  PositionFix f;
  f.cov_ned_m2 << 4.0, 0.5, 0.2, 0.5, 3.0, -0.1, 0.2, -0.1, 8.0;
  ASSERT_TRUE(f.has_height);
  a.positionFix(f);
  b.positionFix(f.cov_ned_m2);
  EXPECT_EQ((a.P() - b.P()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT(a.P()(2, 2), 9.0);
}

// GIVEN the initial P (down uncorrelated with north and east)
// WHEN a horizontal fix is fused (its D row deliberately NaN: it must not be read)
// THEN the down variance is untouched, north and east are the information sum,
//      while a 3-D fix of the same N, E covariance reduces the down variance too.
TEST(Crlb, AHorizontalFixLeavesTheDownVarianceUntouched) {
  Crlb two(NavigatorOptions{}, maps()), three(NavigatorOptions{}, maps());
  const double pdd0 = two.P()(2, 2);
  PositionFix f;
  f.has_height = false;
  f.cov_ned_m2 << 4.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 4.0;
  PositionFix g = f;
  g.has_height = true;
  f.cov_ned_m2.row(2).setConstant(std::numeric_limits<double>::quiet_NaN());
  f.cov_ned_m2.col(2).setConstant(std::numeric_limits<double>::quiet_NaN());
  two.positionFix(f);
  three.positionFix(g);
  ASSERT_TRUE(two.P().allFinite());
  EXPECT_EQ(two.P()(2, 2), pdd0);
  EXPECT_NEAR(two.P()(0, 0), 9.0 * 4.0 / 13.0, 1e-12);
  EXPECT_NEAR(two.P()(1, 1), 9.0 * 1.0 / 10.0, 1e-12);
  EXPECT_NEAR(three.P()(2, 2), 9.0 * 4.0 / 13.0, 1e-12);
  EXPECT_NEAR(three.P()(0, 0), two.P()(0, 0), 1e-12);
}

// After propagation down is (slightly) correlated with north and east; a
// horizontal fix then changes P_DD only through that correlation:
// ΔP_DD = −P_D,NE (P_NE + R)⁻¹ P_NE,D, and the N-E block takes the information sum.
TEST(Crlb, AHorizontalFixAfterPropagationIsTheTwoDimensionalUpdate) {
  Crlb c(everyImu(), maps());
  TruthSample t = stationary();
  t.v_eb_n = Vec3(60.0, 30.0, 0.0);  // moving: the transport rate couples the channels
  for (int k = 0; k < 600; ++k) c.truth(t, kDt);
  PositionFix f;
  f.has_height = false;
  f.cov_ned_m2 << 4.0, 0.6, 0.0, 0.6, 2.0, 0.0, 0.0, 0.0, 1.0;
  const filter::StateMat Pm = c.P();
  c.positionFix(f);
  const Mat2 Rne = f.cov_ned_m2.topLeftCorner<2, 2>();
  const Mat2 Pne = Pm.topLeftCorner<2, 2>();
  const Vec2 Pdne = Pm.block<1, 2>(2, 0).transpose();
  const double dPdd_expected = -Pdne.dot((Pne + Rne).ldlt().solve(Pdne));
  const double dPdd = c.P()(2, 2) - Pm(2, 2);
  std::printf("horizontal fix: P_DD %.6f -> %.6f m^2 (correlation change %.3g, expected %.3g)\n", Pm(2, 2), c.P()(2, 2),
              dPdd, dPdd_expected);
  EXPECT_NEAR(dPdd, dPdd_expected, 1e-9 * Pm(2, 2));
  EXPECT_LE(relDiff(Mat2(c.P().topLeftCorner<2, 2>()).inverse(), Pne.inverse() + Rne.inverse()), 1e-9);
  // A 3-D fix with a D variance of 1 m² would have cut P_DD by far more.
  Crlb d(everyImu(), maps());
  for (int k = 0; k < 600; ++k) d.truth(t, kDt);
  PositionFix g = f;
  g.has_height = true;
  d.positionFix(g);
  EXPECT_LT(d.P()(2, 2), 0.5 * c.P()(2, 2));
}

// GIVEN the attitude-driven part of the magnetic bias (σ = 2 nT per half turn)
// WHEN the stationary truth turns by 90° of heading over one truth interval
// THEN the bias variance grows by σ² · (π/2)/π = 2 nT² beyond what the
//      Gauss-Markov bias alone gives; level and unturned it does not grow.
TEST(Crlb, TheBiasVarianceGrowsWithTheAngleTurned) {
  NavigatorOptions o = everyImu();
  o.mag_bias_attitude_sigma_nT = 2.0;
  EXPECT_NEAR(
      attitudeBiasVariance(o, Mat3::Identity(), Eigen::AngleAxisd(0.5 * constants::kPi, Vec3::UnitZ()).matrix()), 2.0,
      1e-12);
  EXPECT_NEAR(attitudeBiasVariance(o, Eigen::AngleAxisd(0.3, Vec3::UnitX()).matrix(), Mat3::Identity()),
              4.0 * 0.3 / constants::kPi, 1e-12);
  NavigatorOptions off = o;
  off.mag_bias_attitude_sigma_nT = 0.0;
  EXPECT_EQ(attitudeBiasVariance(off, Mat3::Identity(), Eigen::AngleAxisd(1.0, Vec3::UnitZ()).matrix()), 0.0);

  const int b = st::kMagBias.idx;
  auto after = [&](const NavigatorOptions& opt, double turn_rad) {
    Crlb c(opt, maps());
    TruthSample t = stationary();
    c.truth(t, kDt);
    t.q_n_b = Quat(Eigen::AngleAxisd(turn_rad, Vec3::UnitZ()));
    c.truth(t, kDt);
    return c.P()(b, b);
  };
  const double plain = after(off, 0.5 * constants::kPi);
  EXPECT_NEAR(after(o, 0.5 * constants::kPi) - plain, 2.0, 1e-9);
  EXPECT_NEAR(after(o, 0.0), plain, 1e-12);
}

}  // namespace
}  // namespace magvis::engine
