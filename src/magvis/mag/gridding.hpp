#pragma once
// The map maker: an anomaly map from survey lines (`magvis map grid`).
//
//  1. Tie-line levelling. Where two lines cross, each line's value at the
//     crossing is interpolated linearly along it; one offset per line is the
//     least-squares solution of (v_a − o_a) − (v_b − o_b) = 0 over all
//     crossings, with Σ o = 0 over each connected set of lines (Luyendyk 1997,
//     "Processing of airborne magnetic data", AGSO J. 17(2): the
//     tie-line levelling of a survey; the offsets absorb line-to-line level
//     errors and the heading error, which is constant on a line of one
//     direction). What the offsets cannot explain is the crossing residual.
//  2. Gridding by minimum curvature (Briggs 1974, Geophysics 39(1); Smith &
//     Wessel 1990, Geophysics 55(3), the method of GMT `surface` with tension
//     0): the grid u minimizes Σ_data (B u − v)² + λ Σ_nodes (u_xx² + 2u_xy² +
//     u_yy²) h⁴, B the bilinear interpolation at each datum. Between the lines
//     u satisfies the biharmonic equation ∇⁴u = 0; along them it follows the
//     data. Solved by conjugate gradients (incomplete-Cholesky preconditioner).
//  3. Per-cell 1σ: σ² = σ_x² + e(d)², σ_x the levelled crossing residual per
//     line (RMS/√2), e(d) the interpolation error at the distance d to the
//     nearest datum. e(d) is measured on the survey itself: along each line,
//     a natural cubic spline through knots 2d apart predicts the samples at
//     its midpoints, and e(d) is the RMS of those predictions' errors (an
//     isotropic field varies across the lines as it does along them).
//     Cells farther than max_distance_m from any datum are masked, and so are
//     cells more than half a cell from the data that do not lie between data
//     (along no axis through them is there data on both sides within
//     2 max_distance_m): the map does not extrapolate beyond its outermost
//     lines, where the error has no measured bound.
//
// The grid is uniform in latitude and longitude: cells of cell_m at the
// centre latitude, over the data's extent (or a given region), the spacing
// adjusted north and east to fit the region in whole cells (as GMT does by
// default), at the data's mean altitude.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/mag/survey.hpp"

namespace magvis::mag {

struct Levelling {
  std::vector<double> lines;        ///< line numbers, in order of first appearance
  std::vector<double> offset_nT;    ///< per line: subtracted from its values [nT]
  std::vector<int> crossings_of;    ///< per line: crossings it takes part in
  std::size_t crossings = 0;        ///< crossings found
  double rms_before_nT = 0.0;       ///< RMS crossing difference before levelling [nT]
  double rms_after_nT = 0.0;        ///< after (the residual the offsets cannot explain) [nT]
  std::vector<double> residual_nT;  ///< per crossing, after levelling [nT]
};

/// The crossings of every pair of lines and the least-squares line offsets.
/// Errors: sizes that differ, a non-finite value (naming the sample), fewer
/// than two lines, no crossing at all.
Result<Levelling> levelLines(const SurveyData& d);
/// d.value_nT minus each sample's line offset.
void applyLevelling(SurveyData& d, const Levelling& l);

/// A latitude/longitude region [rad].
struct GridRegion {
  double lat_min_rad = 0.0, lat_max_rad = 0.0, lon_min_rad = 0.0, lon_max_rad = 0.0;
};

struct GridOptions {
  double cell_m = 100.0;             ///< cell size at the centre latitude [m]
  bool level = true;                 ///< tie-line levelling before gridding
  bool calibrate_sigma = true;       ///< scale e(d) by a second solve without every other line (else by 1)
  double smoothing = 1e-3;           ///< λ of the curvature term, per node, against unit data weight [-]
  double max_distance_m = 0.0;       ///< mask cells farther from any datum [m]; 0: automatic (see gridSurvey)
  std::optional<GridRegion> region;  ///< default: the data's extent
  std::optional<double> alt_m;       ///< map altitude; default: the data's mean altitude
};

struct GridReport {
  std::size_t samples = 0;          ///< data used
  std::size_t samples_outside = 0;  ///< data outside the region (not used)
  std::size_t lines = 0;
  std::optional<Levelling> levelling;  ///< when levelled
  double crossing_sigma_nT = 0.0;      ///< σ_x: per-line error from the crossing residuals [nT]
  std::vector<std::pair<double, double>> interpolation_error;  ///< (d [m], e(d) [nT]) as measured
  double line_spacing_m = 0.0;       ///< the line spacing the 1σ assumes (from the nodes' distances) [m]
  double interpolation_scale = 1.0;  ///< e(d) scaled by this (from the lines left out, ≥ 1)
  double max_distance_m = 0.0;       ///< the masking distance used [m]
  std::size_t cells = 0, cells_masked = 0;
  std::size_t cells_outside_lines = 0;  ///< of those masked: not between data, more than half a cell from them
  double fit_rms_nT = 0.0;              ///< RMS of grid − data at the data [nT]
  double altitude_spread_m = 0.0;       ///< RMS of the data's altitude about the map's [m]
};

struct GridResult {
  Map map;
  GridReport report;
};

/// Levels (optionally) and grids the survey. The automatic masking distance
/// is 1.5 × the 99th percentile of the nodes' distance to the nearest datum
/// within the data's extent (at least 2 cells). Errors name the option or the
/// sample: cell_m not positive, a region that holds no data, fewer than 3 × 3
/// nodes, more than kMaxMapCells.
Result<GridResult> gridSurvey(SurveyData d, const GridOptions& o);

/// The report as lines of text (what `magvis map grid` prints).
std::string text(const GridReport& r);

}  // namespace magvis::mag
