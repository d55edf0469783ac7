#pragma once
// Maps of the same survey at several altitudes (built by continuation), for
// queries at the flight altitude with a vertical gradient.
//
// With the vertical derivatives (the default): every level also holds the
// field's vertical derivative, continued spectrally (−|k| e^{−|k| Δz},
// mag/continuation.hpp), and a query between two levels is the cubic Hermite
// interpolant in altitude of their values and derivatives: the value, its
// horizontal gradient (the same weights on the levels' gradients and their
// derivatives' gradients) and its vertical gradient (the interpolant's
// derivative) are one smooth function of the position. Its error for a
// wavelength λ is about (2π Δz/λ)⁴/384 of the field (4e-4 at λ = 1 km
// between levels 100 m apart), where the linear interpolant's is
// (2π Δz/λ)²/8 (5e-2) and its difference quotient misses the field's
// vertical gradient by as much.
//
// Without them (a stack only for its levels, `magvis map upward`): value and
// horizontal gradient linear in altitude between two levels, the vertical
// gradient their difference quotient.
//
// A base map with a per-cell 1σ gives its 1σ to every level (an upper bound
// above it: mag/map_error.hpp continues it), interpolated linearly in
// altitude. errorAt gives, at any point, the power the base map's cells cannot
// hold, continued to its altitude (mag/map_error.hpp UnresolvedPower), and
// the continuation's own error at that altitude: a map ends at its edges,
// and the field continued from it depends on what is taken to lie beyond
// them (the padding, mag/continuation.hpp). Each level is continued a second
// time with a padding a tenth as wide (or, unpadded, with one of a tenth of
// the default), and the continuation 1σ at a cell is half the two levels'
// difference about its mean over the map, as an RMS over a window of |Δz|
// (at least 2 cells) around the cell: large near the edges, small inside,
// 0 at the base (the mean, a level offset over the whole map, is the
// magnetic bias's to take). Measured: tests/mag/map_stack_test.cpp (a 10 km
// map cut from a 20 km field) and docs/mag.md (the default scenario's
// survey 500 m up).
#include <vector>

#include "magvis/mag/continuation.hpp"
#include "magvis/mag/map.hpp"
#include "magvis/mag/map_error.hpp"

namespace magvis::mag {

struct StackSample {
  MapSample map;              ///< value and horizontal gradient at the query altitude
  double dUp_nT_per_m = 0.0;  ///< ∂value/∂altitude [nT/m]
  bool valid = false;
};

/// What the map does not know at a point (MapStack::errorAt).
struct StackError {
  double unresolved_nT = 0.0;    ///< 1σ of the field finer than the base map's cells, here [nT]
  double continuation_nT = 0.0;  ///< 1σ of the continuation to this altitude [nT]
};

class MapStack {
 public:
  /// Continues `base` to each of `altitudes_m` (ascending after sorting; the
  /// base altitude itself may be among them; below it needs options.alpha_m2 > 0).
  /// At least two distinct levels.
  /// error_terms: the continuation 1σ of every level (one more continuation
  /// each) and the unresolved power; without, both are 0 (a stack only for
  /// its values: `magvis map upward`, the simulator's ideal truth).
  static Result<MapStack> build(const Map& base, std::vector<double> altitudes_m,
                                const ContinuationOptions& options = {}, bool vertical_derivatives = true,
                                bool error_terms = true);

  /// valid = false outside the altitude span or where the maps are invalid.
  StackSample at(double lat_rad, double lon_rad, double alt_m, Interpolation method = Interpolation::kBilinear) const;
  /// The error terms at a point, apart from the value (once per reading, not
  /// at every point a reading is linearized over); heights outside the levels
  /// take the nearest level's continuation 1σ. Zero without error terms.
  StackError errorAt(double lat_rad, double lon_rad, double alt_m) const;

  const std::vector<Map>& levels() const { return levels_; }
  /// The vertical derivative (up) of each level [nT/m]; empty when built without.
  const std::vector<Map>& verticalDerivatives() const { return dup_; }
  /// The altitude of the map the levels were continued from [m].
  double baseAltitude() const { return base_alt_m_; }
  /// The base map's spectrum beyond its cells (fitted by build).
  const UnresolvedPower& unresolved() const { return unresolved_; }
  /// Each level's continuation 1σ grid [nT] (0 at the base's altitude).
  const std::vector<Map>& continuationSigma() const { return continuation_; }

 private:
  std::vector<Map> levels_;
  std::vector<Map> dup_;
  std::size_t levelBelow(double alt_m) const;  // the level under alt_m (the last but one at most)
  double base_alt_m_ = 0.0;
  UnresolvedPower unresolved_;
  std::vector<Map> continuation_;
};

}  // namespace magvis::mag
