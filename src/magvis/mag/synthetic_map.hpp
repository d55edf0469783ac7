#pragma once
// Synthetic crustal anomaly maps for simulation. Deterministic by seed.
//
//  1. A Gaussian random field at the source level with power spectrum
//     P(k) ∝ |k|^-β (β = spectral_exponent; fractal magnetization as in
//     Pilkington & Todoeschuck 1993), made from seeded white noise shaped in
//     the wavenumber domain.
//  2. Multiplied by a slowly varying envelope in [low_activity, 1] (smooth
//     noise, its lower third quiet, its upper third fully active), so that
//     some regions are magnetically quiet (low gradient) and others active.
//  3. Continued up to the map altitude by e^{-|k| (alt + source_depth)}.
//  4. Plus buried point dipoles (vertical magnetization, vertical field),
//     evaluated analytically at the map altitude (Blakely 1995 eq. 4.13).
//  5. Scaled so that the RMS of the whole map is rms_nT.
// The FFT grid is periodic (7-smooth size ≥ the map, cropped); the map is
// a plausible field, not a survey of anywhere.
//
// Steps 1–2 (sourceLevelField) and the dipoles of step 4 (drawDipoles,
// dipoleField) are exposed so that a finer or three-dimensional world can be
// made by the same recipe (sim/crustal_truth.hpp).
#include <cstdint>
#include <random>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"

namespace magvis::mag {

struct SyntheticMapOptions {
  double lat0_deg = 39.0;            ///< south-west corner latitude [deg]
  double lon0_deg = -95.5;           ///< south-west corner longitude [deg]
  double extent_north_m = 20000.0;   ///< [m]
  double extent_east_m = 20000.0;    ///< [m]
  double spacing_m = 100.0;          ///< grid spacing [m]
  double alt_m = 300.0;              ///< map altitude above the source reference (HAE) [m]
  double source_depth_m = 200.0;     ///< depth of the magnetized layer below ground [m]
  double spectral_exponent = 3.0;    ///< β in P(k) ∝ |k|^-β [-]
  double rms_nT = 100.0;             ///< RMS of the finished map [nT]
  double low_activity = 0.1;         ///< envelope minimum: relative amplitude of quiet regions [-]
  double envelope_scale_m = 8000.0;  ///< size of quiet/active regions [m]
  int dipoles = 4;                   ///< number of buried dipoles
  double dipole_depth_m = 800.0;     ///< their depth below ground [m]
  std::uint64_t seed = 1;
};

Result<Map> synthesizeMap(const SyntheticMapOptions& options);

/// Steps 1–2 on a periodic Ny×Nx grid (rows north) of spacing
/// options.spacing_m: seeded white noise shaped by |k|^-β/2 (k = 0 removed),
/// times the activity envelope, drawn from `rng` (Ny·Nx normals for the
/// field, then Ny·Nx for the envelope). Neither continued nor scaled: the
/// field at the source level, in arbitrary units. synthesizeMap calls it
/// with its 7-smooth FFT size and an engine seeded by options.seed.
std::vector<double> sourceLevelField(const SyntheticMapOptions& options, int Ny, int Nx, std::mt19937_64& rng);

/// A buried point dipole magnetized vertically; the field it holds is the
/// vertical component of its field.
struct BuriedDipole {
  double north_m = 0.0;    ///< position from the south-west corner [m]
  double east_m = 0.0;     ///< [m]
  double depth_m = 0.0;    ///< below ground (altitude 0) [m]
  double peak_nT = 0.0;    ///< vertical field straight above it at altitude ref_alt_m [nT]
  double ref_alt_m = 0.0;  ///< [m]
};

/// Step 4's dipoles as synthesizeMap draws them from `rng` (after the source
/// field): options.dipoles of them, uniform over [0, extent_north_m] ×
/// [0, extent_east_m], depth options.dipole_depth_m, peak 1–3 × rms_nT of
/// random sign at options.alt_m.
std::vector<BuriedDipole> drawDipoles(const SyntheticMapOptions& options, double extent_north_m, double extent_east_m,
                                      std::mt19937_64& rng);

/// The vertical field of a vertical dipole and its gradient at a point
/// (Blakely 1995 eq. 4.13, the component along the magnetization): with z the
/// height above the dipole, r the horizontal distance, R² = r² + z²,
///   B = peak · z0³ (2z² − r²) / (2 R⁵),    z0 = ref_alt + depth,
///   ∂B/∂x = peak z0³ x (3r² − 12z²) / (2 R⁷)  (x north or east offset),
///   ∂B/∂z = peak z0³ z (9r² − 6z²) / (2 R⁷).
struct DipoleFieldSample {
  double value_nT = 0.0;
  double dN_nT_per_m = 0.0;  ///< ∂/∂north [nT/m]
  double dE_nT_per_m = 0.0;  ///< ∂/∂east [nT/m]
  double dU_nT_per_m = 0.0;  ///< ∂/∂altitude [nT/m]
};
/// The value alone, by synthesizeMap's own expression (bit for bit what it adds at each node).
double dipoleValue(const BuriedDipole& dipole, double north_m, double east_m, double alt_m);
/// Value and gradient (the value equals dipoleValue's to round-off; no pow).
DipoleFieldSample dipoleField(const BuriedDipole& dipole, double north_m, double east_m, double alt_m);

}  // namespace magvis::mag
