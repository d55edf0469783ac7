#include "magvis/ins/imu_errors.hpp"

#include <cmath>

#include "magvis/core/constants.hpp"

namespace magvis::ins {

namespace c = magvis::constants;

ImuErrorModel consumerMems() {
  ImuErrorModel m;
  m.gyro_arw_deg_per_rt_hr = 0.3;
  m.accel_vrw_ft_per_s_per_rt_hr = 0.1 / c::kFeetToMetres;
  m.accel_bias_turn_on_ug = 10000.0;
  m.accel_bias_fogm_sigma_ug = 100.0;
  m.accel_bias_tau_s = 300.0;
  m.gyro_bias_turn_on_deg_per_hr = 36.0;
  m.gyro_bias_fogm_sigma_deg_per_hr = 10.0;
  m.gyro_bias_tau_s = 300.0;
  return m;
}

ImuErrorModel tactical() { return ImuErrorModel{}; }

ImuErrorModel navigation() {
  ImuErrorModel m;
  m.gyro_arw_deg_per_rt_hr = 0.002;
  m.accel_vrw_ft_per_s_per_rt_hr = 0.0033;
  m.accel_bias_turn_on_ug = 25.0;
  m.gyro_bias_turn_on_deg_per_hr = 0.0035;
  return m;
}

ImuErrorModel perfect() {
  ImuErrorModel m;
  m.gyro_arw_deg_per_rt_hr = 0.0;
  m.accel_vrw_ft_per_s_per_rt_hr = 0.0;
  m.accel_bias_turn_on_ug = 0.0;
  m.gyro_bias_turn_on_deg_per_hr = 0.0;
  return m;
}

std::optional<ImuErrorModel> gradePreset(const std::string& grade) {
  if (grade == "consumer") return consumerMems();
  if (grade == "tactical") return tactical();
  if (grade == "navigation") return navigation();
  if (grade == "perfect") return perfect();
  return std::nullopt;
}

ImuErrorSi toSi(const ImuErrorModel& m) {
  const double per_rt_hr = 1.0 / std::sqrt(c::kSecondsPerHour);  // 1/√h in 1/√s
  const double deg_per_hr = c::kDegToRad / c::kSecondsPerHour;   // °/h in rad/s
  const double ug = 1e-6 * c::kStandardGravity;                  // µg in m/s²
  const double ppm = 1e-6;
  const double mrad = 1e-3;
  ImuErrorSi s{};
  s.arw_rad_per_rt_s = m.gyro_arw_deg_per_rt_hr * c::kDegToRad * per_rt_hr;
  s.vrw_m_per_s_per_rt_s = m.accel_vrw_ft_per_s_per_rt_hr * c::kFeetToMetres * per_rt_hr;
  s.accel_bias_turn_on = m.accel_bias_turn_on_ug * ug;
  s.accel_bias_fogm_sigma = m.accel_bias_fogm_sigma_ug * ug;
  s.accel_bias_tau_s = m.accel_bias_tau_s;
  s.gyro_bias_turn_on = m.gyro_bias_turn_on_deg_per_hr * deg_per_hr;
  s.gyro_bias_fogm_sigma = m.gyro_bias_fogm_sigma_deg_per_hr * deg_per_hr;
  s.gyro_bias_tau_s = m.gyro_bias_tau_s;
  s.accel_scale_factor = m.accel_scale_factor_ppm * ppm;
  s.gyro_scale_factor = m.gyro_scale_factor_ppm * ppm;
  s.accel_misalignment_rad = m.accel_misalignment_mrad * mrad;
  s.gyro_misalignment_rad = m.gyro_misalignment_mrad * mrad;
  return s;
}

}  // namespace magvis::ins
