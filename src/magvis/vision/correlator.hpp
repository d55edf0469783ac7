#pragma once
// Area correlation of a frame against a reference window in a representation
// that survives a change of season, light and sensor (the scene matching of
// DSMAC-type correlators; docs/vision.md): each image becomes the field of
// its intensity gradients' orientation, doubled, z = (g_x + i g_y)² / (|g| + ε)
// (after a Gaussian blur of blur_sigma_px). Doubling the angle makes a
// gradient and its reverse the same (an edge that is dark on the left in one
// epoch and bright in the other still matches: contrast-invariant), and the
// weight |g|²/(|g| + ε) lets the strong, lasting edges (parcel boundaries,
// roads, buildings) outweigh the weak texture inside parcels.
//
// The score at an offset d of the frame inside the window is the normalized
// correlation of the two fields,
//   s(d) = Re Σ_x z_w(x + d) conj(z_f(x)) / √(Σ_x |z_w(x + d)|² · Σ_x |z_f(x)|²),
// in [−1, 1], computed for every offset at which the frame lies inside the
// window by FFT (the numerator a complex cross-correlation, the window's
// energy under the frame another). Its highest peak is refined to a
// fraction of a pixel by a paraboloid through the 3 × 3 scores around it.
//
// Gates (found = false with a reason): a peak on the edge of the offsets
// searched ("edge": the true place may lie outside); a peak of min_peak or
// more with a second peak (the highest other local maximum two or more
// pixels away) at more than max_second_ratio of it ("repeated": rows of a
// crop, a grid of streets, texture periodic near the sample distance); a
// peak below min_peak or a peak-to-sidelobe ratio (the peak over the mean
// and σ of the scores outside the box) below min_psr ("flat": no place
// stands out, featureless or changed ground); and, at a peak that passes
// them, a share of the frame under min_structure where both images have a
// gradient of at least ε ("unstructured": a frame mostly of forest, water
// or cloud).
//
// Covariance of the offset: the paraboloid's curvature H (per px²), the
// peak's score ρ and the frame's independent samples N (its pixels over the
// blur's area 4πσ²), as for a normalized cross-correlation's peak:
//   Σ = κ (1 − ρ²) / (ρ N) (−H)⁻¹,
// κ = 0.6 measured on frames of another epoch with 25 grey levels of noise
// (tests/vision/correlator_test.cpp: NEES(2) 1.15 over 60 frames with κ = 1;
// 1.30 at 12 and 1.03 at 40 grey levels).
#include <string>

#include "magvis/core/eigen.hpp"
#include "magvis/vision/image.hpp"

namespace magvis::vision {

struct CorrelationOptions {
  double blur_sigma_px = 1.0;  ///< Gaussian blur before the gradients [px]
  double epsilon = 4.0;        ///< ε of the weight, in grey levels per pixel
  /// Gates. Rendered frames (tests/sim/vision_pipeline_test.cpp): at the
  /// true place, of another epoch, peaks 0.67 … 0.92 and peak-to-sidelobe
  /// ratios 6.5 … 7.9 (where a gate of 8 was first tried); at 200 wrong
  /// places, peaks at most 0.37.
  double min_psr = 5.0;           ///< peak-to-sidelobe ratio gate
  double min_peak = 0.45;         ///< the peak's score gate
  double max_second_ratio = 0.8;  ///< second peak / first peak gate
  /// The share of the frame with a gradient of at least ε in both images
  /// at the peak ("unstructured" below it: a frame mostly of forest, water
  /// or cloud, whose few structured pixels are not a place). Over the
  /// default hour in the reference's own epoch: frames with less than 10 %
  /// textured land at most 0.062, frames over land at least 0.09.
  double min_structure = 0.08;
  int exclusion_px = 5;           ///< half-size of the box around the peak left out of the sidelobe (PSR)
  double covariance_scale = 0.6;  ///< κ above
};

struct CorrelationResult {
  bool found = false;
  std::string reason;             ///< why not found: "flat", "repeated", "edge", "unstructured", "size"
  Vec2 offset_px = Vec2::Zero();  ///< (column, row) of the frame's origin in the window
  Mat2 cov_px2 = Mat2::Zero();    ///< its covariance [px²] (column, row)
  double peak = 0.0;              ///< s at the peak
  double psr = 0.0;               ///< peak-to-sidelobe ratio
  double second_ratio = 0.0;      ///< the second peak over the first
  double structure = 0.0;         ///< the share of structured pixels at the peak (min_structure)
};

/// The frame's place inside the window (both the same sample distance; the
/// frame smaller than the window on both axes). `frame_valid` (the frame's
/// size, nonzero = valid), when given, leaves the other pixels out, and the
/// field within its stencils' reach of them (an orthorectified frame's
/// corners outside the footprint). Errors are results with found = false
/// ("size": a frame not inside the window, under 8 × 8 px, a mask of another
/// size, or fewer than 64 pixels left).
CorrelationResult correlateOrientation(const GrayImage& window, const GrayImage& frame,
                                       const CorrelationOptions& options = {}, const GrayImage* frame_valid = nullptr);

}  // namespace magvis::vision
