#pragma once
// What a map does not know of the field, as a function of the height it is
// read at (the scalar measurement's R and the map-error state,
// engine/navigator.hpp; docs/mag.md "The map's error budget").
//
// Unresolved power. A grid of cell Δ holds no wavenumber above its Nyquist
// k_N = π/Δ; the field has power there, and a reading at the aircraft
// carries it. A potential field's radial power density falls as
// P(k) ≈ A e^{−b k} over the band where its sources set the slope (b = 2 ×
// the sources' depth below the map; Spector & Grant 1970, Geophysics 35(2)),
// and continuation by Δz up multiplies it by e^{−2 k Δz} (seed §2.1.2). The
// fit of ln P = ln A − b k over the map's own band [0.2, 0.5] k_N, continued
// beyond k_N, gives the variance the map cannot hold at Δz above it:
//   σ_u² = ∫_{|k|>k_N} A e^{−(b + 2Δz)|k|} d²k = 2π A e^{−b' k_N} (k_N/b' + 1/b'²),
//   b' = b + 2Δz  (at least one cell: a spectrum that does not fall in the
//   band is not extrapolated as white).
// The survey's interpolation between its lines, a wavenumber the grid holds
// but the lines did not, is the map's per-cell 1σ (mag/gridding.hpp), not
// this.
//
// The map's error continued. A map error e(x) of 1σ σ with an exponential
// correlation of length L over the plane (the map-error state's model, in
// distance) has the spectral density σ² L² / (2π) (1 + k² L²)^{−3/2}; the
// continuation by Δz ≥ 0 that made the level from the map multiplies it by
// e^{−2 k Δz}, so the level's error has the variance
//   σ² g(Δz)²,  g² = ∫₀^∞ u e^{−a u} (1 + u²)^{−3/2} du,  a = 2Δz/L
// (g = 1 at the map's own altitude, g → L/(2Δz) far above it): the 1σ a
// survey's grid gives its own altitude is an upper bound at the levels above.
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"

namespace magvis::mag {

/// The map's spectrum beyond its Nyquist, from the fit above.
struct UnresolvedPower {
  double log_A = 0.0;      ///< ln A, A [nT² m²]
  double b_m = 0.0;        ///< slope [m], at least min_b_m
  double min_b_m = 0.0;    ///< one cell [m]
  double k_nyquist = 0.0;  ///< [rad/m]
  bool valid = false;      ///< false: no fit (σ_u = 0)
  /// σ_u [nT] at dz [m] above the map (below it, dz < 0, the slope is
  /// b + 2dz, at least one cell).
  double sigmaNT(double dz_m) const;
};

/// The fit on a map (holes filled for the FFT only, mag/continuation.hpp
/// fillHoles). An error only for a map no spectrum can be taken of (fewer
/// than 4 × 4 cells); a band with fewer than 3 populated bins or a density
/// that is not positive gives valid = false.
Result<UnresolvedPower> fitUnresolvedPower(const Map& map);

/// g(Δz) above: the continued map error's 1σ over the map's 1σ, for a
/// correlation length L [m]. 1 for Δz ≤ 0 or L ≤ 0 (below the map, an
/// extrapolation's error is not this; mag/map_stack.hpp).
double continuedErrorFactor(double dz_m, double length_m);

/// continuedErrorFactor tabulated over [0, max_dz_m] at max_dz_m/step_m
/// nodes, uniform in √Δz (g falls steeply at the map), linear between them
/// (within 1e-4 of the integral at the default step for L ≥ 100 m); beyond
/// max_dz_m the integral itself.
class ContinuedErrorTable {
 public:
  ContinuedErrorTable() = default;
  ContinuedErrorTable(double length_m, double max_dz_m, double step_m = 5.0);
  double at(double dz_m) const;

 private:
  std::vector<double> g_;
  double q_ = 1.0;  // node spacing in √Δz [√m]
  double step_m_ = 5.0;
  double length_m_ = 0.0;
};

}  // namespace magvis::mag
