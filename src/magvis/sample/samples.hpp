#pragma once
// The time-stamped sensor samples that flow between modules (ARCHITECTURE.md
// §1): plain value types, no I/O types inside. ImuSample is in imu_sample.hpp.
// Positions are geodetic (WGS-84) in radians and metres (height above the
// ellipsoid); field values in nT; `sensor` tells apart several sensors of one
// kind (e.g. magnetometer 1..5 of the SGL aircraft).
#include <cstdint>

#include "magvis/core/eigen.hpp"
#include "magvis/core/time.hpp"
#include "magvis/sample/imu_sample.hpp"

namespace magvis {

/// Total-field (scalar) magnetometer reading, as measured (aircraft field not removed).
struct ScalarMagSample {
  Time t;
  double value_nT = 0.0;
  std::uint32_t sensor = 1;
};

/// Vector magnetometer (fluxgate) reading in body axes (forward-right-down).
struct VectorMagSample {
  Time t;
  Vec3 B_b_nT = Vec3::Zero();
  std::uint32_t sensor = 1;
};

/// Barometric altitude (height above the ellipsoid, after the altimeter's own
/// conversion; its bias is the filter's to estimate).
struct BaroSample {
  Time t;
  double alt_m = 0.0;
};

/// An absolute position fix from any source (vision, or a stand-in), stamped
/// at the time it refers to (the image exposure), with its own covariance.
struct PositionFix {
  Time t;          ///< time the position refers to
  Time available;  ///< time it became available (t + processing latency)
  double lat_rad = 0.0, lon_rad = 0.0, h_m = 0.0;
  Mat3 cov_ned_m2 = Mat3::Identity();  ///< covariance of the N, E, D position error [m²]
  bool has_height = true;              ///< false: horizontal fix only (ignore h_m and the D row)
  std::uint32_t source = 1;
  double processing_s = 0.0;  ///< time the source took to compute it (vision: frame processing) [s]
};

/// Metadata of one camera frame (the pixels travel separately, as
/// vision::GrayImage): exposure time, sequence number, size.
struct CameraFrameInfo {
  Time t;  ///< mid-exposure
  std::uint64_t seq = 0;
  std::uint32_t camera = 1;
  int width = 0, height = 0;
  double exposure_s = 0.0;  ///< exposure duration [s]
};

/// A navigation solution from an external INS (a flight that recorded only
/// the INS output, as the public SGL flights): the filter runs open loop on it,
/// estimating its errors without feeding them back.
struct InsSolutionSample {
  Time t;
  double lat_rad = 0.0, lon_rad = 0.0, h_m = 0.0;
  Vec3 v_eb_n = Vec3::Zero();  ///< [m/s]
  Quat q_n_b = Quat::Identity();
  Vec3 f_ib_n = Vec3::Zero();  ///< specific force resolved in NED [m/s²] (the Pinson linearization)
};

/// True state, for evaluation only; never fused.
struct TruthSample {
  Time t;
  double lat_rad = 0.0, lon_rad = 0.0, h_m = 0.0;
  Vec3 v_eb_n = Vec3::Zero();  ///< [m/s]
  Quat q_n_b = Quat::Identity();
  Vec3 f_ib_b = Vec3::Zero();  ///< specific force, mean over the IMU interval ending at t [m/s²]
  Vec3 w_ib_b = Vec3::Zero();  ///< angular rate, mean over that interval [rad/s]
};

}  // namespace magvis
