#pragma once
// The engine set up for a magvis-flight file, shared by runFlight (`magvis
// run`, which replays the file) and `magvis serve` (which takes the same
// file's samples live): the anomaly map (the file's or --map) continued to the flight's
// heights, the main field of its scenario, the filter options (the scenario's
// IMU grade, a --config), the initial state (the truth at its start) and the
// Tolles-Lawson coefficients (--tl). Both build their engine from it, so a
// live run of a file can be compared bit for bit with its offline run.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/config/tl_coefficients.hpp"
#include "magvis/mag/main_field.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/mag/map_stack.hpp"
#include "magvis/sim/scenario.hpp"

namespace magvis::session {

struct FlightSetupArgs {
  std::string flight;  ///< magvis-flight file
  std::string map;     ///< anomaly map; empty: the file's /map
  std::string config;  ///< filter configuration (YAML); empty: none
  std::string tl;      ///< Tolles-Lawson coefficient file; empty: none
  /// The IMU rate [Hz] gaps and the history are judged against; 0: the
  /// scenario's trajectory.rate_Hz (never the first two samples' spacing, which
  /// a gap at the start would distort).
  double imu_rate_Hz = 0.0;
};

struct FlightSetup {
  io::FlightHeader flight;      ///< the flight file's header (its samples are streamed: io::FlightReader)
  sim::Scenario scenario;       ///< the effective scenario the file carries
  std::optional<mag::Map> map;  ///< always set by setUpFlight
  std::string map_source;
  std::shared_ptr<const mag::MapStack> maps;
  std::shared_ptr<const mag::MainField> field;
  std::string field_warning;  ///< from the main-field loader (empty: none)
  engine::EngineOptions options;
  ins::NavState start;
  Time mag_period;  ///< the scalar magnetometer's period
  std::optional<config::TlCoefficientFile> tl;
  std::string tl_source = "none (the scalar is taken as compensated)";

  /// A new engine on this setup, with the compensation applied.
  Result<std::unique_ptr<engine::Engine>> makeEngine() const;
};

/// The map stack a run navigates on: 100 m levels from the map's altitude to
/// 200 m above `max_alt_m`. Refused first when beyond the budget of
/// checkMapStackCost (session/map_stack_cost.hpp), `what` (default "the
/// highest height H m") naming the height in the error. Masked or NaN cells
/// stay masked at every level (ContinuationOptions::fill_masked): the
/// magnetometer update is skipped there and counted off the map.
Result<mag::MapStack> mapStackFor(const mag::Map& map, double max_alt_m, const std::string& what = "");

/// Reads and checks everything; errors name the file and what is wrong: among
/// them IMU rows that run backwards (the last before the first) and an
/// initial state (the first /truth row) that is not one (a latitude within
/// ±90° off the poles, a longitude within ±360°, a height of -10 .. 100 km, a
/// finite velocity up to 10 km/s, a unit quaternion within 1e-6).
Result<FlightSetup> setUpFlight(const FlightSetupArgs& a);

/// The setup without a flight file, for live input: the initial state given
/// by hand (its time is the first IMU sample's start, set by the caller), the
/// map, the WMM, an IMU grade and the sensors' nominal rates.
struct LiveSetupArgs {
  std::string map;               ///< anomaly map (required)
  std::string config, tl;        ///< as FlightSetupArgs
  std::vector<double> start;     ///< latitude [deg], longitude [deg], height [m]
  std::vector<double> velocity;  ///< north, east, down [m/s] (empty: at rest)
  std::vector<double> attitude;  ///< roll, pitch, yaw [deg] (empty: level, north)
  std::string imu_grade = "navigation";
  double imu_rate_Hz = 400.0;   ///< nominal IMU rate (gaps are judged against it)
  double mag_rate_Hz = 10.0;    ///< scalar magnetometer rate (the compensation's)
  double year = 2026.5;         ///< decimal year for the main field
  double max_alt_m = 0.0;       ///< highest flight height for the map's continuation (0: start + 3000 m)
  mag::MainFieldOptions field;  ///< the main field model
};
Result<FlightSetup> setUpLive(const LiveSetupArgs& a);

}  // namespace magvis::session
