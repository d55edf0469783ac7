#pragma once
// Maps of the same survey at several altitudes (built by continuation), for
// queries at the flight altitude with a vertical gradient. Between two levels
// value and horizontal gradient are interpolated linearly in altitude and the
// vertical gradient is the difference quotient of the two levels. A base map
// with a per-cell 1σ gives its 1σ to every level (an upper bound above it),
// interpolated like the value.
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
                                const ContinuationOptions& options = {});

  /// valid = false outside the altitude span or where the maps are invalid.
  StackSample at(double lat_rad, double lon_rad, double alt_m, Interpolation method = Interpolation::kBilinear) const;

  const std::vector<Map>& levels() const { return levels_; }

 private:
  std::vector<Map> levels_;
};

}  // namespace magvis::mag
