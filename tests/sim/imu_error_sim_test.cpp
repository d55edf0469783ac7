#include "magvis/sim/imu_error_sim.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace magvis::sim {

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

}  // namespace magvis::sim
