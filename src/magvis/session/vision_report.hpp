#pragma once
// The per-run `vision` figures (OUT/summary.json): frames, fixes accepted and
// rejected by reason, availability by what the frame sees, fix errors against
// the truth and processing-time percentiles. Shared by the commands that run
// the vision aid (VisionAid).
#include <array>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "magvis/core/partial_file.hpp"
#include "magvis/core/result.hpp"
#include "magvis/engine/navigator.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/vision/fix_estimator.hpp"

namespace magvis::session {

/// What a frame sees, as far as known (the simulator knows; a recorded
/// flight may not: then only the outcome and timing are counted).
struct FrameScene {
  bool known = false;
  double agl_m = 0.0;
  double land_fraction = 0.0;  ///< textured ground in the reference (fields, roads, towns)
  double cloud_fraction = 0.0;
  double render_s = -1.0;  ///< time the simulator took to render it [s] (< 0: not rendered)
};

/// OUT/vision.csv: one row per frame — `t_s outcome accepted lat_deg lon_deg
/// agl_m land_fraction cloud_fraction features window_landmarks matches
/// inliers rms_px tilt_deg err_n_m err_e_m err_d_m sigma_n_m sigma_e_m
/// sigma_d_m processing_ms method pnp correlation corr_peak corr_psr
/// corr_second corr_structure` (method: whose fix was accepted, none, pnp or correlation;
/// pnp, correlation: each matcher's own outcome, not_tried when it did not
/// run; err_d_m and sigma_d_m NaN for a horizontal fix): `accepted` 1, 0 (rejected after image work) or
/// −1 (declined on the prior alone), the prior position at the exposure
/// (where the frame was taken, as the filter saw it), errors against the
/// truth (NaN when unknown or not accepted).
class VisionLog {
 public:
  /// Written under `<path>.partial` until finish() (core/partial_file.hpp).
  Result<void> open(const std::string& path);
  void add(Time t, const vision::FixResult& r, const FrameScene& scene, const geo::Lla* truth, const geo::Lla& prior);
  bool isOpen() const { return out_.isOpen(); }
  /// Closes the file and renames it to its path (nothing when none is open).
  Result<void> finish();

 private:
  PartialOfstream out_;
};

class VisionStats {
 public:
  /// Frames "over textured land" see at least this share of it, "featureless"
  /// ones (water, forest, cloud) less than featureless_max; the band of camera
  /// heights over the terrain the accuracy figures cover is 300-1000 m with 5 %
  /// either side (a survey flown at 300 m holds its camera at 299.5 m ± a few).
  double land_min = 0.9, featureless_max = 0.1, band_lo_m = 285.0, band_hi_m = 1050.0;

  /// One processed frame; `truth` is the true aircraft position (nullptr: unknown).
  void add(const vision::FixResult& r, const FrameScene& scene, const geo::Lla* truth);
  /// The engine's verdict on an accepted fix: fused, or rejected by its gate.
  void engineOutcome(bool fused) { ++(fused ? fused_ : filter_rejected_); }
  /// An accepted fix not offered to the filter (e.g. GNSS still available).
  void notOffered() { ++not_offered_; }

  std::uint64_t frames() const { return frames_; }
  std::uint64_t accepted() const { return outcomes_[0]; }
  std::uint64_t count(vision::FixOutcome o) const { return outcomes_[static_cast<std::size_t>(o)]; }
  /// Over textured land inside the height band: frames and fixes accepted.
  std::uint64_t landFrames() const { return land_frames_; }
  std::uint64_t landAccepted() const { return land_accepted_; }
  std::uint64_t featurelessFrames() const { return featureless_frames_; }
  std::uint64_t featurelessAccepted() const { return featureless_accepted_; }
  std::uint64_t fused() const { return fused_; }
  /// Accepted fixes against the truth, inside the height band: per-axis RMS
  /// horizontal error (√((ΣδN² + ΣδE²)/2n)), DRMS, largest, and mean NEES(3).
  double sigmaH() const;
  double drms() const;
  double maxH() const { return max_h_; }
  double meanNees() const;   ///< NEES(3) over the 3-D fixes (PnP's)
  double meanNees2() const;  ///< NEES(2) of the horizontal error over every fix
  std::uint64_t errorCount() const { return n_err_; }
  /// Wrong fixes: horizontal error over wrong_m or over wrong_sigma σ (√NEES(2)).
  std::uint64_t wrong() const { return wrong_; }
  double wrong_m = 30.0, wrong_sigma = 5.0;
  std::uint64_t byMethod(vision::FixMethod m) const { return methods_[static_cast<std::size_t>(m)]; }
  std::uint64_t pnpCount(vision::FixOutcome o) const { return pnp_outcomes_[static_cast<std::size_t>(o)]; }
  std::uint64_t corrCount(vision::FixOutcome o) const { return corr_outcomes_[static_cast<std::size_t>(o)]; }
  /// Percentile p (0..100) of the processing time [s].
  double processingPercentile(double p) const;

  /// The `vision` object of summary.json.
  nlohmann::ordered_json json() const;
  /// A short table (three lines).
  std::string text() const;

 private:
  static constexpr std::size_t kOutcomes = static_cast<std::size_t>(vision::FixOutcome::kCount);
  std::uint64_t frames_ = 0;
  std::array<std::uint64_t, kOutcomes> outcomes_{}, pnp_outcomes_{}, corr_outcomes_{};
  std::array<std::uint64_t, 3> methods_{};
  std::uint64_t land_frames_ = 0, land_accepted_ = 0, featureless_frames_ = 0, featureless_accepted_ = 0;
  std::uint64_t fused_ = 0, filter_rejected_ = 0, not_offered_ = 0;
  double sum_n2_ = 0.0, sum_e2_ = 0.0, max_h_ = 0.0, sum_nees_ = 0.0, sum_nees2_ = 0.0;
  std::uint64_t n_err_ = 0, n_err3_ = 0, wrong_ = 0;
  std::uint64_t out_fixes_ = 0, out_wrong_ = 0;  ///< accepted fixes outside the height band
  double out_max_h_ = 0.0;
  std::vector<double> processing_s_, render_s_;
};

}  // namespace magvis::session
