#pragma once
// A scenario flown by the simulator and navigated as it is flown
// (ARCHITECTURE.md §8): one pass of the simulator feeds three lanes in time
// order —
//   mag + vision  magnetometer map matching and the camera's fixes (every
//                 frame rendered from the truth and located by the vision
//                 pipeline on its worker thread, the fix pushed camera.latency_s
//                 (0.3 s) after its exposure through the engine's
//                 delayed-measurement path); with
//                 fixes = stand-in (or a scenario without a camera) the
//                 simulator's position fixes stand in for vision ("mag + fixes");
//   mag only      magnetometer map matching only;
//   INS only      no aiding once GNSS is lost (coasting on its last estimates).
// Before GNSS is lost (take-off, climb, calibration box) all three have the
// position fixes as GNSS and the barometer; the simulator's fixes, too, enter
// at their `available` time (position_fix.latency_s after the time they refer
// to). The Tolles-Lawson coefficients
// are fitted on the calibration box as it ends and applied by the streaming
// compensator to every later sample; GNSS is lost as the box ends.
#include <cstdint>
#include <functional>
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/session/run_result.hpp"
#include "magvis/sim/scenario.hpp"
#include "magvis/vision/fix_estimator.hpp"

namespace magvis::session {

enum class Fixes { kAuto, kVision, kStandIn };

struct ScenarioRunOptions {
  std::string out;             ///< output folder (lane 0 in it, mag only in out/mag_only/); empty: none
  double mag_noise_nT = -1.0;  ///< the filter's magnetometer 1σ; < 0: the navigator's default
  Fixes fixes = Fixes::kAuto;  ///< auto: vision when the scenario has a camera
  /// Exposure to fix in the engine [s]; < 0: the scenario's camera.latency_s.
  double vision_latency_s = -1.0;
  vision::FixOptions vision;
  std::function<void(double)> progress;  ///< fraction of the flight done
  std::function<void(const std::string&)> warning;
  /// Asked as the flight is flown (sim::simulate): true ends it there and the
  /// run finishes with what was computed (RunResult::complete false; no more
  /// Monte Carlo runs). Empty: never.
  std::function<bool()> stop;
};

/// Flies and navigates the scenario once. With o.out, the files of an
/// earlier run in it (and in its mag_only/) are removed first
/// (clearRunOutputs).
Result<RunResult> runScenario(const sim::Scenario& s, const ScenarioRunOptions& o);

/// The scenario flown with `runs` seeds (s.seed, s.seed + 1, …), the first
/// writing o.out; `each` is called after every run. A run stopped by o.stop
/// ends the series (MonteCarloResult::complete false); it is kept in the
/// statistics only when it is the first.
Result<MonteCarloResult> monteCarlo(const sim::Scenario& s, const ScenarioRunOptions& o, int runs,
                                    const std::function<void(const RunResult&)>& each = {});

/// The demo's printout of one run: the table, the calibration, the accounting.
std::string scenarioText(const RunResult& r);

}  // namespace magvis::session
