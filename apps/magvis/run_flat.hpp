#pragma once
// `magvis run` on a MagNav.jl / SGL flat flight that has only an INS output:
// open loop, with magvis's error-state filter through the engine (mode
// "open") or with MagNav.jl's 18-state filter in its own update order (mode
// "magnav", MagnavCompat).
#include <string>

namespace magvis::app {

struct FlatRunOptions {
  std::string flight, out, map;
  std::string mode = "open";  ///< "open" or "magnav"
  std::string mag = "mag_1_c";
  std::string core = "auto";  ///< "auto" (the `igrf` dataset if present, else WMM), "wmm", "none", or a dataset
  std::string diurnal;        ///< dataset to subtract, or empty
  std::string imu_grade;      ///< empty: the config's, else navigation
  std::string config;         ///< filter configuration YAML (io/filter_config.hpp), or empty
  double year = -1.0;         ///< decimal year for the WMM (needed when the core field is computed)
  double mag_noise_nT = -1.0;  ///< < 0: the navigator's default (open), MagNav.jl's 1 nT (magnav)
  bool no_mag = false, no_baro = false;
};

void runFlat(const FlatRunOptions& o);

}  // namespace magvis::app
