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
#include <functional>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/mag/map.hpp"

namespace magvis::io {

constexpr const char* kRowMajorLayout = "row-major ny x nx";

Result<mag::Map> readMapH5(const std::string& path);
Result<void> writeMapH5(const std::string& path, const mag::Map& map);

/// Where readMapH5Into puts the values: given the map's header (everything but
/// values_nT), memory for ny·nx doubles, or an error to stop with.
using MapValuesInto = std::function<Result<double*>(const mag::MapGrid& header)>;
/// readMapH5 for callers that keep the values in memory of their own (`magvis
/// map upward` reads them straight into its FFT buffer): reads the header
/// (axes, altitude, mask, info), asks `into` where the values go and reads
/// them there, ny·nx row-major whatever the file's orientation (a transposed
/// file goes through a temporary copy). Returns the header with values_nT
/// empty. The values are not checked (Map::create does that for readMapH5).
Result<mag::MapGrid> readMapH5Into(const std::string& path, const MapValuesInto& into);
/// writeMapH5 of `grid` with the ny·nx values (row-major) at `values`;
/// grid.values_nT is not used (it may be empty).
Result<void> writeMapH5(const std::string& path, const mag::MapGrid& grid, const double* values);

Result<mag::Map> readMapCsv(const std::string& folder);
Result<void> writeMapCsv(const std::string& folder, const mag::Map& map);

/// MATLAB v5 .mat (io/map_mat.cpp): the variables map (ny × nx), xx, yy, alt
/// and an optional mask, at the root or as the fields of one struct (MagNav.jl's
/// map_data).
Result<mag::Map> readMapMat(const std::string& path);
Result<void> writeMapMat(const std::string& path, const mag::Map& map);

/// Reads by path: a folder is a CSV map folder, a MATLAB v5 file (told by its
/// header) a MAT map, anything else HDF5.
Result<mag::Map> readMap(const std::string& path);
/// Whether readMap reads `path` as HDF5 (not a folder, not MATLAB v5).
bool isHdf5MapFile(const std::string& path);

/// What every map reader hands over: the axes in degrees (checked ascending
/// and uniform to 1e-6 of a step), the altitude, the values ny × nx row-major
/// (row i at yy[i]) and an optional mask of the same shape (nonzero: valid).
struct MapAxes {
  std::vector<double> xx_deg, yy_deg;
  double alt_m = 0.0;
  std::vector<double> values_nT, mask;
};
/// The map of `a`; errors name `where` and the axis.
Result<mag::Map> mapFromAxes(MapAxes a, const std::string& where);

}  // namespace magvis::io
