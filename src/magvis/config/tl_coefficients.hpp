#pragma once
// Versioned Tolles-Lawson coefficient file (YAML), written by `magvis
// calibrate` and read by `magvis compensate` and the engine. Layout (version 1):
//
//   format: magvis-tolles-lawson
//   version: 1
//   created_utc: 2026-12-12T14:30:00Z
//   source: {file: flight.h5, segment_s: [t0, t1]}
//   sensors: {vector: flux_a, scalar: mag_1_uc, total_field: vector}   # or scalar (modified TL)
//   model: {terms: [permanent, induced, eddy], derivative: central, bt_scale_nT: 50000, rate_Hz: 10}
//   fit: {lambda: 0.025, band_Hz: [0.1, 0.9], poles: 4, trim_samples: 20, samples: …,
//         samples_fitted: …, condition_number: …, condition_number_excited: …,
//         residual_std_nT: …, std_before_nT: …,
//         std_after_nT: …, improvement_ratio: …}
//   coefficients:            # in column order, 17 significant digits
//     - {column: Bx_hat, value: …}
//   level: {offset_nT: …, samples: …, map: …}   # optional
//
// The level is the constant the compensated scalar keeps over the anomaly
// map: the median over the segment of compensated − main field − map (the
// band-passed fit cannot see a constant). `magvis calibrate` measures it when
// the flight has positions and a map; the engine starts its magnetometer bias
// from it. A file without it starts the bias at 0.
//
// Derivatives are per sample (not per second), so the coefficients belong to
// `model.rate_Hz`; applying them at another rate is refused by the reader's
// users. Every key is required except `source` and `level`; unknown keys are errors. The
// reader is the schema engine's (schema.hpp): every problem of a file is
// reported together, one a line, each naming the file, the key path and the value.
#include <cstdint>
#include <optional>
#include <string>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"
#include "magvis/mag/tolles_lawson.hpp"

namespace magvis::config {

/// The compensated scalar's constant offset over the map (see the layout above).
struct TlLevel {
  double offset_nT = 0.0;     ///< median of compensated − main field − map [nT]
  std::uint64_t samples = 0;  ///< segment samples on the map it is the median of
  std::string map;            ///< the map it was measured against
};

struct TlCoefficientFile {
  int version = 1;
  std::string created_utc;       ///< ISO 8601 UTC time of the fit
  std::string source_file;       ///< flight file the fit came from
  double segment_start_s = 0.0;  ///< fitted segment [s, flight time]
  double segment_end_s = 0.0;
  std::string vector_sensor = "flux_a";    ///< fluxgate name (datasets <name>_x/_y/_z)
  std::string scalar_sensor = "mag_1_uc";  ///< scalar magnetometer dataset
  bool use_scalar_as_bt = false;           ///< total field from the scalar (modified TL)
  mag::TlModel model;
  double rate_Hz = 10.0;         ///< data rate the coefficients belong to [Hz]
  double lambda = 0.0;           ///< ridge parameter used
  mag::BandOptions band;         ///< band-pass used (fs_Hz = rate_Hz)
  int trim = 0;                  ///< samples trimmed at each end
  mag::TlFit fit;                ///< statistics (fit.coef holds the coefficients)
  std::optional<TlLevel> level;  ///< the level over the map, when measured
};

/// Writes `c` (17 significant digits: the round trip is exact). Refuses a
/// coefficient count other than the terms' column count.
Result<void> writeTlCoefficients(const std::string& path, const TlCoefficientFile& c);
/// Reads and checks a coefficient file: format and version, known terms, one
/// coefficient per column with the expected column names in order.
Result<TlCoefficientFile> readTlCoefficients(const std::string& path);

}  // namespace magvis::config
