#pragma once
// Camera frame -> absolute position fix (seed §2.2.3): detect and describe the
// frame, take the landmarks inside the search window that the filter's prior
// allows, match with the ratio test, solve PnP (seed eqs. (13)-(14): the pose
// minimising the reprojection error of x_p = K [R | t] X_w, eq. (11), with
// the lens distortion of §2.2.1) with RANSAC, refine on the inliers, and turn
// the camera pose into the aircraft position through the mounting.
//
// Frames. World points are local NED [m] about the prior position (geo::
// llaToNed); OpenCV's pose maps them into camera axes, x_c = R x_n + t, so
// R = C_c_n and the camera centre is c = −Rᵀ t. The aircraft attitude is
// C_n_b = C_n_c C_b_cᵀ and its position p_b = c − C_n_b l_b_c, the lever arm
// turned with the *prior* attitude (a tilt error of 1 mrad on a 1 m lever arm
// is 1 mm; using the prior keeps the position independent of the PnP
// attitude, so its covariance is the camera-centre block alone).
//
// Search window. The footprint is the four image corners' rays from the prior
// camera pose meeting the flat terrain plane under the prior (height from the
// georeference), grown by d = window_sigma·√λmax(P_NE) + window_margin_m. A
// corner ray that misses the ground, or a window half-size (the footprint's
// half-extent + d) above max_window_m, declines the frame before any
// search (kPriorTooWide). Matching is guided by the same prior: a feature is
// compared only with the landmarks within ρ of the ground point its ray meets
// from the prior pose, ρ = d + window_sigma (σ_D tan θmax + σ_tilt r²max/depth).
//
// Refinement and covariance. After RANSAC and OpenCV's LM on the inliers,
// four weighted Gauss-Newton steps on the undistorted pixel residuals r_i of
// the N inliers with respect to (δθ, c) — δθ a small rotation of the camera
// resolved in NED, C_n_c = exp([δθ×]) Ĉ_n_c, so ∂x_c/∂δθ = Ĉ_c_n [(X − c)×]
// and ∂x_c/∂c = −Ĉ_c_n. The weight of a match is w_i = 1 / (s_f² + s_r²),
// s_f = scale^L of the frame keypoint's ORB level and s_r = scale^L of the
// landmark's, times reference GSD / frame GSD (a keypoint is located to about
// one pixel of its own level). With J the 2N×6 Jacobian, W = diag(w) and
// s² = Σ w_i |r_i|² / (2N − 6),
//   Σ_pose = s² (Jᵀ W J)⁻¹
// (solved by Cholesky after Jacobi scaling; a scaled condition number above
// 1e9 counts as a failed PnP), and the fix covariance is the position block
// plus the reference's georeferencing variance (georef_sigma_m² on N, E, D).
// The attitude block is used only by the gate below (the aircraft's tilt in
// NED equals the camera's).
//
// Quality gates, in order; the first that fails is the outcome:
// altitude over the terrain outside [min_agl_m, max_agl_m]; prior too wide to
// search; no landmarks in the window; too few features; too few matches; PnP
// failed; too few inliers; reprojection RMS (distorted pixels) too large;
// attitude: |ψ| > attitude_sigma·√λmax(P_tilt,prior + Σ_att) + attitude_floor,
// ψ the tilt between the PnP and prior attitudes; altitude: |h_pnp − h_prior|
// > altitude_sigma·√(σ²_D,prior + σ²_D,pnp) + altitude_floor_m; outside the
// window: the aircraft's horizontal position further than d from the prior;
// inlier spread: the convex hull of the inliers under min_inlier_spread of the
// image. Then the attitude-aided pose (attitudeAidedPose, step 10b: the prior
// attitude enters as a measurement, which removes the tilt-position trade of a
// narrow field of view) and weak geometry: its horizontal 1σ above
// max_fix_sigma_m.
//
// Two matchers (FixOptions::matcher). The above is the feature PnP. The area
// correlator (vision/area_fix.hpp) orthorectifies the frame with the prior
// pose and finds it in the reference pixels around the prior by the
// orientation correlation; it needs the reference imagery itself (the
// landmark store's) and gives a horizontal fix. Combined, the correlator
// runs first and the PnP only when the correlator's gates refuse the frame;
// the outcome is then the correlator's when both fail, and each matcher's
// own outcome is kept (FixResult::pnp_outcome, corr_outcome). The height
// band and the search window's size (screen()) decline a frame for both.
//
// processing_s is the wall time of estimate() from std::chrono::steady_clock,
// the one clock the library reads, less the time spent building landmark
// tiles on demand (tile_build_s; offline work in a deployment): a vision fix
// becomes available that much after its exposure.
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
#include "magvis/vision/area_fix.hpp"
#include "magvis/vision/landmarks.hpp"
#include "magvis/vision/pose_prior.hpp"

