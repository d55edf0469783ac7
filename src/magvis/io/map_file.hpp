#pragma once
// Anomaly map files in MagNav.jl's layouts.
//
// HDF5: datasets `map` (nT), `xx` (longitudes, deg), `yy` (latitudes, deg),
// `alt` (m, scalar), optional `mask` (nonzero = valid), optional `info`
// (string). MagNav.jl writes from Julia, which is column-major: a map Julia
// holds as ny×nx reaches a C reader with HDF5 dims (nx, ny). The orientation is
// taken from the lengths of `xx` and `yy`; for a square map the file is taken
// as Julia-written (transposed) unless `map` carries the attribute
// `layout = "row-major ny x nx"`, which magvis's writer always sets.
//
// CSV folder: `map.csv` (ny rows × nx columns, row i at yy[i]), `xx.csv`,
// `yy.csv`, `alt.csv`, optional `mask.csv`, comma-separated.
//
// Axes must be ascending and uniform (to 1e-6 of a step); anything else is an
// error naming the file and field, never silently repaired.
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"

namespace magvis::io {

constexpr const char* kRowMajorLayout = "row-major ny x nx";

Result<mag::Map> readMapH5(const std::string& path);
Result<void> writeMapH5(const std::string& path, const mag::Map& map);

Result<mag::Map> readMapCsv(const std::string& folder);
Result<void> writeMapCsv(const std::string& folder, const mag::Map& map);

/// Reads by path: a folder is a CSV map folder, anything else HDF5.
Result<mag::Map> readMap(const std::string& path);

}  // namespace magvis::io
