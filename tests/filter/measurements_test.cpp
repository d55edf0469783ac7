// Measurement models (filter/measurements.hpp): every Jacobian H against a
// central-difference derivative of its measurement function (GTSAM style), and
// the sign of the innovation ν = z − h.
//
// The error state is applied as ins/error_state.hpp defines it, truth =
// estimate + error: δp_N = (R_N + h) δL, δp_E = (R_E + h) cos L δλ,
// δp_D = −δh, b = b̂ + δb. The models take only the position and the two
// sensor biases; the velocity, tilt and IMU-bias errors do not enter them, so
// their columns of H must be zero (and the central difference of those states
// is zero by construction).
#include "magvis/filter/measurements.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "magvis/mag/synthetic_map.hpp"
#include "support/map_fixtures.hpp"

namespace magvis::filter {
namespace {

/// The inputs of the measurement functions that the error state perturbs.
struct Nominal {
  geo::Lla p;
  double mag_bias_nT = 0.0;
  double baro_bias_m = 0.0;
};

/// x̂ ⊕ δx (ins/error_state.hpp): the truth for estimate x̂ and error δx.
Nominal perturbed(const Nominal& x, const StateVec& dx) {
  Nominal y = x;
  y.p.lat_rad += dx[st::kPos.idx + 0] / geo::metresPerRadianLat(x.p.lat_rad, x.p.h_m);
  y.p.lon_rad += dx[st::kPos.idx + 1] / geo::metresPerRadianLon(x.p.lat_rad, x.p.h_m);
  y.p.h_m -= dx[st::kPos.idx + 2];
  y.mag_bias_nT += dx[st::kMagBias.idx] + dx[st::kMapError.idx];  // both add to the prediction
  y.baro_bias_m += dx[st::kBaroBias.idx];
  return y;
}

/// Central-difference step per error state: 5 cm of position (inside one
/// 100 m map cell and between two stack levels; the bicubic interpolant's
/// truncation term F'''·h²/6 is then below 1e-9 nT/m, and the stack is linear
/// between its levels), 1 nT / 1 m of the sensor biases and the map error,
/// small steps for the states the models do not read.
double step(int k) {
  if (k < st::kPos.idx + 3) return 0.05;
  if (k == st::kMagBias.idx || k == st::kBaroBias.idx || k == st::kMapError.idx) return 1.0;
  return 1e-3;
}

/// ∂h/∂δx at δx = 0 by central differences, h(x) the predicted measurement.
template <int M>
Mat<M, st::kDim> numericalH(const std::function<Vec<M>(const Nominal&)>& h, const Nominal& x) {
  Mat<M, st::kDim> H;
  for (int k = 0; k < st::kDim; ++k) {
    StateVec d = StateVec::Zero();
    d[k] = step(k);
    const Vec<M> plus = h(perturbed(x, d));
    const Vec<M> minus = h(perturbed(x, -d));
    H.col(k) = (plus - minus) / (2.0 * step(k));
  }
  return H;
}

/// |H − H_num| ≤ rel·|H| + abs + extra, entry by entry (extra: a known model
/// term, zero unless given); returns the largest relative difference
/// |H − H_num| / |H| over the nonzero entries of H.
template <int M>
double expectJacobianNear(const Mat<M, st::kDim>& H, const Mat<M, st::kDim>& Hn, double rel, double abs,
                          const Mat<M, st::kDim>& extra = Mat<M, st::kDim>::Zero()) {
  double worst = 0.0;
  for (int i = 0; i < M; ++i)
    for (int k = 0; k < st::kDim; ++k) {
      EXPECT_NEAR(Hn(i, k), H(i, k), rel * std::abs(H(i, k)) + abs + extra(i, k)) << "row " << i << ", state " << k;
      if (H(i, k) != 0.0) worst = std::max(worst, std::abs(Hn(i, k) - H(i, k)) / std::abs(H(i, k)));
    }
  return worst;
}

/// A 6 × 6 km synthetic map at 300 m, continued to 500 m, linear in altitude.
const mag::MapStack& stack() {
  static const mag::MapStack s = [] {
    mag::SyntheticMapOptions o;
    o.extent_north_m = o.extent_east_m = 6000.0;
    o.rms_nT = 150.0;
    o.seed = 5;
    auto base = mag::synthesizeMap(o);
    EXPECT_TRUE(base) << base.error().message;
    // Linear between the levels (no vertical derivatives): the interpolant
    // whose exact derivatives the Jacobian test below reasons with.
    auto levels = mag::MapStack::build(*base, {300.0, 500.0}, {}, /*vertical_derivatives=*/false);
    EXPECT_TRUE(levels) << levels.error().message;
    return *levels;
  }();
  return s;
}

/// A point inside a cell (fractions 0.37, 0.61 of it) and between the levels.
Nominal nominalOnMap() {
  const mag::MapGrid& g = stack().levels().front().grid();
  Nominal x;
  x.p = geo::Lla{g.lat0_rad + 23.37 * g.dlat_rad, g.lon0_rad + 31.61 * g.dlon_rad, 380.0};
  x.mag_bias_nT = 4.0;
  x.baro_bias_m = -2.5;
  return x;
}

constexpr double kSigmaNt = 0.4;

// h = map(p) + b_mag: the innovation with z = 0 is −h.
Vec<1> predictedMag(const Nominal& x) {
  const auto m = scalarMagMeasurement(0.0, x.p, x.mag_bias_nT, stack(), kSigmaNt);
  EXPECT_TRUE(m.valid);
  return -m.innovation;
}

TEST(ScalarMagMeasurement, JacobianEqualsCentralDifference) {
  const Nominal x = nominalOnMap();
  const auto m = scalarMagMeasurement(0.0, x.p, x.mag_bias_nT, stack(), kSigmaNt);
  ASSERT_TRUE(m.valid);
  // The map has a gradient worth testing in every direction.
  ASSERT_GT(std::abs(m.H(0, st::kPos.idx + 0)), 1e-3);
  ASSERT_GT(std::abs(m.H(0, st::kPos.idx + 1)), 1e-3);
  ASSERT_GT(std::abs(m.H(0, st::kPos.idx + 2)), 1e-4);
  const Mat<1, st::kDim> Hn = numericalH<1>(predictedMag, x);
  // 1e-6 relative, 1e-9 nT per unit absolute: with the small step the
  // interpolant is linear to 1e-9 nT/m inside the cell and exactly linear
  // between the levels, so what remains is
  // round-off and the interpolated metres-per-radian of a map (≈ 1e-10
  // relative at 100 m cells) — plus, in the north and east columns, one known
  // model term: the stack mixes the two levels' gradients per metre, each
  // converted at its own level's altitude (mag/map_stack.cpp), while h moves
  // by a metre at the query altitude. To first order in Δz/R that departs from
  // ∂h/∂δp by ε = w(1 − w) Δz (g_a − g_b) / (R + h), w the weight of the upper
  // level, g_a, g_b the levels' gradients per metre; allowed: 1.5 |ε|.
  const mag::MapSample a = stack().levels().front().at(x.p.lat_rad, x.p.lon_rad, mag::Interpolation::kBicubic);
  const mag::MapSample b = stack().levels().back().at(x.p.lat_rad, x.p.lon_rad, mag::Interpolation::kBicubic);
  const double dz = 200.0, w = (x.p.h_m - 300.0) / dz;
  Mat<1, st::kDim> extra = Mat<1, st::kDim>::Zero();
  const double eps_n = w * (1.0 - w) * dz * (a.dN_nT_per_m - b.dN_nT_per_m) /
                       (geo::meridianRadius(x.p.lat_rad) + x.p.h_m);
  const double eps_e = w * (1.0 - w) * dz * (a.dE_nT_per_m - b.dE_nT_per_m) /
                       (geo::primeVerticalRadius(x.p.lat_rad) + x.p.h_m);
  extra(0, st::kPos.idx + 0) = 1.5 * std::abs(eps_n);
  extra(0, st::kPos.idx + 1) = 1.5 * std::abs(eps_e);
  const double worst = expectJacobianNear<1>(m.H, Hn, 1e-6, 1e-9, extra);
  std::printf("scalar mag: H_N %.6f H_E %.6f H_D %.6f nT/m; H - H_num: N %.3g (eps %.3g), E %.3g (eps %.3g), "
              "D %.3g; largest relative %.3g\n",
              m.H(0, 0), m.H(0, 1), m.H(0, 2), m.H(0, 0) - Hn(0, 0), eps_n, m.H(0, 1) - Hn(0, 1), eps_e,
              m.H(0, 2) - Hn(0, 2), worst);
  // And the residual is that term: H − H_num = ε to 1 % (+1e-10 nT/m).
  EXPECT_NEAR(m.H(0, st::kPos.idx + 0) - Hn(0, st::kPos.idx + 0), eps_n, 0.01 * std::abs(eps_n) + 1e-10);
  EXPECT_NEAR(m.H(0, st::kPos.idx + 1) - Hn(0, st::kPos.idx + 1), eps_e, 0.01 * std::abs(eps_e) + 1e-10);
  // Without that term the model is exact to round-off: the vertical column.
  EXPECT_NEAR(Hn(0, st::kPos.idx + 2), m.H(0, st::kPos.idx + 2), 1e-9 * std::abs(m.H(0, st::kPos.idx + 2)));
  EXPECT_EQ(m.H(0, st::kMagBias.idx), 1.0);
  // R: the sensor's and the field finer than the map's cells at that height.
  const double u = stack().errorAt(x.p.lat_rad, x.p.lon_rad, x.p.h_m).unresolved_nT;
  EXPECT_GT(u, 0.0);
  EXPECT_NEAR(m.R(0, 0), kSigmaNt * kSigmaNt + u * u, 1e-15);
}

// GIVEN a 1 km plane wave of 50 nT at 300 m, the lowest level of its stack
//       (continued exactly: F(z) = F(300) e^{−k (z − 300)})
// WHEN it is read 20 m below that level
// THEN the value is continued down to first order (5.6 nT closer to the field
//      there than the level's own), what remains is the second-order term
//      (within 15 %), and R holds that term (within 5 %).
TEST(ScalarMagMeasurement, BelowTheLowestLevelTheFieldIsContinuedDown) {
  const double k = 2.0 * M_PI / 1000.0, A = 50.0;
  const mag::MapStack s = test::functionStack([&](double n, double) { return A * std::cos(k * n); });
  geo::Lla p = test::centrePlus(s, 0.0, 0.0);
  const double level = s.at(p.lat_rad, p.lon_rad, 300.0, mag::Interpolation::kBicubic).map.value_nT;
  ASSERT_NEAR(level, A, 0.05);
  p.h_m = 280.0;
  const auto m = scalarMagMeasurement(0.0, p, 0.0, s, kSigmaNt);
  ASSERT_TRUE(m.valid);
  const double read = -m.innovation[0], exact = A * std::exp(20.0 * k);
  const double second = 0.5 * k * k * A * 20.0 * 20.0;  // ½ ∂²F/∂z² Δz²
  std::printf("below the lowest level: level %.3f, read %.3f, field %.3f nT, second-order term %.3f nT, R term %.3f\n",
              level, read, exact, second, std::sqrt(m.R(0, 0) - kSigmaNt * kSigmaNt));
  EXPECT_NEAR(read, A * (1.0 + 20.0 * k), 0.05);
  // (with the third-order term, 0.02 nT, and the stack's derivative, 0.4 % off)
  EXPECT_NEAR(exact - read, second, 0.15 * second);
  const double u = s.errorAt(p.lat_rad, p.lon_rad, 300.0).unresolved_nT;
  EXPECT_NEAR(std::sqrt(m.R(0, 0) - kSigmaNt * kSigmaNt - u * u), second, 0.05 * second);
  EXPECT_NEAR(m.H(0, st::kPos.idx + 2), A * k, 0.01 * A * k);  // −∂F/∂up: the field grows downwards
  // At the level R has no such term.
  p.h_m = 300.0;
  const auto at = scalarMagMeasurement(0.0, p, 0.0, s, kSigmaNt);
  EXPECT_NEAR(at.R(0, 0), kSigmaNt * kSigmaNt + u * u, 1e-12);
}

TEST(ScalarMagMeasurement, InnovationIsMeasuredMinusPredicted) {
  const Nominal x = nominalOnMap();
  const mag::StackSample s = stack().at(x.p.lat_rad, x.p.lon_rad, x.p.h_m, mag::Interpolation::kBicubic);
  ASSERT_TRUE(s.valid);
  // z 7.5 nT above the prediction map(p̂) + b̂: ν = +7.5 nT.
  const double z = s.map.value_nT + x.mag_bias_nT + 7.5;
  const auto m = scalarMagMeasurement(z, x.p, x.mag_bias_nT, stack(), kSigmaNt);
  ASSERT_TRUE(m.valid);
  EXPECT_NEAR(m.innovation[0], 7.5, 1e-9);
  // The measurement the truth x̂ ⊕ δx would give: ν ≈ H δx (exact to second
  // order in δx: the map's curvature, ~1e-4 nT/m², leaves ~1e-6 nT for these
  // decimetre errors inside one cell).
  StateVec dx = StateVec::Zero();
  dx.segment<3>(st::kPos.idx) = Vec3(0.2, -0.15, 0.08);
  dx[st::kMagBias.idx] = 0.03;
  dx[st::kMapError.idx] = -0.01;
  const Nominal truth = perturbed(x, dx);
  const auto mt = scalarMagMeasurement(0.0, truth.p, truth.mag_bias_nT, stack(), kSigmaNt);
  const auto m2 = scalarMagMeasurement(-mt.innovation[0], x.p, x.mag_bias_nT, stack(), kSigmaNt);
  const double Hdx = (m2.H * dx)[0];
  ASSERT_GT(std::abs(Hdx), 1e-2);
  EXPECT_NEAR(m2.innovation[0], Hdx, 1e-3 * std::abs(Hdx));
}

TEST(ScalarMagMeasurement, OffTheMapIsInvalidWithoutAJacobian) {
  Nominal x = nominalOnMap();
  x.p.lat_rad = stack().levels().front().latMax() + 1e-4;  // ~640 m north of the map
  const auto m = scalarMagMeasurement(50.0, x.p, 0.0, stack(), kSigmaNt);
  EXPECT_FALSE(m.valid);
  EXPECT_EQ(m.H.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(m.innovation[0], 0.0);
}

// --- statistically linearized scalar ---------------------------------------

using test::centrePlus;
using test::functionStack;

// GIVEN a map that is a plane (bilinear interpolation is exact on it)
// WHEN the measurement is linearized over a position spread of 60 × 90 m 1σ
// THEN it is the local measurement: the same H and innovation, no misfit.
TEST(ScalarMagMeasurementStatistical, OnAPlaneItIsTheLocalMeasurement) {
  const mag::MapStack s = functionStack([](double n, double e) { return 20.0 + 0.03 * n - 0.05 * e; });
  const geo::Lla p = centrePlus(s, 130.0, -240.0);
  Mat2 P;
  P << 3600.0, 1200.0, 1200.0, 8100.0;
  double misfit = -1.0;
  const auto a = scalarMagMeasurement(31.0, p, 2.0, s, 0.1);
  const auto b = scalarMagMeasurementStatistical(31.0, p, 2.0, s, 0.1, P, nullptr, &misfit);
  ASSERT_TRUE(a.valid);
  ASSERT_TRUE(b.valid);
  // The slopes of the formula (to the map's metres per radian at its centre
  // against its corner: 1e-3 relative), and the local H's to round-off.
  EXPECT_NEAR(b.H(0, 0), 0.03, 3e-5);
  EXPECT_NEAR(b.H(0, 1), -0.05, 5e-5);
  EXPECT_NEAR(b.H(0, 0), a.H(0, 0), 1e-6);
  EXPECT_NEAR(b.H(0, 1), a.H(0, 1), 1e-6);
  EXPECT_EQ(b.H(0, 2), a.H(0, 2));
  // The formula is a plane in grid nodes; in metres the map's longitude
  // spacing shrinks northwards by tan L · Δlat (6e-4 over the map), which
  // bends it by 1e-5 nT over the spread.
  EXPECT_NEAR(b.innovation[0], a.innovation[0], 1e-4);
  EXPECT_NEAR(misfit, 0.0, 1e-8);
  EXPECT_NEAR(b.R(0, 0), a.R(0, 0) + misfit, 1e-15);  // a.R: the sensor and the unresolved field
}

// GIVEN a map curved along north, f = k N² (k = 1e-3 nT/m²), and a position
// estimate N̂ = 150 m with 1σ 200 m north (10 m east)
// WHEN the measurement is linearized statistically
// THEN it is what the Gaussian gives: prediction E f = k (N̂² + σ²), slope
// E f' = 2 k N̂, misfit Var f − slope² σ² = 2 k² σ⁴ — where the EKF's tangent
// plane predicts k N̂² and no misfit. Tolerances 0.5 %: the bilinear
// interpolation of a parabola on 25 m cells is k h²/4 = 0.16 nT high between
// nodes, against the 40 nT of k σ².
TEST(ScalarMagMeasurementStatistical, OnAParabolaItIsTheGaussianExpectation) {
  constexpr double k = 1e-3, n0 = 150.0, sn = 200.0;
  const mag::MapStack s = functionStack([](double n, double) { return k * n * n; });
  const geo::Lla p = centrePlus(s, n0, 0.0);
  Mat2 P;
  P << sn * sn, 0.0, 0.0, 100.0;
  double misfit = 0.0;
  const auto local = scalarMagMeasurement(0.0, p, 0.0, s, 0.1);
  const auto m = scalarMagMeasurementStatistical(0.0, p, 0.0, s, 0.1, P, nullptr, &misfit);
  ASSERT_TRUE(m.valid);
  const double mean = k * (n0 * n0 + sn * sn), slope = 2.0 * k * n0, var = 2.0 * k * k * sn * sn * sn * sn;
  std::printf("parabola: prediction %.3f nT (Gaussian %.3f, tangent %.3f), slope %.5f nT/m (%.5f), misfit %.1f nT^2 "
              "(%.1f)\n",
              -m.innovation[0], mean, -local.innovation[0], m.H(0, 0), slope, misfit, var);
  EXPECT_NEAR(-m.innovation[0], mean, 0.005 * mean);
  EXPECT_NEAR(m.H(0, 0), slope, 0.005 * slope);
  EXPECT_NEAR(m.H(0, 1), 0.0, 1e-9);
  EXPECT_NEAR(misfit, var, 0.005 * var);
  EXPECT_NEAR(m.R(0, 0), 0.01 + misfit, 1e-9 * var);
  // The tangent plane: the prediction without k σ².
  EXPECT_NEAR(-local.innovation[0], k * n0 * n0, 0.2);
}

// A spread that reaches off the map makes the measurement invalid; a
// covariance that is not positive definite falls back to the local one.
TEST(ScalarMagMeasurementStatistical, OffTheMapOrWithoutASpread) {
  const mag::MapStack s = functionStack([](double n, double e) { return 0.01 * n + 0.02 * e; });
  Mat2 P = Mat2::Identity() * 400.0 * 400.0;
  EXPECT_TRUE(scalarMagMeasurementStatistical(0.0, centrePlus(s, 0.0, 0.0), 0.0, s, 0.1, P).valid);
  // 4.5 km north of the centre: the 2.86 σ point (1.1 km) leaves the 5 km half-map.
  EXPECT_FALSE(scalarMagMeasurementStatistical(0.0, centrePlus(s, 4500.0, 0.0), 0.0, s, 0.1, P).valid);
  EXPECT_TRUE(scalarMagMeasurement(0.0, centrePlus(s, 4500.0, 0.0), 0.0, s, 0.1).valid);
  P << 1.0, 2.0, 2.0, 1.0;  // indefinite
  double misfit = -1.0;
  const auto m = scalarMagMeasurementStatistical(5.0, centrePlus(s, 10.0, 0.0), 0.0, s, 0.1, P, nullptr, &misfit);
  const auto l = scalarMagMeasurement(5.0, centrePlus(s, 10.0, 0.0), 0.0, s, 0.1);
  ASSERT_TRUE(m.valid);
  EXPECT_EQ(m.H, l.H);
  EXPECT_EQ(m.innovation, l.innovation);
  EXPECT_EQ(misfit, 0.0);
}

// --- position fixes --------------------------------------------------------

// The fix 1 m off p̂ in each axis. H = [I 0 …] is the linearization at
// fix = p̂; the true derivative of the N, E, D offset differs from it by the
// rotation of the NED frame over the offset, |d| / R ≈ 2.7e-7: the absolute
// tolerance 1e-6 covers that, and a wrong sign or a missing axis is off by ≥ 1.
constexpr double kFixTol = 1e-6;

Nominal nominalForFix() {
  Nominal x;
  x.p = geo::Lla{0.68, -1.66, 620.0};
  return x;
}

TEST(PositionFixMeasurement, JacobianEqualsCentralDifference3d) {
  const Nominal x = nominalForFix();
  const geo::Lla fix = geo::nedToLla(Vec3(1.0, -1.0, 1.0), x.p);
  Mat3 cov;
  cov << 4.0, 0.5, 0.1, 0.5, 3.0, -0.2, 0.1, -0.2, 9.0;
  const auto m = positionFixMeasurement(fix, cov, x.p);
  ASSERT_TRUE(m.valid);
  const auto h = [&](const Nominal& y) -> Vec3 { return -positionFixMeasurement(fix, cov, y.p).innovation; };
  const Mat<3, st::kDim> Hn = numericalH<3>(h, x);
  const double worst = expectJacobianNear<3>(m.H, Hn, kFixTol, kFixTol);
  std::printf("3-D fix: largest relative |H - H_num| %.3g (diagonal), largest absolute %.3g\n", worst,
              (m.H - Hn).cwiseAbs().maxCoeff());
  EXPECT_EQ(m.R, cov);
}

TEST(PositionFixMeasurement, JacobianEqualsCentralDifference2d) {
  const Nominal x = nominalForFix();
  const geo::Lla fix = geo::nedToLla(Vec3(-1.0, 1.0, 0.0), x.p);
  Mat2 cov;
  cov << 4.0, -0.3, -0.3, 2.0;
  const auto m = positionFixMeasurement2(fix, cov, x.p);
  ASSERT_TRUE(m.valid);
  const auto h = [&](const Nominal& y) -> Vec2 { return -positionFixMeasurement2(fix, cov, y.p).innovation; };
  const Mat<2, st::kDim> Hn = numericalH<2>(h, x);
  const double worst = expectJacobianNear<2>(m.H, Hn, kFixTol, kFixTol);
  std::printf("2-D fix: largest relative |H - H_num| %.3g (diagonal), largest absolute %.3g\n", worst,
              (m.H - Hn).cwiseAbs().maxCoeff());
  // The height does not enter a horizontal fix.
  EXPECT_EQ(m.H.col(st::kPos.idx + 2).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(m.R, cov);
}

TEST(PositionFixMeasurement, InnovationIsTheFixOffsetFromTheEstimate) {
  const Nominal x = nominalForFix();
  // A fix 10 m north, 4 m west and 2 m below p̂: ν = z − ĥ = (+10, −4, +2) m.
  const geo::Lla fix = geo::nedToLla(Vec3(10.0, -4.0, 2.0), x.p);
  const auto m3 = positionFixMeasurement(fix, Mat3::Identity(), x.p);
  EXPECT_NEAR(m3.innovation.x(), 10.0, 1e-6);
  EXPECT_NEAR(m3.innovation.y(), -4.0, 1e-6);
  EXPECT_NEAR(m3.innovation.z(), 2.0, 1e-6);
  const auto m2 = positionFixMeasurement2(fix, Mat2::Identity(), x.p);
  EXPECT_NEAR(m2.innovation.x(), 10.0, 1e-6);
  EXPECT_NEAR(m2.innovation.y(), -4.0, 1e-6);
}

// --- barometer -------------------------------------------------------------

TEST(BaroMeasurement, JacobianEqualsCentralDifference) {
  Nominal x = nominalForFix();
  x.baro_bias_m = 3.5;
  const auto m = baroMeasurement(0.0, x.p, x.baro_bias_m, 1.2);
  ASSERT_TRUE(m.valid);
  const auto h = [](const Nominal& y) -> Vec<1> { return -baroMeasurement(0.0, y.p, y.baro_bias_m, 1.2).innovation; };
  // h = height + b_baro is linear in the error state: only round-off of h ≈ 620 m remains.
  const Mat<1, st::kDim> Hn = numericalH<1>(h, x);
  const double worst = expectJacobianNear<1>(m.H, Hn, 1e-9, 1e-9);
  std::printf("baro: largest relative |H - H_num| %.3g, largest absolute %.3g\n", worst,
              (m.H - Hn).cwiseAbs().maxCoeff());
  EXPECT_EQ(m.H(0, st::kPos.idx + 2), -1.0);
  EXPECT_EQ(m.H(0, st::kBaroBias.idx), 1.0);
  EXPECT_NEAR(m.R(0, 0), 1.44, 1e-15);
}

TEST(BaroMeasurement, InnovationIsMeasuredMinusPredicted) {
  const Nominal x = nominalForFix();
  // An altimeter reading 3 m above ĥ + b̂: ν = +3 m; with b̂ = 1 m, 2 m.
  EXPECT_NEAR(baroMeasurement(x.p.h_m + 3.0, x.p, 0.0, 1.0).innovation[0], 3.0, 1e-12);
  EXPECT_NEAR(baroMeasurement(x.p.h_m + 3.0, x.p, 1.0, 1.0).innovation[0], 2.0, 1e-12);
  // The truth 0.7 m lower (δp_D = +0.7) with a bias 0.2 m larger reads
  // ν = H δx = −0.7 + 0.2 = −0.5 m from the estimate.
  StateVec dx = StateVec::Zero();
  dx[st::kPos.idx + 2] = 0.7;
  dx[st::kBaroBias.idx] = 0.2;
  const Nominal t = perturbed(x, dx);
  const auto m = baroMeasurement(t.p.h_m + t.baro_bias_m, x.p, x.baro_bias_m, 1.0);
  EXPECT_NEAR(m.innovation[0], (m.H * dx)[0], 1e-12);
  EXPECT_NEAR(m.innovation[0], -0.5, 1e-12);
}

}  // namespace
}  // namespace magvis::filter