namespace magvis::vision {

/// Which matchers locate a frame (docs/vision.md, "Two matchers"):
/// kFeatures, the landmark PnP alone; kCorrelation, the area correlator
/// alone; kCombined, the correlator first and the PnP when the correlator's
/// gates refuse the frame (the correlator survives another epoch of the
/// reference; the PnP gives a 3-D fix and needs no reference pixels).
enum class Matcher : std::uint8_t { kFeatures = 0, kCorrelation = 1, kCombined = 2 };
const char* toString(Matcher m);

struct FixOptions {
  Matcher matcher = Matcher::kCombined;
  DetectorOptions detector;
  /// The area correlator's own options; its search window, height band and
  /// georeferencing 1σ are this struct's (window_sigma, window_margin_m,
  /// max_window_m, georef_sigma_m).
  AreaFixOptions correlation;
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
  double ransac_px = 3.0;  ///< RANSAC reprojection threshold [pixels]
  int ransac_iterations = 200;
  double ransac_confidence = 0.999;
  double max_rms_px = 2.0;          ///< after refinement [pixels]
  double attitude_sigma = 4.0;      ///< gate: tilt between PnP and prior inside this many σ (+ floor)
  double attitude_floor_deg = 1.0;  ///< mounting uncertainty added to the gate [deg]
  double altitude_sigma = 4.0;      ///< gate: PnP height within this many σ of the prior (+ floor)
  double altitude_floor_m = 20.0;   ///< baro/terrain uncertainty added to the gate [m]
  double georef_sigma_m = 0.5;      ///< reference georeferencing 1σ per axis [m]
  /// The distance over which the reference's georeferencing error stays the
  /// same (a mosaic's block, an orthophoto's sheet) [m]; 0: independent from
  /// fix to fix. Not the fix's own covariance: the vision aid fuses each fix
  /// with its horizontal georeferencing variance multiplied by the number of
  /// fixes that share it (session/vision_aid.hpp).
  double georef_length_m = 2000.0;
  double min_inlier_spread = 0.15;  ///< convex hull of the inliers / image area [-]
  bool use_attitude_prior = true;   ///< final pose with the prior attitude as a measurement (step 10b)
  double mount_sigma_deg = 0.02;    ///< camera mounting calibration 1σ [deg] (added to the prior tilt)
  double max_fix_sigma_m = 10.0;    ///< reject fixes whose horizontal 1σ (largest axis) exceeds this [m]
};

/// The smallest frame the estimator works on [pixels a side]: ORB ignores 31
/// pixels at each edge of each pyramid level (and its pyramid of a smaller
/// frame has empty levels, which OpenCV's resize refuses). A smaller frame is
/// declined as kFewFeatures.
constexpr int kMinFramePx = 64;

enum class FixOutcome : std::uint8_t {
  kAccepted = 0,
  kAltitudeRange,  ///< outside [min_agl, max_agl] over the terrain
  kPriorTooWide,   ///< the search window would be too large to search in real time
  kNoLandmarks,    ///< no landmarks in the window (off the reference, water, forest)
  kFewFeatures,
  kFewMatches,
  kPnpFailed,
  kFewInliers,
  kReprojection,
  kAttitude,
  kAltitude,
  kOutsideWindow,
  kInlierSpread,  ///< the inliers cover too little of the image (convex hull)
  kWeakGeometry,  ///< the fix's horizontal 1σ exceeds max_fix_sigma_m
  // The area correlator's (vision/area_fix.hpp, vision/correlator.hpp):
  kNoReference,       ///< no reference pixels to correlate with (a landmark database without its image)
  kCorrFootprint,     ///< too little of the orthorectified frame inside the frame, or off the reference
  kCorrEdge,          ///< the correlation peak on the edge of the offsets searched
  kCorrFlat,          ///< no place stands out (peak or peak-to-sidelobe ratio under its gate)
  kCorrRepeated,      ///< a second peak nearly as high (repeated texture)
  kCorrUnstructured,  ///< too little of the frame structured in both images (forest, water, cloud)
  kNotTried,          ///< that matcher did not run (FixResult::pnp_outcome, corr_outcome)
  kCount
};

/// The matcher whose fix was accepted.
enum class FixMethod : std::uint8_t { kNone = 0, kPnp = 1, kCorrelation = 2 };
const char* toString(FixMethod m);
const char* toString(FixOutcome o);

struct FixResult {
  FixOutcome outcome = FixOutcome::kPnpFailed;
  PositionFix fix;  ///< valid when accepted (t = exposure; available = exposure + processing)
  int features = 0, window_landmarks = 0, matches = 0, inliers = 0;
  int tiles = 0;  ///< landmark tiles searched
  double rms_px = 0.0;
  double tilt_deg = 0.0;       ///< PnP attitude − prior attitude
  double dh_m = 0.0;           ///< PnP height − prior height
  double processing_s = 0.0;   ///< wall time of estimate() [s], less tile_build_s
  double tile_build_s = 0.0;   ///< time spent building landmark tiles, or drawing a simulated reference, on demand
                               ///< (offline work) [s]
  double inlier_spread = 0.0;  ///< convex hull of the inliers / image area
  FixMethod method = FixMethod::kNone;                        ///< whose fix `fix` is
  FixOutcome pnp_outcome = FixOutcome::kNotTried;             ///< the feature PnP's own outcome
  FixOutcome corr_outcome = FixOutcome::kNotTried;            ///< the correlator's own outcome
  double corr_peak = 0.0, corr_psr = 0.0, corr_second = 0.0;  ///< the correlator's scores (when it ran)
  double corr_structure = 0.0;                                ///< its structured share at the peak
  bool accepted() const { return outcome == FixOutcome::kAccepted; }
};

/// Move-only: it owns the detector and the per-frame work buffers. A
/// moved-from estimator may only be assigned to or destroyed.
class FixEstimator {
 public:
  FixEstimator(Camera camera, std::shared_ptr<const LandmarkStore> landmarks, FixOptions o);
  FixEstimator(const FixEstimator&) = delete;
  FixEstimator& operator=(const FixEstimator&) = delete;
  FixEstimator(FixEstimator&&) noexcept;
  FixEstimator& operator=(FixEstimator&&) noexcept;
  ~FixEstimator();

