#pragma once
// Tolles-Lawson aircraft compensation on flight files (`magvis calibrate`,
// `magvis compensate`) as library calls: the fit on a calibration segment of a
// flight, written as a versioned coefficient file, and the coefficients applied
// to a whole flight through the streaming compensator (the real-time code path),
// sample by sample. Each returns what it did (and text() its printout); none
// prints or exits.
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>
#include <utility>
#include <vector>

#include "magvis/config/tl_coefficients.hpp"
#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"
#include "magvis/mag/tolles_lawson.hpp"

namespace magvis::session {

/// "t0:t1" [s] -> {t0, t1}; the error names --segment and the text.
Result<std::pair<double, double>> parseSegment(const std::string& s);

struct CalibrationRequest {
  std::string flight;   ///< MagNav.jl/SGL flat layout or magvis-flight file
  std::string out;      ///< coefficient file to write (.yaml)
  std::string segment;  ///< t0:t1 [s of the file's tt]
  std::string flux = "flux_a", scalar = "mag_1_uc";
  std::vector<std::string> terms{"permanent", "induced", "eddy"};
  std::string derivative = "central";
  std::string total_field = "vector";  ///< vector (|fluxgate|) or scalar (modified Tolles-Lawson)
  double lambda = mag::TlFitOptions{}.lambda;
  std::vector<double> band{0.1, 0.9};  ///< pass band [Hz]
  int poles = 4, trim = 20;
  double bt_scale_nT = 50000.0;
  double max_condition = mag::TlFitOptions{}.max_condition;
  std::string created_utc;  ///< time stamp of the file; empty: now
  /// Anomaly map for the level (magvis-flight files); empty: the file's /map.
  std::string map;
};

struct CalibrationReport {
  config::TlCoefficientFile file;  ///< as written (file.fit: the statistics and warnings)
  std::string out, total_field;
  std::string level_missing;  ///< why file.level is not set (empty when it is)
};

/// Fits the coefficients on the segment and writes the coefficient file. The
/// segment must be continuous (no time gap longer than 1.5 periods); an
/// output that is the flight itself (under any name) is refused. On a
/// magvis-flight file with a map (its /map or `map`), the level over the map
/// is measured too (config::TlLevel): the median over the segment of the
/// compensated scalar − the scenario's main field − the map continued to the
/// truth's heights, at the truth positions interpolated to the magnetometer's
/// times.
Result<CalibrationReport> calibrateFlight(const CalibrationRequest& r);
/// The level over the map of a compensated scalar at times `tt` of `flight`
/// (see calibrateFlight), or why it cannot be measured there (not a
/// magvis-flight file, no map, no sample on the map). Errors: files that
/// cannot be read, a --map given for a file that is not magvis-flight.
Result<std::variant<config::TlLevel, std::string>> measureLevel(const std::string& flight, const std::string& map,
                                                                const VecX& tt, const VecX& compensated_nT);
/// The fit statistics, a line each (not the warnings, not the file written).
std::string text(const CalibrationReport& r);

/// The compensator over whole series: compensated and aircraft field per
/// sample, NaN where a sample was rejected (non-finite, time reversal).
struct CompensatedSeries {
  VecX compensated_nT, aircraft_nT;
  std::uint64_t rejected_non_finite = 0, rejected_time_reversal = 0, restarts = 0;
  double latency_s = 0.0;
};
Result<CompensatedSeries> compensateSeries(const config::TlCoefficientFile& c, double period_s, const VecX& tt_s,
                                           const VecX& flux_x_nT, const VecX& flux_y_nT, const VecX& flux_z_nT,
                                           const VecX& scalar_nT);

struct CompensationRequest {
  std::string flight, coeffs, out;
  std::string flux, scalar;  ///< empty: as in the coefficient file
};

struct CompensationReport {
  std::string flight, coeffs, out, scalar, base;  ///< base: the scalar's name without _uc
  long long samples = 0;
  double rate_Hz = 0.0;
  int terms = 0;
  mag::TlDerivative derivative = mag::TlDerivative::kCentral;
  CompensatedSeries series;
  std::size_t valid = 0;  ///< samples compensated
  double aircraft_mean_nT = 0.0, aircraft_min_nT = 0.0, aircraft_max_nT = 0.0;
};

/// Compensates the flight and writes OUT.h5: tt, the raw scalar, <base>_c and
/// <base>_tl with their provenance. The data rate must be the coefficients';
/// an output that is the flight or the coefficient file (under any name,
/// std::filesystem::equivalent) is refused before anything is written.
Result<CompensationReport> compensateFlight(const CompensationRequest& r);
std::string text(const CompensationReport& r);

}  // namespace magvis::session
