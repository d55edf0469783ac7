#pragma once
// The simulator's "truth" crustal anomaly field in three dimensions: a world
// finer than any map the filter navigates on, made by the recipe of
// mag::synthesizeMap (mag/synthetic_map.hpp) on a fine periodic grid.
//
//  - Source level: seeded white noise shaped by |k|^-β/2 times the activity
//    envelope (mag::sourceLevelField), on the FFT grid at spacing_m.
//  - At altitude a it is continued by e^{-|k| (a + source_depth)} (Blakely
//    1995 §12.1); the buried dipoles are evaluated analytically at the
//    query's own 3-D position (Blakely 1995 eq. 4.13, mag::dipoleField).
//  - Scaled once so that the RMS over the area's spacing_m nodes at
//    base.alt_m is base.rms_nT (mean removed there, as synthesizeMap does).
//
// Precomputed levels: altitudes alt_min_m = a_0 < a_1 < … ≤ alt_max_m with
// (a_{i+1} + d_s) = level_ratio · (a_i + d_s), d_s the source depth; each
// stores the continued field f and its vertical derivative ∂f/∂a = F⁻¹[−|k|
// e^{-|k|(a + d_s)} F(source)] as periodic cubic B-spline coefficients
// (Unser 1999) on a grid of spacing spacing_m·2^j, the largest j with
// spacing_m·2^j ≤ coarsen_ratio·(a_i + d_s) (the lowest level always at
// spacing_m: the continuation has removed the short wavelengths higher up).
// A query is the cubic Hermite interpolant in altitude of the two levels
// around it (value and vertical derivative at each), so the vertical
// structure is the exponential decay of each wavenumber, not a blend of two
// maps. The default world (30 km, 25 m, 300…3100 m): 10 levels, 44 MB, about
// 1 s to build, within 0.002 nT RMS of the exact continuation
// (tests/sim/crustal_truth_test.cpp). Queries are const and thread-safe.
//
// Horizontal frame: north/east metres from the area's south-west corner,
// lat = lat0 + north / M_lat, lon = lon0 + east / M_lon with M the metres per
// radian at the area's centre latitude and base.alt_m (synthesizeMap's grid,
// so a map made from the same options covers the same area). The field is
// answered on [0, extent_north] × [0, extent_east] and [alt_min, alt_max]
// (1 µm tolerance); elsewhere NaN (valid = false).
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/mag/synthetic_map.hpp"

namespace magvis::sim {

/// synthesizeMap's defaults over the default 30 km × 30 km world.
inline mag::SyntheticMapOptions defaultCrustalBase() {
  mag::SyntheticMapOptions o;
  o.extent_north_m = 30000.0;
  o.extent_east_m = 30000.0;
  return o;
}

struct CrustalTruthOptions {
  /// Area, statistics and seed (base.spacing_m is not used: spacing_m is the
  /// truth's; base.alt_m is the altitude where the RMS is base.rms_nT).
  mag::SyntheticMapOptions base = defaultCrustalBase();
  double spacing_m = 25.0;      ///< grid spacing of the lowest level [m]
  double alt_min_m = 300.0;     ///< lowest altitude answered (HAE) [m]
  double alt_max_m = 3100.0;    ///< highest altitude answered (HAE) [m]
  double level_ratio = 1.25;    ///< ratio of consecutive levels' heights above the source [-], > 1
  double coarsen_ratio = 0.25;  ///< a level's spacing ≤ this × its height above the source [-]
};

/// Value and gradient of the truth field at a point.
struct CrustalSample {
  double value_nT = std::numeric_limits<double>::quiet_NaN();
  double dN_nT_per_m = std::numeric_limits<double>::quiet_NaN();  ///< ∂/∂north [nT/m]
  double dE_nT_per_m = std::numeric_limits<double>::quiet_NaN();  ///< ∂/∂east [nT/m]
  double dU_nT_per_m = std::numeric_limits<double>::quiet_NaN();  ///< ∂/∂altitude [nT/m]
  bool valid = false;
};

class CrustalTruth {
 public:
  /// One precomputed level.
  struct Level {
    double alt_m = 0.0;           ///< [m]
    double spacing_m = 0.0;       ///< horizontal spacing [m]
    int ny = 0, nx = 0;           ///< periodic grid (rows north)
    std::vector<double> coef;     ///< B-spline coefficients of the value, ny·nx
    std::vector<double> coef_dz;  ///< of the vertical derivative [nT/m]
  };

