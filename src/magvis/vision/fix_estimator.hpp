#pragma once
// Camera frame -> absolute position fix (seed §2.2.3): detect and describe the
// frame, take the landmarks inside the search window that the filter's prior
// allows (horizontal 3σ ellipse + margin around the predicted footprint),
// match with the ratio test, solve PnP with RANSAC and refine on the inliers,
// and turn the camera pose into the aircraft position through the mounting.
//
// Covariance: Gauss-Newton at the refined pose. With J the 2N×6 Jacobian of
// the inlier reprojections with respect to (camera tilt δθ, camera position
// c in local NED) and s² = Σ r² / (2N − 6) the residual variance,
//   Σ_pose = s² (JᵀJ)⁻¹,
// and the fix covariance is the position block plus the reference's
// georeferencing variance (georef_sigma_m² on N, E, D).
//
// Quality gates, in order; the first that fails is the outcome:
// prior too wide to search, no landmarks in the window, too few features,
// too few matches, PnP failed, too few inliers, reprojection RMS too large,
// attitude disagrees with the prior, altitude disagrees with the prior,
// position outside the search window.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "magvis/core/eigen.hpp"
#include "magvis/core/time.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/sample/samples.hpp"
#include "magvis/vision/camera.hpp"
#include "magvis/vision/image.hpp"
#include "magvis/vision/landmarks.hpp"

namespace magvis::vision {

/// What the filter believes at the exposure time.
struct PosePrior {
  geo::Lla lla;                           ///< aircraft position
  Mat3 cov_ned_m2 = Mat3::Identity();     ///< its covariance [m²]
  Mat3 C_n_b = Mat3::Identity();          ///< attitude
  Mat3 cov_tilt_rad2 = Mat3::Identity() * 1e-6;  ///< attitude (tilt) covariance [rad²]
};

struct FixOptions {
  DetectorOptions detector;
  double ratio = 0.8;               ///< Lowe ratio test
  double window_sigma = 3.0;        ///< search window: this many σ of the horizontal prior ...
  double window_margin_m = 30.0;    ///< ... plus this margin [m]
  double max_window_m = 2000.0;     ///< decline when the window's half-size exceeds this [m]
  double max_agl_m = 1500.0;        ///< decline above this height over the terrain [m]
  double min_agl_m = 50.0;          ///< decline below it [m]
  int max_window_landmarks = 6000;  ///< strongest landmarks kept in the window
  int min_features = 50;
  int min_matches = 20;
  int min_inliers = 25;
  double ransac_px = 3.0;           ///< RANSAC reprojection threshold [pixels]
  int ransac_iterations = 200;
  double ransac_confidence = 0.999;
  double max_rms_px = 1.5;          ///< after refinement [pixels]
  double attitude_sigma = 4.0;      ///< gate: tilt between PnP and prior inside this many σ (+ floor)
  double attitude_floor_deg = 1.0;  ///< mounting uncertainty added to the gate [deg]
  double altitude_sigma = 4.0;      ///< gate: PnP height within this many σ of the prior (+ floor)
  double altitude_floor_m = 20.0;   ///< baro/terrain uncertainty added to the gate [m]
  double georef_sigma_m = 0.5;      ///< reference georeferencing 1σ per axis [m]
};

enum class FixOutcome : std::uint8_t {
  kAccepted = 0,
  kAltitudeRange,     ///< outside [min_agl, max_agl] over the terrain
  kPriorTooWide,      ///< the search window would be too large to search in real time
  kNoLandmarks,       ///< no landmarks in the window (off the reference, water, forest)
  kFewFeatures,
  kFewMatches,
  kPnpFailed,
  kFewInliers,
  kReprojection,
  kAttitude,
  kAltitude,
  kOutsideWindow,
  kCount
};
const char* toString(FixOutcome o);

struct FixResult {
  FixOutcome outcome = FixOutcome::kPnpFailed;
  PositionFix fix;            ///< valid when accepted (t = exposure; available = exposure + processing)
  int features = 0, window_landmarks = 0, matches = 0, inliers = 0;
  int tiles = 0;              ///< landmark tiles searched
  double rms_px = 0.0;
  double tilt_deg = 0.0;      ///< PnP attitude − prior attitude
  double dh_m = 0.0;          ///< PnP height − prior height
  double processing_s = 0.0;  ///< wall time of estimate() [s]
  bool accepted() const { return outcome == FixOutcome::kAccepted; }
};

class FixEstimator {
 public:
  FixEstimator(Camera camera, std::shared_ptr<const LandmarkStore> landmarks, FixOptions o);
  /// One frame exposed at `exposure`. Thread-compatible: one estimator per thread.
  FixResult estimate(const GrayImage& frame, Time exposure, const PosePrior& prior) const;
  const FixOptions& options() const { return o_; }
  const Camera& camera() const { return cam_; }

 private:
  struct Impl;
  Camera cam_;
  std::shared_ptr<const LandmarkStore> lm_;
  FixOptions o_;
  std::shared_ptr<Impl> impl_;  ///< detector and matcher (OpenCV, hidden)
};

}  // namespace magvis::vision
