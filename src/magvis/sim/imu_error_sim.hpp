#pragma once
// Adds the errors of an IMU grade to ideal increments:
//   measured = (I + M) ideal + b dt + w
// (Groves 2013 §4.4.6, applied to increments over one interval). M holds the
// scale-factor errors on its diagonal and the axis misalignments off it
// (Groves 2013 §4.4.2), drawn once at construction. Biases b are a turn-on
// random constant + FOGM, propagated exactly:
// b_k = e^{-dt/τ} b_{k-1} + σ√(1-e^{-2dt/τ}) n. The white noise w is integrated
// over each interval (variance ARW² dt, VRW² dt). Deterministic for a given
// seed. M comes from its own random stream (seeded from seed ^ kMatrixSeedMix),
// so biases and noise are the same draws whatever the scale-factor and
// misalignment figures, and with those figures at 0 the output is bit-identical
// to a simulator without them.
#include <cstdint>
#include <random>

#include "magvis/core/eigen.hpp"
#include "magvis/ins/imu_errors.hpp"
#include "magvis/sample/imu_sample.hpp"

namespace magvis::sim {

class ImuErrorSimulator {
 public:
  /// Mixed into the seed of the stream that draws M (the 64-bit golden ratio).
  static constexpr std::uint64_t kMatrixSeedMix = 0x9E3779B97F4A7C15ULL;

  ImuErrorSimulator(const ins::ImuErrorModel& model, std::uint64_t seed);

  /// The measured sample: (I + M) ideal + (bias dt) + integrated white noise.
  ImuSample corrupt(const ImuSample& ideal);

  /// True biases now (turn-on + FOGM), body axes [m/s², rad/s].
  Vec3 accelBias() const { return accel_turn_on_ + accel_fogm_; }
  Vec3 gyroBias() const { return gyro_turn_on_ + gyro_fogm_; }

  /// I + M as drawn at construction: scale factors on the diagonal (1 + s),
  /// misalignments off it [dimensionless / rad]. Identity when the figures are 0.
  const Mat3& accelErrorMatrix() const { return accel_matrix_; }
  const Mat3& gyroErrorMatrix() const { return gyro_matrix_; }

 private:
  Vec3 gaussian3();
  ins::ImuErrorSi e_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n01_{0.0, 1.0};
  Vec3 accel_turn_on_, gyro_turn_on_, accel_fogm_, gyro_fogm_;
  Mat3 accel_matrix_ = Mat3::Identity();
  Mat3 gyro_matrix_ = Mat3::Identity();
  bool apply_accel_matrix_ = false;  ///< skip I·x, so that outputs stay bit-identical
  bool apply_gyro_matrix_ = false;
};

}  // namespace magvis::sim
