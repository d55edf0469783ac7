#pragma once
// A recorded magvis-flight file replayed through the session in time order
// (closed loop on the raw IMU): the navigator (lane 0) beside the INS alone
// (the same fixes while they last and the barometer, no magnetometer) and,
// when the truth has the specific force, the CRLB at the truth with the
// measurements the navigator is offered. With `vision`, the flight's camera
// frames are re-rendered from the recorded truth at their exposure times (the
// scenario's renderer and seed: the frames of the simulation) and located with
// the navigator's prior; after the GNSS loss their fixes replace the recorded
// ones, entering the engine `vision_latency_s` after their exposure. The
// recorded fixes enter at their `available` time.
#include <functional>
#include <optional>
#include <string>
#include <utility>

#include "magvis/core/result.hpp"
#include "magvis/session/run_result.hpp"
#include "magvis/vision/fix_estimator.hpp"

namespace magvis::session {

struct FlightRunOptions {
  std::string flight;                                    ///< magvis-flight file
  std::string out;                                       ///< output folder; empty: none
  std::string map, tl, config;                           ///< as FlightSetupArgs
  std::optional<std::pair<double, double>> calibrate_s;  ///< Tolles-Lawson segment [t0, t1] fitted in flight
  double fixes_until_s = -1.0;                           ///< < 0: fixes throughout
  double mag_from_s = 0.0;
  bool no_fixes = false, no_mag = false, no_baro = false;
  bool vision = false;
  /// "base_station": the file's /base_station record (its variation, less its
  /// median) is subtracted from every scalar magnetometer reading, as a
  /// survey removes the temporal variation; empty: none. A reading the record
  /// does not cover (outside it, or a gap of more than 10 s) is an error.
  std::string diurnal;
  double vision_latency_s = -1.0;  ///< exposure to fix in the engine [s]; < 0: the flight scenario's camera.latency_s
  vision::FixOptions vision_options;
  std::function<void(double)> progress;  ///< fraction of the samples done
  std::function<void(const std::string&)> warning;
  /// Asked every 1024 samples read: true ends the replay there and the run
  /// finishes with what was computed (RunResult::complete false). Empty: never.
  std::function<bool()> stop;
};

/// What `magvis run` makes of a file: a magvis-flight file (root attribute
/// format = magvis-flight) or a MagNav.jl/SGL flat flight with an INS
/// solution (io::isFlatInsFlight, tried first). Neither is an error naming
/// the file and what it lacks to be each.
enum class FlightFileKind { kMagvisFlight, kFlatIns };
Result<FlightFileKind> flightFileKind(const std::string& path);

/// Replays the flight through the session. With o.out, the files of an
/// earlier run in it are removed first (clearRunOutputs). Errors: those of
/// setUpFlight and of the reader, and a run that was not stopped in which no
/// IMU sample was fused (every one rejected, e.g. all NaN: its figures would
/// be the initial state's).
Result<RunResult> runFlight(const FlightRunOptions& o);

/// `magvis run`'s printout of a run.
std::string flightText(const RunResult& r);

}  // namespace magvis::session
