#pragma once
// Rasters through GDAL 3.6: a thin RAII wrapper over a read-only dataset (any
// format GDAL reads: GeoTIFF, GXF, netCDF, ER Mapper ERS, Surfer GRD, ...),
// its georeference, window-by-window band reads, coordinate transforms between
// its CRS and WGS-84 longitude/latitude, and a GeoTIFF writer. GDAL's headers
// stay in gdal_raster.cpp.
//
// Georeference: GDAL's affine geotransform gt maps a pixel corner (col, row)
// to x = gt0 + col·gt1 + row·gt2, y = gt3 + col·gt4 + row·gt5; the centre of
// pixel (c, r) is at (c + ½, r + ½). GDAL applies each format's own convention
// (a GeoTIFF's PixelIsPoint, GMT's node registration, GXF's origin at the
// first node) before it hands the geotransform over.
//
// Errors name the file and what GDAL said; GDAL's own messages are never
// printed to stderr by these calls.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"

namespace magvis::io {

struct RasterBand {
  std::string description;       ///< GDAL's band description (MAMMAL's F, STD, ...); may be empty
  std::optional<double> nodata;  ///< the band's no-data value, if it has one
  std::string type;              ///< GDAL's data type name (Byte, Float32, ...)
  std::string color;  ///< GDAL's colour interpretation (Gray, Red, Green, Blue, Alpha, Palette, Undefined, ...)
};

struct RasterInfo {
  std::string path, driver;  ///< driver: GDAL's short name (GTiff, GXF, netCDF, ...)
  int width = 0, height = 0;
  std::array<double, 6> geotransform{0, 1, 0, 0, 0, 1};
  bool has_geotransform = false;
  std::string crs_wkt;        ///< WKT2 of the CRS; empty when the file has none
  std::string crs_name;       ///< e.g. "WGS 84 / UTM zone 15N"
  std::string crs_authority;  ///< e.g. "EPSG:32615"; empty when unknown
  bool geographic = false, projected = false;
  double semi_major_m = 0.0, inv_flattening = 0.0;  ///< of the CRS's ellipsoid
  /// Geographic WGS 84 (the datum, not only the ellipsoid) in degrees with
  /// the Greenwich meridian: x = longitude, y = latitude.
  bool wgs84_lonlat = false;
  /// A UTM zone (1..60) of WGS 84 in metres (EPSG:326zz / 327zz or the same
  /// CRS spelled otherwise), else 0; utm_north: the northern hemisphere.
  int utm_zone = 0;
  bool utm_north = true;
  std::vector<RasterBand> bands;
  /// The geotransform is north-up (no rotation terms).
  bool northUp() const { return geotransform[2] == 0.0 && geotransform[4] == 0.0; }
};

class GdalRaster {
 public:
  /// Opens read-only. Errors: the file is missing, or no GDAL driver reads it.
  static Result<GdalRaster> open(const std::string& path);
  GdalRaster(GdalRaster&&) noexcept;
  GdalRaster& operator=(GdalRaster&&) noexcept;
  ~GdalRaster();

  const RasterInfo& info() const { return info_; }
  /// A dataset metadata item (empty when absent), e.g. ("DATUM", "ERS").
  std::string metadataItem(const std::string& key, const std::string& domain = "") const;
  /// The 1-based index of the band whose description is `name` (case-insensitive), 0 if none.
  int bandNamed(const std::string& name) const;

  /// Band `band` (1-based), the window of w×h pixels from (x0, y0), row-major,
  /// file order (row 0 at the top of a north-up image), as doubles.
  Result<std::vector<double>> readDoubles(int band, int x0, int y0, int w, int h) const;
  /// The same window resampled by GDAL to out_w×out_h bytes (values outside
  /// 0..255 are clipped by GDAL); out_w = w, out_h = h reads it as it is.
  Result<std::vector<std::uint8_t>> readBytes(int band, int x0, int y0, int w, int h, int out_w, int out_h) const;
  /// Releases the blocks GDAL's block cache holds for this dataset (they are
  /// read again from the file when asked for).
  void dropCache() const;

 private:
  struct Impl;
  explicit GdalRaster(std::unique_ptr<Impl> impl, RasterInfo info);
  std::unique_ptr<Impl> impl_;
  RasterInfo info_;
};

/// Transforms points between a CRS (any definition GDAL's
/// OGRSpatialReference::SetFromUserInput takes: WKT, "EPSG:32615", PROJ
/// strings) and WGS-84 longitude/latitude in degrees, axis order x = easting or
/// longitude, y = northing or latitude.
/// Not thread-safe: one object is used by one thread at a time.
class CrsTransform {
 public:
  static Result<CrsTransform> create(const std::string& crs, const std::string& where);
  CrsTransform(CrsTransform&&) noexcept;
  CrsTransform& operator=(CrsTransform&&) noexcept;
  ~CrsTransform();
  /// In place, CRS → lon/lat [deg]; ok[k] = false where the point cannot be transformed.
  void toLonLat(std::vector<double>& x, std::vector<double>& y, std::vector<int>& ok) const;
  /// In place, lon/lat [deg] → CRS.
  void fromLonLat(std::vector<double>& x, std::vector<double>& y, std::vector<int>& ok) const;
  /// One point in place (no allocation); false where it cannot be transformed.
  bool toLonLat(double& x, double& y) const;
  bool fromLonLat(double& x, double& y) const;

 private:
  struct Impl;
  explicit CrsTransform(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Fills `info`'s CRS fields from a user's CRS definition (a file without one).
Result<void> setRasterCrs(RasterInfo& info, const std::string& crs);

struct GeoTiffBand {
  std::string description;
  const std::vector<double>* values = nullptr;  ///< width·height, row-major, file order (top row first)
};

/// Writes a Float64 raster with GDAL's `driver`, every band with NaN as
/// no-data. GTiff: deflate-compressed and tiled, written to PATH.partial and
/// renamed to PATH when complete; other drivers through an in-memory copy
/// (CreateCopy).
Result<void> writeRaster(const std::string& path, const std::string& driver, int width, int height,
                         const std::array<double, 6>& geotransform, const std::string& crs,
                         const std::vector<GeoTiffBand>& bands,
                         const std::vector<std::pair<std::string, std::string>>& metadata = {});

/// Writes an 8-bit (Byte) or 16-bit (UInt16) GeoTIFF, e.g. an orthophoto:
/// one band grey, two grey and alpha, three RGB, four RGB and alpha; every
/// band width·height values, row-major, file order. Deflate-compressed and
/// tiled (256 × 256). Without `geotransform` and with `crs` empty the file
/// has no georeference; `nodata`: every band's no-data value.
Result<void> writeImageTiff(const std::string& path, int width, int height,
                            const std::vector<std::vector<std::uint8_t>>& bands,
                            const std::optional<std::array<double, 6>>& geotransform, const std::string& crs,
                            std::optional<double> nodata = std::nullopt);
Result<void> writeImageTiff(const std::string& path, int width, int height,
                            const std::vector<std::vector<std::uint16_t>>& bands,
                            const std::optional<std::array<double, 6>>& geotransform, const std::string& crs,
                            std::optional<double> nodata = std::nullopt);

/// Bytes held by GDAL's block cache now, over every open dataset.
std::int64_t gdalCacheBytes();

/// GDAL's version string (what `magvis map info` and --version report).
std::string gdalVersion();

}  // namespace magvis::io
