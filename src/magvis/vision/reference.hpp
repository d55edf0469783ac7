#pragma once
// Reference imagery in fixed-size tiles (ARCHITECTURE.md §7): a georeferenced
// image too large to hold whole is read, or generated, tile by tile. Tile
// (tr, tc) covers pixel rows [tr·T, tr·T + T) and columns [tc·T, tc·T + T) of
// the full image (T = tile_px; the last row/column of tiles may be cut by the
// image size).
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "magvis/core/result.hpp"
#include "magvis/vision/georef.hpp"
#include "magvis/vision/image.hpp"

namespace magvis::vision {

struct TileGrid {
  int rows_px = 0, cols_px = 0;  ///< the full image
  int tile_px = 512;
  int tileRows() const { return (rows_px + tile_px - 1) / tile_px; }
  int tileCols() const { return (cols_px + tile_px - 1) / tile_px; }
  bool contains(int tr, int tc) const { return tr >= 0 && tc >= 0 && tr < tileRows() && tc < tileCols(); }
};

/// A source of reference pixels: a file held in memory, a file read window
/// by window (GdalImagery), or a procedural generator (sim).
/// Implementations are thread-safe for const use.
class ReferenceImagery {
 public:
  virtual ~ReferenceImagery() = default;
  virtual const GeoReference& georef() const = 0;
  virtual TileGrid grid() const = 0;
  /// Pixels of rows [r0, r0 + rows) and columns [c0, c0 + cols) of the full
  /// image; pixels outside the image are 0 (and counted as no data).
  virtual GrayImage region(int r0, int c0, int rows, int cols) const = 0;
  /// The first error met while reading (a damaged block of a file; its
  /// pixels were returned as 0), if any.
  virtual Result<void> status() const { return {}; }
  /// What the pixels and the georeference come from, for reports ("" when
  /// there is nothing to say).
  virtual std::string describe() const { return {}; }
  /// Pixels drawn on demand by a simulator (their drawing is not what a
  /// deployment's read would cost: the vision pipeline leaves it out of its
  /// processing time).
  virtual bool synthetic() const { return false; }
};

/// A whole image held in memory (a file read by readReferenceImage or io).
class InMemoryImagery : public ReferenceImagery {
 public:
  InMemoryImagery(GrayImage image, GeoReference georef, int tile_px = 512)
      : image_(std::move(image)), georef_(std::move(georef)), tile_px_(tile_px) {}
  const GeoReference& georef() const override { return georef_; }
  TileGrid grid() const override { return TileGrid{image_.rows, image_.cols, tile_px_}; }
  GrayImage region(int r0, int c0, int rows, int cols) const override;
  const GrayImage& image() const { return image_; }

 private:
  GrayImage image_;
  GeoReference georef_;
  int tile_px_;
};

/// Reads a PNG, JPEG or TIFF (converted to 8-bit grey) and its world file
/// (REF.pgw / .jgw / .tfw, or .wld, beside it; `utm_zone` > 0 reads the world
/// file in UTM metres of that zone, else in degrees). Errors name the file.
/// The largest image readImageFile decodes: 1e8 pixels (100 MB of grey, up
/// to 400 MB while a colour file is decoded); the size is read from the
/// file's header first.
constexpr double kMaxImagePixels = 1e8;
Result<GrayImage> readImageFile(const std::string& path);
Result<std::unique_ptr<InMemoryImagery>> readReferenceImage(const std::string& path, int utm_zone = 0,
                                                            bool utm_north = true, int tile_px = 512);
/// Writes a grey image as PNG (or any format OpenCV infers from the extension).
Result<void> writeImageFile(const std::string& path, const GrayImage& image);

}  // namespace magvis::vision
