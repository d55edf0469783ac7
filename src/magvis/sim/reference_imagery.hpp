#pragma once
// Procedural reference imagery over the simulated area, deterministic by seed:
// every pixel is a pure function of (seed, pixel position), so any tile, in any
// order, on any thread, gives the same pixels, and tiles agree at their edges.
//
// It draws the land-cover classes of the TerrainMap (sim/terrain.hpp):
//  - fields: a patchwork of parcels (jittered grid, 80-300 m) with their own
//    tone, crop rows at their own orientation and fine texture; field edges
//    and tracks between some parcels;
//  - roads: a loose network of straight roads with bright asphalt and
//    dark shoulders;
//  - towns: dense blocks of buildings (bright and dark roofs with shadows),
//    streets between them;
//  - forest: dark, smooth, low-contrast (featureless at the camera's scale);
//  - water: uniform and dark with a faint smooth gradient (featureless).
// Class boundaries follow the terrain raster (50 m cells) with a noisy edge.
//
// The georeference is GeoReference::local at the north-west corner of the
// terrain raster with ground sample distance gsd_m.
#include <cstdint>
#include <memory>

#include "magvis/sim/terrain.hpp"
#include "magvis/vision/reference.hpp"

namespace magvis::sim {

struct ReferenceImageryOptions {
  double gsd_m = 1.0;       ///< ground sample distance [m/pixel]
  int tile_px = 512;        ///< tile size [pixels]
  double terrain_h_m = 0.0; ///< flat terrain height above the ellipsoid [m]
  std::uint64_t seed = 11;
};

class ProceduralImagery : public vision::ReferenceImagery {
 public:
  ProceduralImagery(std::shared_ptr<const TerrainMap> terrain, const ReferenceImageryOptions& o);
  const vision::GeoReference& georef() const override { return georef_; }
  vision::TileGrid grid() const override { return grid_; }
  vision::GrayImage region(int r0, int c0, int rows, int cols) const override;
  /// One pixel (full-image coordinates); the same value region() gives.
  std::uint8_t pixel(int row, int col) const;
  const TerrainMap& terrain() const { return *terrain_; }

 private:
  std::shared_ptr<const TerrainMap> terrain_;
  ReferenceImageryOptions o_;
  vision::GeoReference georef_;
  vision::TileGrid grid_;
};

}  // namespace magvis::sim