  /// One frame exposed at `exposure`. Thread-compatible: one estimator per
  /// thread (estimate() reuses its work buffers). The landmark store may be shared.
  FixResult estimate(const GrayImage& frame, Time exposure, const PosePrior& prior) const;
  /// The reference pixels the correlator reads (the landmark store's; nullptr: none).
  const ReferenceImagery* reference() const;
  /// The decisions that need no image (height band, search window size):
  /// kAccepted when the frame is worth processing, else the reason to decline.
  FixOutcome screen(const PosePrior& prior) const;
  const FixOptions& options() const { return o_; }
  const Camera& camera() const { return cam_; }

 private:
  struct Impl;
  // The steps' intermediate results, defined in the .cpp (OpenCV types inside).
  struct Plan;             ///< the prior's camera pose and the search window
  struct MatchGrid;        ///< the cells of guided matching
  struct Correspondences;  ///< 2D-3D matches with their relative variance
  struct PnpSolution;      ///< OpenCV's pose (rvec, tvec) and the RANSAC inliers
  struct Pose;             ///< camera attitude C_c_n and centre, with the normal equations at them
  using TileSet = std::vector<std::shared_ptr<const LandmarkTile>>;

  /// The landmark PnP (steps (3)-(11) below) after planWindow; its outcome.
  FixOutcome estimateByFeatures(const GrayImage& frame, Time exposure, const PosePrior& prior, const Plan& plan,
                                FixResult& res) const;
  /// The area correlator (vision/area_fix.hpp); its outcome, the fix in res.fix when accepted.
  FixOutcome estimateByCorrelation(const GrayImage& frame, Time exposure, const PosePrior& prior, FixResult& res) const;

  // The steps of estimate() in order, numbered as the comments in
  // fix_estimator.cpp. A step returning a FixOutcome gives kAccepted to go
  // on, else the frame's outcome.

