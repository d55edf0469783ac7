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
// above it), interpolated linearly in altitude.
#include <vector>

#include "magvis/mag/continuation.hpp"
#include "magvis/mag/map.hpp"

namespace magvis::mag {

struct StackSample {
  MapSample map;              ///< value and horizontal gradient at the query altitude
  double dUp_nT_per_m = 0.0;  ///< ∂value/∂altitude [nT/m]
  bool valid = false;
};

class MapStack {
 public:
  /// Continues `base` to each of `altitudes_m` (ascending after sorting; the
  /// base altitude itself may be among them; below it needs options.alpha_m2 > 0).
  /// At least two distinct levels.
  static Result<MapStack> build(const Map& base, std::vector<double> altitudes_m,
                                const ContinuationOptions& options = {}, bool vertical_derivatives = true);

  /// valid = false outside the altitude span or where the maps are invalid.
  StackSample at(double lat_rad, double lon_rad, double alt_m, Interpolation method = Interpolation::kBilinear) const;

  const std::vector<Map>& levels() const { return levels_; }
  /// The vertical derivative (up) of each level [nT/m]; empty when built without.
  const std::vector<Map>& verticalDerivatives() const { return dup_; }

 private:
  std::vector<Map> levels_;
  std::vector<Map> dup_;
};

}  // namespace magvis::mag
