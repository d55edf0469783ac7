#include "magvis/sim/imu_error_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace magvis::sim {

namespace {

// The simulator as it was before scale factor and misalignment existed: one
// stream, drawn in this order (turn-on accel, turn-on gyro, FOGM accel, FOGM
// gyro, then per step accel noise, gyro noise, accel FOGM, gyro FOGM). A
// frozen reference for the bit-identity test below.
class LegacySimulator {
 public:
  LegacySimulator(const ins::ImuErrorModel& model, std::uint64_t seed) : e_(ins::toSi(model)), rng_(seed) {
    accel_turn_on_ = e_.accel_bias_turn_on * gaussian3();
    gyro_turn_on_ = e_.gyro_bias_turn_on * gaussian3();
    accel_fogm_ = e_.accel_bias_fogm_sigma * gaussian3();
    gyro_fogm_ = e_.gyro_bias_fogm_sigma * gaussian3();
  }
  ImuSample corrupt(const ImuSample& ideal) {
    const double dt = ideal.dt.seconds();
    ImuSample out = ideal;
    out.dv_b += (accel_turn_on_ + accel_fogm_) * dt + e_.vrw_m_per_s_per_rt_s * std::sqrt(dt) * gaussian3();
    out.dtheta_b += (gyro_turn_on_ + gyro_fogm_) * dt + e_.arw_rad_per_rt_s * std::sqrt(dt) * gaussian3();
    fogmStep(accel_fogm_, e_.accel_bias_fogm_sigma, e_.accel_bias_tau_s, dt);
    fogmStep(gyro_fogm_, e_.gyro_bias_fogm_sigma, e_.gyro_bias_tau_s, dt);
    return out;
  }

 private:
  Vec3 gaussian3() {
    const double x = n01_(rng_);
    const double y = n01_(rng_);
    const double z = n01_(rng_);
    return {x, y, z};
  }
  void fogmStep(Vec3& b, double sigma, double tau, double dt) {
    if (sigma <= 0.0 || tau <= 0.0) return;
    const double a = std::exp(-dt / tau);
    b = a * b + sigma * std::sqrt(1.0 - a * a) * gaussian3();
  }
  ins::ImuErrorSi e_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
  Vec3 accel_turn_on_, gyro_turn_on_, accel_fogm_, gyro_fogm_;
};

ImuSample movingSample() {
  ImuSample s;
  s.dt = milliseconds(10);
  s.dtheta_b = Vec3(0.012, -0.021, 0.0305);
  s.dv_b = Vec3(0.1, 0.2, -0.098);
  return s;
}

}  // namespace

TEST(ImuErrorSimulator, SameSeedIsBitIdentical) {
  ImuSample s;
  s.dt = milliseconds(10);
  s.dv_b = Vec3(0.0, 0.0, -0.098);
  ImuErrorSimulator a(ins::consumerMems(), 7), b(ins::consumerMems(), 7), c(ins::consumerMems(), 8);
  for (int i = 0; i < 100; ++i) {
    const ImuSample x = a.corrupt(s), y = b.corrupt(s), z = c.corrupt(s);
    ASSERT_EQ(x.dv_b, y.dv_b);
    ASSERT_EQ(x.dtheta_b, y.dtheta_b);
    ASSERT_NE(x.dv_b, z.dv_b);
  }
}

// White noise integrated over dt has variance VRW² dt; the turn-on bias is a
// constant whose spread over seeds is its σ.
TEST(ImuErrorSimulator, NoiseAndBiasStatistics) {
  ins::ImuErrorModel m = ins::perfect();
  m.accel_vrw_ft_per_s_per_rt_hr = 1.0;
  ImuSample s;
  s.dt = milliseconds(10);
  ImuErrorSimulator sim(m, 3);
  const int n = 40000;
  double sum2 = 0.0;
  for (int i = 0; i < n; ++i) sum2 += sim.corrupt(s).dv_b.squaredNorm();
  const double vrw = 0.3048 / 60.0;
  const double expected = 3.0 * vrw * vrw * 0.01;
  EXPECT_NEAR(sum2 / n / expected, 1.0, 0.03);  // 3σ of a χ²(120000) mean is ±1.2 %

  ins::ImuErrorModel b = ins::perfect();
  b.gyro_bias_turn_on_deg_per_hr = 10.0;
  double acc = 0.0;
  const int seeds = 4000;
  for (int k = 0; k < seeds; ++k) {
    ImuErrorSimulator e(b, static_cast<std::uint64_t>(k));
    acc += e.gyroBias().squaredNorm();
    const Vec3 b0 = e.gyroBias();
    e.corrupt(s);
    ASSERT_EQ(e.gyroBias(), b0);  // a turn-on bias does not move
  }
  const double sig = 10.0 * M_PI / 180.0 / 3600.0;
  EXPECT_NEAR(acc / seeds / (3.0 * sig * sig), 1.0, 0.06);
}

