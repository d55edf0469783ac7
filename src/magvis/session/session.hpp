#pragma once
// One run of the navigator over a flight, whatever the samples come from
// (ARCHITECTURE.md §1): the session takes the samples of one flight in time
// order — at each time the IMU, then the truth, then the aids, then the
// camera — and routes them to its lanes.
//
// A lane is one engine with its own aiding (LaneSpec): the navigator under
// test, or a reference beside it (the INS alone). Each lane may carry the
// Cramér-Rao bound of its aiding at the truth (engine::Crlb) and writes its
// output folder (RunOutput). The aids follow the schedule (AidSchedule): GNSS
// (the flight's own position fixes) until it is lost, the magnetometer from a
// time on, a Tolles-Lawson calibration segment fitted as it ends (the same fit
// as `magvis calibrate`) and then applied by each magnetic lane's streaming
// compensator; a lane with the vision aid takes the camera's fixes instead of
// the flight's once GNSS is lost.
//
// Evaluation runs on each lane's final solutions (engine::Engine::onFinal,
// the in-order solutions whatever the arrival order of late aids) and final
// aid reports, against the truth held until the final stream reaches it; so
// the figures of a run whose vision fixes arrive 0.3 s late through the
// delayed-measurement path are those of the in-order computation. The CRLB
// recursion follows the same stream: the truth, and every aid sample that
// reached the lane's filter, at their own times. The real-time output
// (onSolution) is evaluated beside it at the same epochs (`live` figures).
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/engine/calibration.hpp"
#include "magvis/engine/crlb.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/session/run_output.hpp"
#include "magvis/session/run_result.hpp"
#include "magvis/session/vision_aid.hpp"

namespace magvis::session {

/// When each aid is in use, in flight time.
struct AidSchedule {
  bool use_mag = true, use_fixes = true, use_baro = true;  ///< overall switches
  /// GNSS (the flight's position fixes) lost after this time; none: never
  /// (a scenario's runner calls Session::loseGnss itself).
  std::optional<Time> gnss_until;
  Time mag_from;               ///< the magnetometer is used from this time on ...
  bool mag_from_loss = false;  ///< ... or from the GNSS loss on
  /// A Tolles-Lawson calibration segment [t0, t1]: its vector samples are
  /// gathered and the fit is applied at the first one at or after t1.
  std::optional<std::pair<Time, Time>> calibration;
  /// Evaluated epochs from this time on (none: from the GNSS loss).
  std::optional<Time> evaluate_from;
  double epoch_s = 1.0;  ///< evaluation epochs: truth samples at multiples of this [s]
};

/// One lane: an engine with its own aiding.
struct LaneSpec {
  /// A lane named `name` (printed) and `key` (JSON), with the aids given.
  static LaneSpec make(std::string name, std::string key, bool mag, bool fixes_after_loss, bool vision, bool crlb,
                       bool ins_reference = false) {
    LaneSpec l;
    l.name = std::move(name);
    l.key = std::move(key);
    l.mag = mag;
    l.fixes_after_loss = fixes_after_loss;
    l.vision = vision;
    l.crlb = crlb;
    l.ins_reference = ins_reference;
    return l;
  }
  std::string name;               ///< as printed ("mag + vision")
  std::string key;                ///< as in the JSON ("mag_vision")
  bool mag = true;                ///< uses the magnetometer when the schedule does
  bool fixes_after_loss = false;  ///< keeps position fixes after the GNSS loss
  bool vision = false;            ///< after the loss its fixes are the camera's (needs a VisionAid)
  bool crlb = true;               ///< carries the CRLB of its aiding
  bool ins_reference = false;     ///< the INS alone: its error goes into every lane's errors.csv
  std::string out_dir;            ///< output folder; empty: none
  std::size_t h5_every = 1;       ///< every n-th final solution into solution.h5 ...
  std::size_t csv_every = 10;     ///< ... and every n-th of those into solution.csv
};

struct SessionOptions {
  ins::NavState start;
  engine::EngineOptions engine;
  std::shared_ptr<const mag::MapStack> maps;
  std::shared_ptr<const mag::MainField> field;
  std::vector<LaneSpec> lanes;
  AidSchedule schedule;
  /// Tolles-Lawson coefficients set from the start (a --tl file); the
  /// calibration segment replaces them when it ends.
  struct Compensation {
    mag::TlModel model;
    VecX coef;
    Time period;
    bool use_scalar_as_bt = false;
    double level_nT = 0.0;  ///< the compensated scalar's level over the map: the magnetometer bias to start from
  };
  std::optional<Compensation> compensation;
  /// The fit options of the calibration segment (schedule.calibration or
  /// setCalibrating); the magnetometer's rate is band.fs_Hz.
  mag::TlFitOptions calibration_fit;
  double year = 2026.5;  ///< decimal year (main field of the calibration's level)
  /// Over water: a predicate on the truth (epochs there are counted apart).
  std::function<bool(const TruthSample&)> over_water;
};

class Session {
 public:
  /// `vision`: the camera aid of the lanes with LaneSpec::vision (may be null
  /// when none has it).
  static Result<std::unique_ptr<Session>> create(SessionOptions o, std::unique_ptr<VisionAid> vision = nullptr);
  ~Session();

