#pragma once
// Reference orthophotos through GDAL (GeoTIFF, or any raster GDAL reads with
// a georeference of its own), read window by window: region() asks GDAL for
// the requested window only, so an image of 30,000 × 30,000 pixels never sits
// in memory whole. Memory: the window's bands, plus the blocks GDAL's block
// cache keeps for this image, which are released whenever GDAL's cache holds
// more than GdalImageryOptions::cache_bytes (a strip or tile of the file is
// GDAL's unit of reading: an image stored as one compressed strip is read
// whole by GDAL; tiled or striped files, the usual GeoTIFF layouts, are not).
//
// Pixels: 8-bit (Byte) bands only; other types are refused (convert with
// `gdal_translate -ot Byte -scale ...`). Grey: a single band (or the band GDAL
// calls Gray). Colour: the Red, Green and Blue bands (or bands 1..3 when GDAL
// names no colours), to grey as OpenCV 4.6 reads a colour PNG with
// IMREAD_GRAYSCALE (libpng's conversion with OpenCV's weights 0.299, 0.587 and
// 0.114: grey = ⌊(9797 R + 19234 G + 3737 B) / 32768⌋), so a GeoTIFF and the
// PNG of the same picture give the same grey, pixel for pixel. No data (0):
// an alpha band's 0, a band's no-data value (in colour: every band that has
// one at its value). Palette images are refused (expand them with
// `gdal_translate -expand rgb`).
//
// Georeference from the file (georeferenceOf): geographic WGS 84 → kWorldLonLat,
// WGS 84 / UTM → kWorldUtm with its zone and hemisphere, any other CRS → kCrs
// through GDAL/PROJ; GDAL's geotransform (outer corner of the top-left pixel)
// becomes the world file's centre convention.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "magvis/core/result.hpp"
#include "magvis/io/gdal_raster.hpp"
#include "magvis/vision/reference.hpp"

namespace magvis::vision {

struct GdalImageryOptions {
  int tile_px = 512;
  /// GDAL's block cache may hold this many bytes before this image's blocks
  /// are released (checked after each window); negative: never released.
  std::int64_t cache_bytes = 64LL << 20;
};

/// The georeference of a raster GDAL opened: it needs a geotransform and a CRS.
Result<GeoReference> georeferenceOf(const io::RasterInfo& info);

class GdalImagery : public ReferenceImagery {
 public:
  /// Opens `path` and checks its bands and georeference. Errors name the file.
  static Result<std::unique_ptr<GdalImagery>> open(const std::string& path, const GdalImageryOptions& o = {});
  /// The same with a raster already open.
  static Result<std::unique_ptr<GdalImagery>> fromRaster(io::GdalRaster raster, const GdalImageryOptions& o = {});

  const GeoReference& georef() const override { return georef_; }
  TileGrid grid() const override { return TileGrid{info().height, info().width, o_.tile_px}; }
  /// Reads the window from the file (thread-safe: one read at a time).
  GrayImage region(int r0, int c0, int rows, int cols) const override;
  /// The first read error (its pixels were returned as 0), if any.
  Result<void> status() const override;
  /// "GTiff, WGS 84 / UTM zone 33N (EPSG:32633), RGB to grey".
  std::string describe() const override;

  const io::RasterInfo& info() const { return raster_.info(); }
  void setTerrainHeight(double h_m) { georef_.terrain_h_m = h_m; }
  /// Pixels asked of GDAL so far (window pixels × bands read).
  std::uint64_t pixelsRead() const { return pixels_read_.load(); }
  /// "grey", "grey + alpha", "RGB", "RGB + alpha": how the bands are read.
  std::string layout() const;

 private:
  GdalImagery(io::GdalRaster raster, GeoReference georef, const GdalImageryOptions& o);
  mutable std::mutex m_;  // GDAL datasets are not thread-safe
  io::GdalRaster raster_;
  GeoReference georef_;
  GdalImageryOptions o_;
  int grey_ = 0, red_ = 0, green_ = 0, blue_ = 0, alpha_ = 0;  ///< 1-based bands; 0: none
  mutable std::atomic<std::uint64_t> pixels_read_{0};
  mutable std::string error_;  ///< guarded by m_
};

}  // namespace magvis::vision
