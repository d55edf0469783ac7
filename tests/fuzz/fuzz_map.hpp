#pragma once
// A map a fuzzed file was read to, used as navigation uses it: its summary and
// both interpolants at the centre, a corner and a point off the grid.
#include "magvis/mag/map.hpp"

namespace magvis::fuzz {

inline void exerciseMap(const mag::Map& m) {
  (void)m.summary();
  const mag::MapGrid& g = m.grid();
  const double lat_c = 0.5 * (g.lat0_rad + m.latMax()), lon_c = 0.5 * (g.lon0_rad + m.lonMax());
  for (const auto method : {mag::Interpolation::kBilinear, mag::Interpolation::kBicubic}) {
    (void)m.at(lat_c, lon_c, method);
    (void)m.at(g.lat0_rad, g.lon0_rad, method);
    (void)m.at(m.latMax() + g.dlat_rad, m.lonMax() + g.dlon_rad, method);
  }
}

}  // namespace magvis::fuzz
