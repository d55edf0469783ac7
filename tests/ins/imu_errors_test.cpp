#include "magvis/ins/imu_errors.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace magvis::ins {

TEST(ImuErrors, TacticalFiguresConvertToSi) {
  const ImuErrorSi s = toSi(tactical());
  // 0.125 °/√h = 0.125·π/180/60 rad/√s.
  EXPECT_NEAR(s.arw_rad_per_rt_s, 0.125 * M_PI / 180.0 / 60.0, 1e-15);
  // 0.065 ft/s/√h = 0.065·0.3048/60 m/s/√s.
  EXPECT_NEAR(s.vrw_m_per_s_per_rt_s, 0.065 * 0.3048 / 60.0, 1e-15);
  EXPECT_NEAR(s.accel_bias_turn_on, 1e-3 * 9.80665, 1e-15);
  EXPECT_NEAR(s.gyro_bias_turn_on, M_PI / 180.0 / 3600.0, 1e-18);
  EXPECT_DOUBLE_EQ(s.gyro_bias_tau_s, 3600.0);
}

TEST(ImuErrors, GradesAreOrdered) {
  const ImuErrorSi nav = toSi(navigation()), tac = toSi(tactical()), mems = toSi(consumerMems());
  EXPECT_LT(nav.arw_rad_per_rt_s, tac.arw_rad_per_rt_s);
  EXPECT_LT(tac.arw_rad_per_rt_s, mems.arw_rad_per_rt_s);
  EXPECT_LT(nav.gyro_bias_turn_on, tac.gyro_bias_turn_on);
  EXPECT_LT(tac.accel_bias_turn_on, mems.accel_bias_turn_on);
  EXPECT_NEAR(nav.accel_bias_turn_on, 25e-6 * 9.80665, 1e-15);
  EXPECT_NEAR(nav.gyro_bias_turn_on, 0.0035 * M_PI / 180.0 / 3600.0, 1e-18);
  const ImuErrorSi p = toSi(perfect());
  EXPECT_EQ(p.arw_rad_per_rt_s + p.vrw_m_per_s_per_rt_s + p.accel_bias_turn_on + p.gyro_bias_turn_on, 0.0);
}

// Scale factor in ppm and misalignment in mrad become dimensionless and rad;
// every preset leaves them at 0 so that earlier results do not move.
TEST(ImuErrors, ScaleFactorAndMisalignmentConvertToSi) {
  ImuErrorModel m = perfect();
  m.accel_scale_factor_ppm = 300.0;
  m.gyro_scale_factor_ppm = 150.0;
  m.accel_misalignment_mrad = 0.5;
  m.gyro_misalignment_mrad = 2.0;
  const ImuErrorSi s = toSi(m);
  EXPECT_NEAR(s.accel_scale_factor, 300e-6, 1e-18);
  EXPECT_NEAR(s.gyro_scale_factor, 150e-6, 1e-18);
  EXPECT_NEAR(s.accel_misalignment_rad, 0.5e-3, 1e-18);
  EXPECT_NEAR(s.gyro_misalignment_rad, 2e-3, 1e-18);
  for (const ImuErrorModel& g : {consumerMems(), tactical(), navigation(), perfect()}) {
    const ImuErrorSi z = toSi(g);
    EXPECT_EQ(z.accel_scale_factor, 0.0);
    EXPECT_EQ(z.gyro_scale_factor, 0.0);
    EXPECT_EQ(z.accel_misalignment_rad, 0.0);
    EXPECT_EQ(z.gyro_misalignment_rad, 0.0);
  }
}

}  // namespace magvis::ins
