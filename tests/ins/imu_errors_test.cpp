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

}  // namespace magvis::ins
