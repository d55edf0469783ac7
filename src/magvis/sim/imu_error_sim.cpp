#include "magvis/sim/imu_error_sim.hpp"

#include <cmath>

namespace magvis::sim {

ImuErrorSimulator::ImuErrorSimulator(const ins::ImuErrorModel& model, std::uint64_t seed)
    : e_(ins::toSi(model)), rng_(seed) {
  accel_turn_on_ = e_.accel_bias_turn_on * gaussian3();
  gyro_turn_on_ = e_.gyro_bias_turn_on * gaussian3();
  accel_fogm_ = e_.accel_bias_fogm_sigma * gaussian3();
  gyro_fogm_ = e_.gyro_bias_fogm_sigma * gaussian3();
}

Vec3 ImuErrorSimulator::gaussian3() {
  const double x = n01_(rng_);
  const double y = n01_(rng_);
  const double z = n01_(rng_);
  return {x, y, z};
}

ImuSample ImuErrorSimulator::corrupt(const ImuSample& ideal) {
  const double dt = ideal.dt.seconds();
  ImuSample out = ideal;
  out.dv_b += accelBias() * dt + e_.vrw_m_per_s_per_rt_s * std::sqrt(dt) * gaussian3();
  out.dtheta_b += gyroBias() * dt + e_.arw_rad_per_rt_s * std::sqrt(dt) * gaussian3();
  auto step = [&](Vec3& b, double sigma, double tau) {
    if (sigma <= 0.0 || tau <= 0.0) return;
    const double a = std::exp(-dt / tau);
    b = a * b + sigma * std::sqrt(1.0 - a * a) * gaussian3();
  };
  step(accel_fogm_, e_.accel_bias_fogm_sigma, e_.accel_bias_tau_s);
  step(gyro_fogm_, e_.gyro_bias_fogm_sigma, e_.gyro_bias_tau_s);
  return out;
}

}  // namespace magvis::sim