  /// (1)-(2) Height band over the terrain under the prior, then the footprint
  /// of the prior camera pose grown by d (search window above). Fills `plan`.
  FixOutcome planWindow(const PosePrior& prior, Plan& plan) const;
  /// (3) The tiles under the window's bounding box and their landmarks inside
  /// the window, the strongest max_window_landmarks kept (Impl::cand). Sets
  /// tiles, tile_build_s and window_landmarks of `res`.
  FixOutcome windowLandmarks(const PosePrior& prior, const Plan& plan, TileSet& tiles, FixResult& res) const;
  /// (3) Copies the kept landmarks' descriptors into one matrix (Impl::win_desc).
  void gatherWindowDescriptors(const TileSet& tiles) const;
  /// (4) Detects and describes the frame like the reference (Impl::kps, desc); sets res.features.
  FixOutcome detectFeatures(const GrayImage& frame, FixResult& res) const;
  /// (5) The matching radius ρ (search window above) and the grid of cells of side ≥ ρ over the window.
  MatchGrid matchGrid(const PosePrior& prior, const Plan& plan) const;
  /// (5) The window's landmarks by cell (counting sort: Impl::cell_start, cell_items).
  void bucketLandmarks(const MatchGrid& grid) const;
  /// (5) The frame features by the cell of the ground point their ray meets
  /// from the prior pose (Impl::feat_cell, feat_order).
  void bucketFeatures(const Plan& plan, const MatchGrid& grid) const;
  /// (5) Each feature against the landmarks of the 3 × 3 cells around its own,
  /// two nearest and Lowe's ratio test (Impl::good).
  FixOutcome matchByCell(const MatchGrid& grid) const;
  /// (5) One feature per landmark (the closest), as 2D-3D correspondences in
  /// local NED with the relative variance of each (refinement above); sets res.matches.
  FixOutcome oneMatchPerLandmark(const PosePrior& prior, const Plan& plan, const TileSet& tiles, Correspondences& all,
                                 FixResult& res) const;
  /// (6) PnP RANSAC (seed eqs. (13)-(14)) in local NED about the prior, seeded
  /// with the prior camera pose; sets res.inliers.
  FixOutcome pnpRansac(const Plan& plan, const Correspondences& all, PnpSolution& pnp, FixResult& res) const;
  /// (7) The inliers of `all` into `in`, OpenCV's LM on them (updates `pnp`),
  /// the reprojection RMS in distorted pixels (res.rms_px) gated.
  FixOutcome refineLm(const Correspondences& all, PnpSolution& pnp, Correspondences& in, FixResult& res) const;
  /// (8) Four weighted Gauss-Newton steps in (δθ, c) from the LM pose
  /// (refinement above); `obs` the inliers' undistorted pixels. kPnpFailed
  /// when a point falls behind the camera or a step is not finite.
  FixOutcome weightedRefinement(const Correspondences& in, const PnpSolution& pnp, std::vector<Vec2>& obs,
                                Pose& pose) const;
  /// (9) s² = Σ w r² / (2N − 6) and Σ_pose = s² (Jᵀ W J)⁻¹ over (δθ, c) by a
  /// Jacobi-scaled Cholesky; kPnpFailed above a scaled condition number of 1e9.
  static FixOutcome poseCovariance(const Pose& pose, std::size_t n, double& s2, Mat<6, 6>& S);
  /// (10) The attitude, altitude and window gates of the camera-only pose
  /// against the prior (quality gates above); sets res.tilt_deg, res.dh_m.
  FixOutcome gatePose(const PosePrior& prior, const Plan& plan, const Pose& pose, const Mat<6, 6>& S,
                      FixResult& res) const;
  /// (10) The inliers' convex hull over the image area (res.inlier_spread) gated.
  FixOutcome gateInlierSpread(const Correspondences& in, FixResult& res) const;
  /// (10b) The MAP pose with the prior camera attitude as a measurement of δθ,
  /// information Λ = (P_ψ + σ²_mount I)⁻¹ (docs/vision.md, "One frame" 9): four
  /// Gauss-Newton steps from `pose`, which it moves; gives the aircraft
  /// position p_fix [m, NED about the prior] and its covariance [m²].
  FixOutcome attitudeAidedPose(const PosePrior& prior, const Correspondences& in, const std::vector<Vec2>& obs,
                               double s2, Pose& pose, Vec3& p_fix, Mat3& cov_fix) const;
  /// (10b) Weak geometry: the fix's largest horizontal 1σ above max_fix_sigma_m.
  FixOutcome gateGeometry(const Mat3& cov_fix) const;
  /// (11) The accepted fix into res.fix: position p_fix [m, NED about the
  /// prior] as LLA, covariance plus the georeferencing variance, stamped at `exposure`.
  void writeFix(const PosePrior& prior, Time exposure, const Vec3& p_fix, const Mat3& cov_fix, FixResult& res) const;
  /// The aircraft position from the camera centre c [m, NED about the prior],
  /// the lever arm turned with the prior attitude (frames above).
  Vec3 aircraftPosition(const PosePrior& prior, const Vec3& c) const;

  Camera cam_;
  std::shared_ptr<const LandmarkStore> lm_;
  FixOptions o_;
  std::unique_ptr<Impl> impl_;  ///< detector, matcher and work buffers (OpenCV, hidden)
};

}  // namespace magvis::vision