// FOGM: stationary variance σ² and autocorrelation e^{-Δt/τ}.
TEST(ImuErrorSimulator, FogmBiasKeepsItsVarianceAndCorrelation) {
  ins::ImuErrorModel m = ins::perfect();
  m.accel_bias_fogm_sigma_ug = 100.0;
  m.accel_bias_tau_s = 1.0;
  ImuSample s;
  s.dt = milliseconds(100);
  ImuErrorSimulator sim(m, 11);
  const int n = 100000;
  double v = 0.0, r = 0.0;
  double prev = sim.accelBias().x();
  for (int i = 0; i < n; ++i) {
    sim.corrupt(s);
    const double x = sim.accelBias().x();
    v += x * x;
    r += x * prev;
    prev = x;
  }
  const double sig = 100e-6 * 9.80665;
  EXPECT_NEAR(v / n / (sig * sig), 1.0, 0.05);
  EXPECT_NEAR(r / v, std::exp(-0.1), 0.01);
}

// GIVEN a perfect IMU apart from 1000 ppm scale factor and 1 mrad misalignment
// WHEN a known increment is corrupted
// THEN the output is exactly (I + M) ideal, with the I + M the simulator exposes.
TEST(ImuErrorSimulator, ScaleFactorAndMisalignmentApplyTheDrawnMatrix) {
  ins::ImuErrorModel m = ins::perfect();
  m.accel_scale_factor_ppm = 1000.0;
  m.gyro_scale_factor_ppm = 1000.0;
  m.accel_misalignment_mrad = 1.0;
  m.gyro_misalignment_mrad = 1.0;
  ImuErrorSimulator sim(m, 5);
  const Mat3 A = sim.accelErrorMatrix(), G = sim.gyroErrorMatrix();
  EXPECT_NE(A, Mat3::Identity());
  EXPECT_NE(G, Mat3::Identity());
  EXPECT_NE(A, G);  // accel and gyro draw their own elements
  // Every element is a small perturbation of I (6σ bounds).
  EXPECT_LT((A - Mat3::Identity()).cwiseAbs().maxCoeff(), 6e-3);
  EXPECT_LT((G - Mat3::Identity()).cwiseAbs().maxCoeff(), 6e-3);
  const ImuSample s = movingSample();
  for (int i = 0; i < 10; ++i) {
    const ImuSample out = sim.corrupt(s);
    ASSERT_EQ(out.dv_b, Vec3(A * s.dv_b));
    ASSERT_EQ(out.dtheta_b, Vec3(G * s.dtheta_b));
    ASSERT_EQ(sim.accelErrorMatrix(), A);  // drawn once, constant in-run
  }
  // The scale factor alone only touches the diagonal, the misalignment the rest.
  ins::ImuErrorModel sf = ins::perfect();
  sf.gyro_scale_factor_ppm = 1000.0;
  const Mat3 S = ImuErrorSimulator(sf, 5).gyroErrorMatrix();
  EXPECT_EQ(Mat3(S.diagonal().asDiagonal()), S);
  EXPECT_EQ(S.diagonal(), G.diagonal());  // same stream position whatever the misalignment
  EXPECT_EQ(ImuErrorSimulator(sf, 5).accelErrorMatrix(), Mat3::Identity());
}