  /// Errors name the option and its value: spacing, extents (≥ 2 cells),
  /// rms, low_activity, the altitude span (alt_min + source depth > 0,
  /// alt_max ≥ alt_min, base.alt_m + source depth > 0), level_ratio > 1,
  /// coarsen_ratio ≥ 0, and a refusal above 64 M FFT cells.
  static Result<CrustalTruth> create(const CrustalTruthOptions& options);

  /// The anomaly [nT] at (lat, lon, alt); NaN off the area or outside
  /// [alt_min_m, alt_max_m].
  double at(double lat_rad, double lon_rad, double alt_m) const;
  /// The same with its gradient (exact derivatives of the interpolant plus
  /// the dipoles' analytic ones).
  CrustalSample sample(double lat_rad, double lon_rad, double alt_m) const;
  /// The same in the local frame (metres from the south-west corner).
  CrustalSample sampleLocal(double north_m, double east_m, double alt_m) const;

  double northOf(double lat_rad) const { return (lat_rad - lat0_rad_) * m_per_rad_lat_; }
  double eastOf(double lon_rad) const { return (lon_rad - lon0_rad_) * m_per_rad_lon_; }
  double latOf(double north_m) const { return lat0_rad_ + north_m / m_per_rad_lat_; }
  double lonOf(double east_m) const { return lon0_rad_ + east_m / m_per_rad_lon_; }

  const CrustalTruthOptions& options() const { return o_; }
  const std::vector<Level>& levels() const { return levels_; }
  const std::vector<mag::BuriedDipole>& dipoles() const { return dipoles_; }
  /// The FFT grid of the source level (periodic, spacing_m) [cells].
  int fftRows() const { return Ny_; }
  int fftCols() const { return Nx_; }
  /// Bytes held: the levels' coefficients and the source field.
  std::size_t memoryBytes() const;

  /// Test hook: the field at exactly alt_m on the area's nodes at spacing
  /// spacing_m / refine (refine 1 or 2), by one FFT continuation of the
  /// source field to that altitude plus the dipoles there, as a map of
  /// ((ny−1)·refine + 1) × ((nx−1)·refine + 1) nodes. refine = 2 inserts zeros
  /// between the source samples and continues on the half-spacing grid: the
  /// spectral images this makes lie at |k| ≥ π/spacing_m, where the
  /// continuation weighs them by ≤ e^{-π (alt + source depth)/spacing_m},
  /// required ≤ e^{-30}, so the result is the band-limited (trigonometric)
  /// interpolant of the world between its nodes. Any alt_m ≥ −source depth +
  /// 10·spacing_m, not only the span.
  Result<mag::Map> referenceMap(double alt_m, int refine = 1) const;

 private:
  CrustalTruth() = default;
  CrustalTruthOptions o_;
  int ny_ = 0, nx_ = 0;  // area nodes at spacing_m
  int Ny_ = 0, Nx_ = 0;  // FFT grid
  double lat0_rad_ = 0.0, lon0_rad_ = 0.0, m_per_rad_lat_ = 1.0, m_per_rad_lon_ = 1.0;
  double offset_nT_ = 0.0;      // constant added after the scaled continuation
  std::vector<double> source_;  // scaled source-level field, Ny×Nx
  std::vector<Level> levels_;
  std::vector<mag::BuriedDipole> dipoles_;  // peaks scaled
};

}  // namespace magvis::sim
