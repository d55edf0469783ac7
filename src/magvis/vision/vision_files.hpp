#pragma once
// Vision data in HDF5: the landmark database (`magvis vision build-db`) and
// magvis's own georeferenced reference image format. Layouts in
// docs/file-formats.md ("Landmark database", "Reference image (HDF5)").
#include <memory>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/vision/landmarks.hpp"
#include "magvis/vision/reference.hpp"

namespace magvis::vision {

struct LandmarkDatabase {
  vision::TileGrid grid;
  vision::GeoReference georef;
  vision::DetectorOptions detector;
  std::vector<vision::LandmarkTile> tiles;
  std::string source;  ///< the reference image it was built from
  /// The file holds the reference's pixels too (/image, tile by tile: what
  /// the area correlator reads; readLandmarkPixels).
  bool has_pixels = false;
};

/// Writes a database; with `pixels` (the imagery the tiles were built from,
/// of db.grid's size) its pixels too, read and written one tile at a time.
Result<void> writeLandmarks(const std::string& path, const LandmarkDatabase& db,
                            const vision::ReferenceImagery* pixels = nullptr);
/// Reads a database (its landmarks; not its pixels); errors name the file,
/// the dataset and the value.
Result<LandmarkDatabase> readLandmarks(const std::string& path);
/// The reference pixels a database holds (db.has_pixels), with its
/// georeference, read window by window from the file as the correlator asks.
Result<std::shared_ptr<const vision::ReferenceImagery>> readLandmarkPixels(const std::string& path,
                                                                           const LandmarkDatabase& db);

/// magvis's reference image: /image (uint8 rows × cols) with a local (north-up)
/// georeference, or a world-file one, and the terrain height.
Result<void> writeReferenceH5(const std::string& path, const vision::GrayImage& image, const vision::GeoReference& g);
/// Any reference image: .h5 through readReferenceH5's layout; a .tif/.tiff
/// that carries its own georeference (GeoTIFF: a geotransform and a CRS)
/// through vision::GdalImagery, read window by window; anything else (PNG,
/// JPEG, TIFF with a world file) through vision::readReferenceImage, in
/// memory. `utm_zone` (> 0) and `utm_north` are for world files: given with a
/// GeoTIFF, they must agree with its CRS. `terrain_h_m` sets the flat terrain
/// height of images without one.
Result<std::unique_ptr<vision::ReferenceImagery>> readReference(const std::string& path, int tile_px = 512,
                                                                int utm_zone = 0, bool utm_north = true,
                                                                double terrain_h_m = 0.0);

}  // namespace magvis::vision
