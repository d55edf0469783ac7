#pragma once
// A simulated flight written to files (`magvis simulate`) as library calls:
// the scenario's world (its anomaly map, read or synthesized, the main field,
// the route, terrain and camera), then the flight with every sensor stream,
// the truth, the map and the effective scenario in one magvis-flight file (and
// optionally the MagNav.jl flat layout). The same scenario and seed give a
// bit-identical file. Nothing here prints or exits.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/sim/flight_simulator.hpp"
#include "magvis/sim/scenario.hpp"

namespace magvis::session {

struct SimulationSetup {
  sim::Scenario scenario;
  std::string name;                           ///< the scenario in messages (its file)
  std::optional<mag::Map> map;                ///< always set by setUpSimulation
  std::string map_source;                     ///< the map file, or "synthetic (seed N)"
  std::string field_warning;                  ///< from the main-field loader (empty: none)
  std::optional<sim::SimulationWorld> world;  ///< always set by setUpSimulation
};

/// Reads or synthesizes the map, loads the main field and builds the world;
/// errors are prefixed with `name` and what failed (map:, main_field:).
Result<SimulationSetup> setUpSimulation(const sim::Scenario& s, const std::string& name);

struct SimulationFiles {
  std::string flight;  ///< magvis-flight file to write (.h5)
  std::string magnav;  ///< MagNav.jl flat layout too (one row per magnetometer sample); empty: no
};

struct SimulationReport {
  std::string scenario_file, scenario_name;
  std::uint64_t seed = 0;
  sim::SimulationSummary summary;
  std::size_t legs = 0;
  double route_length_m = 0.0;
  double wall_s = 0.0;  ///< time the simulation took
  std::string map_source, field_name;
  bool dipole_fallback = false;
  std::vector<std::string> item_types;  ///< of the plan items, in order (item_spans_s's)
  SimulationFiles files;
  /// false: stopped before the end of the flight (summary.stopped): `written`
  /// holds `<file>.partial`, valid files of the flight so far with the root
  /// attributes complete = 0 and interrupted (the flight file), and any
  /// earlier file under the final name is left as it was.
  bool complete = true;
  SimulationFiles written;  ///< the files as written (the names in `files`, or their partial names)
};

/// Simulates the flight into the files (each under `<name>.partial` until it
/// is complete, then renamed: core/partial_file.hpp); `progress` is called
/// with the fraction done; `stop` (sim::simulate's) ends the flight early and
/// leaves the files under their partial names, `interrupted` saying why in
/// the flight file.
Result<SimulationReport> simulateToFiles(const SimulationSetup& setup, const SimulationFiles& files,
                                         const std::function<void(double)>& progress = {},
                                         const std::function<bool()>& stop = {},
                                         const std::function<std::string()>& interrupted = {});
/// The printout: the scenario, the flight, the sample counts, the plan items' spans, the files.
std::string text(const SimulationReport& r);

}  // namespace magvis::session
