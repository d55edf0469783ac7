#pragma once
// A simulated aeromagnetic survey of any anomaly field (e.g. CrustalTruth):
// the samples a survey aircraft would record, with each error term kept
// apart for tests and error budgets.
//
// Geometry (local north/east metres from the area's south-west corner;
// lat = lat0 + north / M_lat, lon = lon0 + east / M_lon, M the metres per
// radian at the centre latitude and alt_m, as mag::synthesizeMap's grid):
//  - survey lines along u = (cos ψ, sin ψ) (ψ = line_heading_deg from north),
//    line_spacing_m apart along v = (−sin ψ, cos ψ) (ψ + 90°), the first
//    through the area's corner of least v; tie lines along v,
//    tie_spacing_m apart along u, the first through the corner of least u;
//    each clipped to the area, lines shorter than one sample step dropped;
//  - lawnmower: line k (0-based within its kind) flown along +u (ties +v) for
//    even k, reversed for odd k; samples every speed_m_s / rate_Hz metres from
//    the line's start; constant altitude alt_m;
//  - time from 0 at the first sample, 1 / rate_Hz between samples, turn_s
//    from the last sample of a line to the first of the next; ties flown
//    after the survey lines. Line numbers 1001, 1002, … and ties 2001, ….
//
// Measured value (each term 0 when its option is 0; each random term from
// its own stream streamSeed(seed, ·), so switching one off leaves the
// others unchanged):
//   value = truth + noise + heading + temporal + line_offset   (summed in this order)
//   noise        white, N(0, noise_nT²) per sample;
//   heading      heading_error_nT · cos(track − line_heading): +h on survey
//                lines flown along +u, −h reversed, 0 on tie lines (track ⟂);
//   temporal     the residual of the diurnal correction: a first-order
//                Gauss-Markov process in time, σ temporal_residual_nT, τ
//                temporal_residual_tau_s, started stationary (sim::Fogm);
//   line_offset  one N(0, line_offset_nT²) level error per line and per tie.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/mag/survey.hpp"

namespace magvis::sim {

struct SurveyOptions {
  double lat0_deg = 39.0;                   ///< south-west corner latitude [deg]
  double lon0_deg = -95.5;                  ///< south-west corner longitude [deg]
  double extent_north_m = 30000.0;          ///< [m]
  double extent_east_m = 30000.0;           ///< [m]
  double alt_m = 300.0;                     ///< flight altitude (HAE), constant [m]
  double line_spacing_m = 400.0;            ///< between survey lines [m]
  double line_heading_deg = 0.0;            ///< direction of the survey lines from north [deg]
  double tie_spacing_m = 4000.0;            ///< between tie lines (≥ line_spacing_m) [m]
  double speed_m_s = 70.0;                  ///< ground speed [m/s]
  double rate_Hz = 10.0;                    ///< sample rate [Hz]
  double turn_s = 90.0;                     ///< from the end of one line to the start of the next [s]
  double noise_nT = 0.1;                    ///< white noise 1σ [nT]
  double heading_error_nT = 1.5;            ///< heading error amplitude [nT] (any sign)
  double temporal_residual_nT = 1.0;        ///< temporal-variation residual FOGM 1σ [nT]
  double temporal_residual_tau_s = 1800.0;  ///< its time constant [s]
  double line_offset_nT = 3.0;              ///< per-line level offset 1σ [nT]
  double max_samples = 5e6;                 ///< refuse larger surveys [-]
};

/// One flown line.
struct SurveyLine {
  double number = 0.0;  ///< 1001, … or 2001, …
  bool tie = false;
  double offset_m = 0.0;         ///< position across the lines: along v (survey lines) or u (ties) [m]
  int direction = 1;             ///< +1 flown along +u (ties +v), −1 reversed
  double track_deg = 0.0;        ///< direction flown, from north [deg]
  std::size_t first = 0;         ///< index of its first sample
  std::size_t count = 0;         ///< samples
  double level_offset_nT = 0.0;  ///< its line_offset term
};

struct SimulatedSurvey {
  mag::SurveyData data;          ///< what the survey delivers
  std::vector<double> north_m;   ///< sample position from the south-west corner [m]
  std::vector<double> east_m;    ///< [m]
  std::vector<double> truth_nT;  ///< the field at the sample
  std::vector<double> noise_nT;  ///< the error terms, per sample [nT]
  std::vector<double> heading_nT;
  std::vector<double> temporal_nT;
  std::vector<double> line_offset_nT;
  std::vector<SurveyLine> lines;  ///< in flight order: survey lines, then ties
  int survey_lines = 0, tie_lines = 0;
};

/// The anomaly [nT] at (lat [rad], lon [rad], alt [m]).
using AnomalyField = std::function<double(double lat_rad, double lon_rad, double alt_m)>;

/// Flies the survey over `field` (errors name the option and its value:
/// positive finite extents, spacings, speed and rate, tie_spacing_m ≥
/// line_spacing_m, non-negative σ's and turn time, τ > 0 with a temporal
/// residual, at most max_samples samples; a non-finite field value names the
/// line and the position).
Result<SimulatedSurvey> simulateSurvey(const AnomalyField& field, const SurveyOptions& options, std::uint64_t seed);

}  // namespace magvis::sim
