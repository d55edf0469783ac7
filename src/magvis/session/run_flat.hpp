#pragma once
// A MagNav.jl / SGL flat flight (`magvis run` on one) that has only an INS output:
// open loop, with magvis's error-state filter through the engine (mode
// "open") or with MagNav.jl's 18-state filter in its own update order (mode
// "magnav", MagnavCompat).
#include <functional>
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/session/run_result.hpp"

namespace magvis::session {

struct FlatRunOptions {
  std::string flight, out, map;
  std::string mode = "open";  ///< "open" or "magnav"
  std::string mag = "mag_1_c";
  std::string core = "auto";   ///< "auto" (the `igrf` dataset if present, else WMM), "wmm", "none", or a dataset
  std::string diurnal;         ///< dataset to subtract, or empty
  std::string imu_grade;       ///< empty: the config's, else navigation
  std::string config;          ///< filter configuration YAML (io/filter_config.hpp), or empty
  double year = -1.0;          ///< decimal year for the WMM (needed when the core field is computed)
  double mag_noise_nT = -1.0;  ///< < 0: the navigator's default (open), MagNav.jl's 1 nT (magnav)
  bool no_mag = false, no_baro = false;
  std::function<void(double)> progress;  ///< fraction of the rows done
  /// Asked every 1024 rows: true ends the run there with what was computed
  /// (RunResult::complete false). Empty: never.
  std::function<bool()> stop;
};

/// Navigates the flight; lanes[0] is the filter, lanes[1] the recorded INS
/// alone (its horizontal errors only). The files of an earlier run in o.out
/// are removed first (clearRunOutputs). A run that was not stopped in which no
/// INS row was fused is an error.
Result<RunResult> runFlatFlight(const FlatRunOptions& o);
/// `magvis run`'s printout of it.
std::string flatText(const RunResult& r);

}  // namespace magvis::session
