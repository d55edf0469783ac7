#pragma once
// Camera model (seed §2.2.1): pinhole with OpenCV's radial-tangential
// distortion (k1, k2, p1, p2, k3), and its mounting on the aircraft.
//
// Camera axes follow OpenCV: x right in the image, y down in the image, z along
// the optical axis. A point X_c in camera axes with x' = X/Z, y' = Y/Z,
// r² = x'² + y'² is distorted to
//   x'' = x'(1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x'y' + p2 (r² + 2x'²)
//   y'' = y'(1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2y'²) + 2 p2 x'y'
// and lands at pixel u = fx x'' + cx, v = fy y'' + cy (pixel centres at
// integers, as OpenCV).
//
// Mounting: C_b_c resolves camera axes in body axes (forward-right-down),
// l_b_c is the lever arm from the body origin to the camera centre in body
// axes [m]. A camera at p_c (NED) with C_n_c = C_n_b C_b_c belongs to an
// aircraft at p_b = p_c − C_n_b l_b_c.
#include <array>
#include <string>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"

namespace magvis::vision {

struct Intrinsics {
  int width = 640, height = 480;
  double fx = 554.256, fy = 554.256;  ///< [pixels]
  double cx = 319.5, cy = 239.5;      ///< [pixels]
  std::array<double, 5> dist{};       ///< k1, k2, p1, p2, k3 (OpenCV order)
  Mat3 K() const;
  /// Horizontal field of view [rad].
  double hfov_rad() const;
};

/// Intrinsics of an ideal camera of the given size and horizontal field of
/// view (square pixels, principal point at the centre, no distortion).
Intrinsics pinhole(int width, int height, double hfov_deg);

/// Reads an OpenCV calibration file (YAML, JSON or XML written by
/// cv::FileStorage, as calibrateCamera's samples do): image_width,
/// image_height, camera_matrix (3×3) and distortion_coefficients (4, 5 or
/// more: k1 k2 p1 p2 [k3]; further terms must be zero). The file is parsed by
/// yaml-cpp (YAML, JSON) or GDAL's XML parser, not by OpenCV 4.6's, which
/// loops forever on some malformed files. Errors name the file and the field.
Result<Intrinsics> readCalibration(const std::string& path);

/// Writes intrinsics in the same OpenCV layout readCalibration reads.
Result<void> writeCalibration(const std::string& path, const Intrinsics& k);

struct Mounting {
  Mat3 C_b_c = Mat3::Identity();  ///< camera axes -> body axes
  Vec3 l_b_c = Vec3::Zero();      ///< lever arm, body axes [m]
};

/// Looking straight down: optical axis along body down, image top towards the
/// nose (camera x = body right, y = body aft, z = body down), then rotated by
/// (roll, pitch, yaw) [deg] of the camera relative to that nominal mount.
Mounting downwardMount(const Vec3& lever_arm_b_m = Vec3::Zero(), double roll_deg = 0.0, double pitch_deg = 0.0,
                       double yaw_deg = 0.0);

class Camera {
 public:
  Camera() = default;
  Camera(const Intrinsics& k, const Mounting& m) : k_(k), m_(m) {}
  const Intrinsics& intrinsics() const { return k_; }
  const Mounting& mounting() const { return m_; }

  /// Pixel of a point in camera axes (with distortion); false if Z ≤ 0.
  bool project(const Vec3& X_c, Vec2& uv) const;
  /// Unit ray in camera axes through pixel uv (distortion removed iteratively).
  Vec3 ray(const Vec2& uv) const;
  /// Undistorted normalised coordinates (x', y') of pixel uv.
  Vec2 undistort(const Vec2& uv) const;

 private:
  Intrinsics k_;
  Mounting m_;
};

}  // namespace magvis::vision
