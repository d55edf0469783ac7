#pragma once
// Adds the errors of an IMU grade to ideal increments: biases (turn-on random
// constant + FOGM, propagated exactly: b_k = e^{-dt/τ} b_{k-1} + σ√(1-e^{-2dt/τ}) n)
// and white noise integrated over each interval (variance ARW² dt, VRW² dt).
// Deterministic for a given seed.
#include <cstdint>
#include <random>

#include "magvis/core/eigen.hpp"
#include "magvis/ins/imu_errors.hpp"
#include "magvis/sample/imu_sample.hpp"

namespace magvis::sim {

class ImuErrorSimulator {
 public:
  ImuErrorSimulator(const ins::ImuErrorModel& model, std::uint64_t seed);

  /// The measured sample: ideal + (bias dt) + integrated white noise.
  ImuSample corrupt(const ImuSample& ideal);

  /// True biases now (turn-on + FOGM), body axes [m/s², rad/s].
  Vec3 accelBias() const { return accel_turn_on_ + accel_fogm_; }
  Vec3 gyroBias() const { return gyro_turn_on_ + gyro_fogm_; }

 private:
  Vec3 gaussian3();
  ins::ImuErrorSi e_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
  Vec3 accel_turn_on_, gyro_turn_on_, accel_fogm_, gyro_fogm_;
};

}  // namespace magvis::sim
