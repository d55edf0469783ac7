#pragma once
// The anomaly map as a CSV grid for plotting (`magvis report` reads map.csv).
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"

namespace magvis::io {

/// The map as `lat_deg,lon_deg,anomaly_nT` rows, one latitude row after the
/// other with an empty line between them (gnuplot's grid layout), decimated to
/// at most `max_per_axis` nodes per axis; masked cells are `nan`. Written
/// through `<path>.partial` and a rename (core/partial_file.hpp).
Result<void> writeMapGridCsv(const std::string& path, const mag::Map& map, int max_per_axis = 300);

}  // namespace magvis::io
