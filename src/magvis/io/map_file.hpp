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
// Every layout may carry `std`, the per-cell 1σ of the map [nT], of the map's
// shape. A MATLAB v7.3 .mat file is HDF5: its fields are read at the root or in
// the one group that holds `map` (a struct such as map_data).
//
// Axes must be finite, ascending and uniform (to 1e-6 of a step), latitudes
// within [-90, 90] deg, longitudes within [-180, 360] deg (mag::Map::create); a
// mask holds 0 and 1 only; a declared grid beyond mag::kMaxMapCells is refused
// before it is read. Anything else is an error naming the file and field,
// never silently repaired.
#include <cstdint>
#include <functional>
#include <optional>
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

/// What a foreign raster may lack (io/map_gdal.cpp).
struct MapReadOptions {
  std::string crs;              ///< the CRS of a file that names none (GXF often): "EPSG:4326", WKT, PROJ
  std::optional<double> alt_m;  ///< the map surface's height above the ellipsoid, for a file without an ALT band
};

/// Any raster GDAL reads (GeoTIFF, GXF, netCDF, ERS, Surfer GRD, ...), in
/// any CRS: see io/map_gdal.cpp for the band names, the no-data mask and the
/// resampling of projected grids.
Result<mag::Map> readMapGdal(const std::string& path, const MapReadOptions& options = {});
/// A GeoTIFF in the MAMMAL convention: WGS-84 longitude/latitude, north-up,
/// Float64, NaN no-data, bands F (nT), STD (nT; when the map has σ), dX and dY
/// (east and north gradients, nT/m; with `gradients`), ALT (m).
Result<void> writeMapGeoTiff(const std::string& path, const mag::Map& map, bool gradients = false);
/// Any other format GDAL writes, by driver name (netCDF, ERS, GS7BG, ...):
/// band F only, NaN no-data; the altitude and σ are not kept (`dropped` lists them).
Result<void> writeMapRaster(const std::string& path, const std::string& driver, const mag::Map& map,
                            std::vector<std::string>* dropped = nullptr);

/// Reads by path: a folder is a CSV map folder, a MATLAB v5 file (told by its
/// header) a MAT map, a magvis-flight file (root attribute format) its own
/// map (/map, io::readFlightMap), an HDF5 file with a `map` dataset (at the
/// root or in one group: MATLAB v7.3) a MagNav.jl map, anything else a raster
/// through GDAL. Every command that takes a map reads it through here.
/// `options` apply to the GDAL path only.
Result<mag::Map> readMap(const std::string& path, const MapReadOptions& options = {});

/// How readMap reads `path`, and what a raster holds: its format, CRS and
/// bands (what `magvis map info` shows beside the grid's summary).
struct MapFileInfo {
  std::string format;              ///< "HDF5 (MagNav.jl)", "MATLAB v5", "GDAL GTiff (GeoTIFF)", ...
  std::string crs;                 ///< the file's CRS, name and authority
  std::vector<std::string> bands;  ///< a raster's bands: "1 F: Float64, no-data nan"
};
Result<MapFileInfo> mapFileInfo(const std::string& path);
/// The same for a raster GDAL reads (io/map_gdal.cpp).
Result<MapFileInfo> rasterMapInfo(const std::string& path);

/// The format a map path is written in, by its extension: .h5/.hdf5,
/// .mat (v5), .tif/.tiff (MAMMAL GeoTIFF), .nc (netCDF), .ers (ER Mapper),
/// .grd (Surfer 7 binary); no extension: a CSV folder.
enum class MapFormat { kHdf5, kCsvFolder, kMat5, kGeoTiff, kNetCdf, kErs, kSurferGrd };
Result<MapFormat> mapFormatFor(const std::string& path);
std::string toString(MapFormat f);
/// Writes in the format of `path`'s extension; `dropped` lists what the format cannot hold.
Result<void> writeMap(const std::string& path, const mag::Map& map, std::vector<std::string>* dropped = nullptr);
/// Whether readMap reads `path` as a MagNav.jl HDF5 map (an HDF5 file with
/// a `map` dataset at its root or in one group).
bool isHdf5MapFile(const std::string& path);

/// What every map reader hands over: the axes in degrees (checked ascending
/// and uniform to 1e-6 of a step), the altitude, the values ny × nx row-major
/// (row i at yy[i]) and an optional mask of the same shape (nonzero: valid).
struct MapAxes {
  std::vector<double> xx_deg, yy_deg;
  double alt_m = 0.0;
  std::vector<double> values_nT, mask;
  std::vector<double> sigma_nT;  ///< empty, or the per-cell 1σ of the same shape
  std::string info;
};
/// The map of `a`; errors name `where` and the axis.
Result<mag::Map> mapFromAxes(MapAxes a, const std::string& where);

/// A mask's values (ny × nx row-major, nx columns) as 1 = valid, 0 = masked:
/// anything but 0 and 1 (2, 256, -1, NaN: a wider integer type or another
/// convention) is an error naming `where`, the cell and the value, never
/// truncated or taken as "nonzero".
Result<std::vector<std::uint8_t>> maskFromValues(const std::vector<double>& values, std::size_t nx,
                                                 const std::string& where);
/// The declared shape of dataset `name` of an HDF5 file (no data read), an
/// error naming the file and dataset when it holds more than
/// mag::kMaxMapCells values; `rank` the expected rank (1 for an axis, 2 for
/// a grid, 0: any).
class H5File;
Result<std::vector<std::size_t>> boundedShape(const H5File& f, const std::string& name, std::size_t rank = 0);

}  // namespace magvis::io