// GIVEN 2000 simulators built with seeds 0..1999
// THEN each element of M has the configured σ within 10 % (the sample σ of
//      2000 draws has a relative spread of 1/√(2·1999) ≈ 1.6 %).
TEST(ImuErrorSimulator, ErrorMatrixElementsHaveTheConfiguredSpread) {
  ins::ImuErrorModel m = ins::perfect();
  m.accel_scale_factor_ppm = 300.0;
  m.gyro_scale_factor_ppm = 1000.0;
  m.accel_misalignment_mrad = 0.5;
  m.gyro_misalignment_mrad = 1.0;
  const int seeds = 2000;
  Mat3 sum_a = Mat3::Zero(), sum2_a = Mat3::Zero(), sum_g = Mat3::Zero(), sum2_g = Mat3::Zero();
  for (int k = 0; k < seeds; ++k) {
    const ImuErrorSimulator e(m, static_cast<std::uint64_t>(k));
    const Mat3 a = e.accelErrorMatrix() - Mat3::Identity();
    const Mat3 g = e.gyroErrorMatrix() - Mat3::Identity();
    sum_a += a;
    sum2_a += a.cwiseAbs2();
    sum_g += g;
    sum2_g += g.cwiseAbs2();
  }
  auto sampleStd = [&](const Mat3& s1, const Mat3& s2) {
    const double n = seeds;
    return Mat3(((s2 - s1.cwiseAbs2() / n) / (n - 1.0)).cwiseSqrt());
  };
  const Mat3 sd_a = sampleStd(sum_a, sum2_a), sd_g = sampleStd(sum_g, sum2_g);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double want_a = i == j ? 300e-6 : 0.5e-3, want_g = i == j ? 1000e-6 : 1e-3;
      EXPECT_NEAR(sd_a(i, j) / want_a, 1.0, 0.10) << "accel (" << i << "," << j << ")";
      EXPECT_NEAR(sd_g(i, j) / want_g, 1.0, 0.10) << "gyro (" << i << "," << j << ")";
    }
  }
}

// GIVEN consumer-MEMS errors (turn-on, FOGM and white noise on both sensors)
// WHEN the scale-factor and misalignment figures are 0
// THEN the output is bit-identical to the simulator before they existed and
//      I + M is exactly I; AND switching them on leaves the bias sequence and
//      the bias + noise part of the output (the draws of the main stream) as
//      they were.
TEST(ImuErrorSimulator, ZeroScaleAndMisalignmentLeaveTheStreamUnchanged) {
  const ins::ImuErrorModel base = ins::consumerMems();
  ins::ImuErrorModel with = base;
  with.accel_scale_factor_ppm = 1000.0;
  with.gyro_scale_factor_ppm = 500.0;
  with.accel_misalignment_mrad = 1.0;
  with.gyro_misalignment_mrad = 2.0;
  const ImuSample s = movingSample();
  for (const std::uint64_t seed : {1ULL, 42ULL, 20261212ULL}) {
    ImuErrorSimulator now(base, seed), on(with, seed);
    LegacySimulator before(base, seed);
    EXPECT_EQ(now.accelErrorMatrix(), Mat3::Identity());
    EXPECT_EQ(now.gyroErrorMatrix(), Mat3::Identity());
    const Mat3 A = on.accelErrorMatrix(), G = on.gyroErrorMatrix();
    for (int i = 0; i < 2000; ++i) {
      const ImuSample x = now.corrupt(s), y = before.corrupt(s), z = on.corrupt(s);
      ASSERT_EQ(x.dv_b, y.dv_b) << "seed " << seed << " step " << i;
      ASSERT_EQ(x.dtheta_b, y.dtheta_b) << "seed " << seed << " step " << i;
      ASSERT_EQ(now.accelBias(), on.accelBias());
      ASSERT_EQ(now.gyroBias(), on.gyroBias());
      // z - (I+M) ideal = x - ideal, up to rounding of the sums.
      ASSERT_LT((Vec3(z.dv_b - A * s.dv_b) - (x.dv_b - s.dv_b)).norm(), 1e-15);
      ASSERT_LT((Vec3(z.dtheta_b - G * s.dtheta_b) - (x.dtheta_b - s.dtheta_b)).norm(), 1e-15);
    }
  }
}

}  // namespace magvis::sim