  // The samples of one time, in this order: imu, truth, aids, camera.
  Result<void> imu(const ImuSample& s);
  void truth(const TruthSample& t);
  void baro(const BaroSample& b);
  void scalarMag(const ScalarMagSample& s);
  Result<void> vectorMag(const VectorMagSample& v);
  /// A position fix of the flight (GNSS or its stand-in), stamped at the time
  /// it refers to; it enters the engines when the flight reaches its
  /// `available` time (the delayed-measurement path), or at once when that is
  /// not later than t or the engines keep no history.
  void fix(const PositionFix& f);
  /// A camera exposure; `truth` when known (a simulated camera renders from it).
  void camera(const CameraFrameInfo& f, const std::optional<ins::NavState>& truth);

  /// GNSS lost at t (the scenario runners; schedule.gnss_until does it by time).
  void loseGnss(Time t);
  /// Vector samples go into the calibration while on; setCalibrating(false)
  /// after it has been on fits and applies it.
  Result<void> setCalibrating(bool on, Time t);
  bool lost() const { return lost_; }

  /// Ends the run: the pending vision fixes, the engines' final solutions,
  /// the output files; the figures of every lane.
  Result<RunResult> finish();
  const engine::Engine& engine(std::size_t lane) const;

 private:
  struct Lane;
  explicit Session(SessionOptions o);
  void advance(Time t);
  void applyAids();
  Result<void> fitCalibration();
  void collectVision(Time now);
  /// The flight fixes available at `now`.
  void releaseFixes(Time now);
  void deliverFix(const PositionFix& f);
  /// Before a switch of the aids or of the compensation (which finalizes the
  /// engines' history): every fix still on its way — the flight's and the
  /// camera's — is taken now, so that a switch never turns a fix exposed
  /// before it into an out-of-horizon one, and the final solutions do not
  /// depend on the latencies.
  void settle();
  /// The INS alone's horizontal error at epoch t (NaN: none).
  double insError(Time t) const;

  SessionOptions o_;
  std::vector<std::unique_ptr<Lane>> lanes_;
  std::unique_ptr<VisionAid> vision_;
  std::optional<engine::InFlightCalibration> calibration_;
  bool calibrating_ = false, lost_ = false, mag_on_ = false;
  Time loss_t_;
  double last_scalar_nT_ = 0.0;
  std::optional<TlFitSummary> fit_;
  std::deque<std::pair<Time, double>> ins_errors_;  ///< (epoch, the INS alone's horizontal error)
  std::size_t ins_lane_ = static_cast<std::size_t>(-1);
  std::uint64_t recorded_fixes_not_used_ = 0;
  std::deque<PositionFix> pending_fixes_;  ///< flight fixes before their available time
  /// The calibration segment's magnetometer pairs, fitted with the first
  /// lane's final positions at their times (recorded while the fit is due).
  struct CalibrationSample {
    Time t;
    Vec3 B_b_nT;
    double scalar_nT = 0.0;
  };
  std::vector<CalibrationSample> calib_samples_;
  std::vector<std::pair<Time, geo::Lla>> calib_positions_;
  Time last_t_;
};

}  // namespace magvis::session
