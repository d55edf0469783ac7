#pragma once
// A position fix by area correlation (docs/vision.md): the frame is
// orthorectified onto the reference's own pixel grid with the prior pose
// (each reference pixel of the footprint → its ground point at the
// reference's terrain height → the camera's pixel through the prior
// camera pose, with distortion → the frame's grey level, bilinear), then
// found inside the reference window the prior allows by the orientation
// correlator (vision/correlator.hpp). Built from the prior, the ortho frame
// sits where the prior says the ground under the camera is; found δ pixels
// away in the reference, the ground is there, and so the aircraft is δ (in
// ground metres) from its prior, to first order in the attitude error.
//
// Scale. Ortho frame and window are averaged over blocks of k × k reference
// pixels, k the least integer that keeps the ortho frame within max_ortho_px
// on each axis: the ortho frame is sampled 2 × 2 times per block and
// averaged, near the window's box filter (so that texture finer than a
// block aliases alike in both; the frame-to-reference mapping is exact at
// nodes every 8 samples and bilinear between them).
//
// Covariance: the correlator's with resampling_sigma_px² on each axis (in
// ortho pixels, × (k·GSD)²), plus the prior's tilt σ times the height over
// the ground (a tilt error moves the footprint as a position error does; it
// is the prior's, not measured here), plus the height term (a height error
// δh scales the ortho frame about the nadir, which moves the footprint's
// centre c by c δh / agl: J_h J_hᵀ (σ²_D,prior + terrain_sigma_m²) with
// J_h = c / agl, 0.47 at 25° of bank), plus georef_sigma_m² on each axis; the
// fix is horizontal. Flat ground and the prior's terrain height for the
// footprint; the ortho frame itself takes the reference's terrain height at
// each pixel.
#include <string>

#include "magvis/sample/samples.hpp"
#include "magvis/vision/camera.hpp"
#include "magvis/vision/correlator.hpp"
#include "magvis/vision/pose_prior.hpp"
#include "magvis/vision/reference.hpp"

namespace magvis::vision {

struct AreaFixOptions {
  CorrelationOptions correlation;
  double window_sigma = 3.0;      ///< search: this many σ of the horizontal prior ...
  double window_margin_m = 30.0;  ///< ... plus this margin [m]
  double max_window_m = 2000.0;   ///< decline when the search radius exceeds this [m]
  int max_ortho_px = 256;         ///< the ortho frame's largest side [px]
  double min_valid = 0.3;         ///< decline when less of the ortho frame than this lies in the frame
  double georef_sigma_m = 0.5;    ///< the reference's georeferencing 1σ per axis [m]
  /// The ortho frame's own error, in its pixels: the frame resampled at the
  /// block centres, and the paraboloid's bias between pixels (rendered
  /// frames: NEES(2) 7.7 without it on 30 frames; with 0.06 px, 2.7 on the
  /// 40 frames of VisionPipeline.FixesOverTexturedLandAreAccurateAndConsistent).
  double resampling_sigma_px = 0.06;
  /// The terrain height's 1σ under the footprint [m] (the DEM's, or a flat
  /// terrain's), added to the prior's height variance in the height term.
  double terrain_sigma_m = 1.0;
};

struct AreaFix {
  bool found = false;
  std::string
      reason;       ///< "prior" (a corner ray misses the ground, the window too wide), "footprint", or the correlator's
  PositionFix fix;  ///< horizontal (has_height false), cov_ned_m2's N, E block
  CorrelationResult correlation;
  int step_px = 1;                ///< k above
  Vec2 shift_m = Vec2::Zero();    ///< N, E of the fix from the prior [m]
  double reference_read_s = 0.0;  ///< wall time of reading the reference window [s]
};

/// The fix from one frame. The frame's time is the caller's (fix.t unset).
AreaFix locateByCorrelation(const GrayImage& frame, const Camera& camera, const PosePrior& prior,
                            const ReferenceImagery& reference, const AreaFixOptions& options = {});

}  // namespace magvis::vision
