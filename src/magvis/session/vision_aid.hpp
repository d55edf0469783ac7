#pragma once
// The vision aid of a run: camera frames from a FrameSource are located by the
// vision pipeline (vision::FixEstimator on a vision::FixWorker thread) with the
// navigator's prior at their exposure time, and each accepted fix enters the
// engine through its delayed-measurement path, stamped at the exposure and
// pushed when it becomes available, `latency_s` later in flight time
// (ARCHITECTURE.md §4, §5). The latency is deterministic, so a run is
// reproducible whatever the worker's speed: the session waits for a frame's
// result only when the flight reaches its availability, and meanwhile the
// worker renders and matches while the navigation goes on.
#include <cstdint>
#include <deque>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/ins/strapdown.hpp"
#include "magvis/session/vision_report.hpp"
#include "magvis/vision/fix_worker.hpp"
#include "magvis/vision/landmarks.hpp"

namespace magvis::sim {
class FrameRenderer;
}

namespace magvis::session {

/// One camera frame's image and what is known of its scene.
struct Frame {
  vision::GrayImage image;
  FrameScene scene;
};

/// Where camera frames come from. frame() is called on the worker's thread.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// The frame `info.seq` exposed at `info.t`; `truth` is the true state at
  /// the exposure when known (a simulated camera renders from it).
  virtual Result<Frame> frame(const CameraFrameInfo& info, const std::optional<ins::NavState>& truth) const = 0;
};

/// The simulator's camera: every frame rendered from the truth.
class RenderedFrames : public FrameSource {
 public:
  explicit RenderedFrames(std::shared_ptr<const sim::FrameRenderer> renderer) : renderer_(std::move(renderer)) {}
  Result<Frame> frame(const CameraFrameInfo& info, const std::optional<ins::NavState>& truth) const override;

 private:
  std::shared_ptr<const sim::FrameRenderer> renderer_;
};

/// A folder of image files (PNG, JPEG, TIFF) listed in its `frames.csv`:
/// a header `t_s,file`, then one row per frame (exposure time [s], file name
/// relative to the folder). The frame of exposure t is the row with that
/// time (to the nanosecond).
class FrameFolder : public FrameSource {
 public:
  static Result<std::unique_ptr<FrameFolder>> open(const std::string& dir);
  Result<Frame> frame(const CameraFrameInfo& info, const std::optional<ins::NavState>& truth) const override;
  /// Exposure times of the listed frames, in order.
  const std::vector<Time>& times() const { return times_; }

 private:
  std::string dir_;
  std::vector<Time> times_;
  std::vector<std::string> files_;
};

/// PositionFix::source of the vision fixes (vision::FixEstimator's).
constexpr std::uint32_t kVisionFixSource = 2;

/// The covariance a vision fix is fused with. Fixes a few tens of metres
/// apart see the same georeferencing error of the reference (one block of a
/// mosaic), which a filter fusing them as independent would average away:
/// after n fixes its 1σ would be σ_g/√n for an error that stays σ_g. So each
/// fix offered to the engine carries its horizontal georeferencing variance
/// σ_g² (`sigma_m`, already in `cov` once) n times, n = L / d the fixes
/// within the error's length L (`length_m`) at the spacing d since the
/// previous fix (1 ≤ n ≤ 100): n fixes with a common error b and their own
/// errors w then give σ_b² + σ_w²/n, as they should. L = 0 or σ_g = 0, or
/// d ≥ L: `cov` unchanged. (The fix's own covariance, in vision.csv and
/// summary.json, is the estimator's.)
Mat3 fusedFixCovariance(const Mat3& cov, double spacing_m, double length_m, double sigma_m);

struct VisionAidOptions {
  vision::FixOptions fix;
  /// Flight time from a frame's exposure until its fix is pushed to the engine [s].
  double latency_s = 0.3;
  std::string log_path;  ///< vision.csv; empty: none
};

class VisionAid {
 public:
  /// `camera`: the camera model; `landmarks`: the reference imagery's.
  static Result<std::unique_ptr<VisionAid>> create(std::shared_ptr<const FrameSource> frames,
                                                   const vision::Camera& camera,
                                                   std::shared_ptr<const vision::LandmarkStore> landmarks,
                                                   const VisionAidOptions& o);
  ~VisionAid();

  /// Queues a frame on the worker with the prior at its exposure; `offer`:
  /// its fix will be offered to the engine (false: scored only, e.g. while
  /// GNSS is in use).
  void expose(const CameraFrameInfo& f, const std::optional<ins::NavState>& truth, const vision::PosePrior& prior,
              bool offer);
  /// One located frame, scored; `fix` is set when it is to be pushed.
  struct Ready {
    vision::FixResult result;
    bool offer = false;
  };
  /// The frames whose fix is available at `now` (exposure + latency ≤ now),
  /// in exposure order; waits for the worker when one is not done yet.
  std::vector<Ready> collect(Time now);
  /// Every frame still queued.
  std::vector<Ready> drain();

  /// The engine's verdict on an offered fix.
  void engineOutcome(bool fused) { stats_.engineOutcome(fused); }
  const VisionStats& stats() const { return stats_; }
  std::size_t landmarkTiles() const { return landmarks_->tilesBuilt(); }
  const VisionAidOptions& options() const { return o_; }
  /// The first frame source error (a frame that could not be read), if any.
  const std::string& frameError() const { return frame_error_; }
  /// Closes vision.csv and renames it to its name (nothing without one).
  Result<void> finishLog() { return log_.finish(); }

 private:
  VisionAid() = default;
  struct Pending {
    Time available;
    Time exposure;
    bool offer = false;
    std::optional<geo::Lla> truth;
    geo::Lla prior;
    std::shared_ptr<Frame> frame;  ///< filled on the worker thread
    std::shared_ptr<std::string> error;
    std::future<vision::FixResult> result;
  };
  Ready score(Pending& p);
  void shareGeoreferenceError(PositionFix& fix);

  VisionAidOptions o_;
  std::shared_ptr<const FrameSource> frames_;
  std::shared_ptr<const vision::LandmarkStore> landmarks_;
  std::unique_ptr<vision::FixWorker> worker_;
  std::deque<Pending> pending_;
  VisionStats stats_;
  VisionLog log_;
  std::string frame_error_;
  std::optional<geo::Lla> last_offered_;  ///< the previous fix offered to the engine
};

/// The navigator's belief as the vision prior: position and attitude with
/// their covariance blocks.
vision::PosePrior priorOf(const engine::Navigator& nav);

}  // namespace magvis::session
