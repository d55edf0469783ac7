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
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "magvis/sim/terrain.hpp"
#include "magvis/vision/reference.hpp"

namespace magvis::sim {

/// A ground control target painted on the imagery: a bright (or dark) disk at
/// a known position (checks of the camera geometry, survey markers).
struct GroundMarker {
  double lat_deg = 0.0, lon_deg = 0.0;  ///< centre [deg]
  double radius_m = 2.0;                ///< [m]
  double tone = 255.0;                  ///< grey level inside [0..255]
};

/// Another epoch of the same land (the world a camera sees a season or a
/// year after the reference was taken; docs/vision.md). seed 0: the
/// reference's own epoch. Each parcel is re-drawn (tone, crop or bare, row
/// direction and period, texture) with probability parcel_change; the fine
/// texture and pixel noise are the epoch's own; the grey levels pass through
/// another response curve, 255 (v/255)^gamma, inverted when `invert`.
struct ImageryEpoch {
  std::uint64_t seed = 0;
  double parcel_change = 0.3;  ///< share of parcels re-drawn [-]
  double gamma = 1.0;          ///< response curve exponent [-]
  bool invert = false;         ///< bright where the reference is dark
};

struct ReferenceImageryOptions {
  double gsd_m = 1.0;        ///< ground sample distance [m/pixel]
  int tile_px = 512;         ///< tile size [pixels]
  double terrain_h_m = 0.0;  ///< flat terrain height above the ellipsoid [m]
  std::uint64_t seed = 11;
  int cache_tiles = 512;              ///< generated tiles kept (least recently used dropped) [-]
  std::vector<GroundMarker> markers;  ///< painted over everything else
  ImageryEpoch epoch;                 ///< the reference's own by default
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
  const ReferenceImageryOptions& options() const { return o_; }
  /// Land-cover class drawn at full-image pixel (col x, row y), with the same
  /// noisy edge as the pixels (outside the raster: field).
  TerrainClass classAt(double row, double col) const;
  /// The terrain's cloud mask at full-image pixel (col x, row y), with a noisy edge.
  bool cloudAt(double row, double col) const;
  /// Both at once (the camera renderer's per-pixel lookup).
  void coverAt(double row, double col, TerrainClass& cls, bool& cloud) const;
  /// Tiles generated so far (cache misses) [-].
  std::uint64_t tilesGenerated() const;

 private:
  struct Segment {
    double x0, y0, x1, y1;  ///< image metres (x east, y south of the NW corner)
  };
  struct Block;
  using TilePtr = std::shared_ptr<const std::vector<std::uint8_t>>;
  void generate(int r0, int c0, int rows, int cols, std::uint8_t* out, int stride) const;
  void roadsNear(double x0, double y0, double x1, double y1, std::vector<Segment>& out) const;
  int cellClass(double x_m, double y_m) const;
  bool cellCloud(double x_m, double y_m) const;
  TilePtr tile(int tr, int tc) const;

  std::shared_ptr<const TerrainMap> terrain_;
  ReferenceImageryOptions o_;
  vision::GeoReference georef_;
  vision::TileGrid grid_;
  // image metres -> route-frame north/east: north = n_nw_ − y·s_north_, east = e_nw_ + x·s_east_
  double n_nw_ = 0.0, e_nw_ = 0.0, s_north_ = 1.0, s_east_ = 1.0;
  std::vector<std::uint8_t> uniform_;  ///< per raster cell: bit 0 class, bit 1 cloud same in all 8 neighbours
  std::vector<Vec2> marker_px_;        ///< marker centres, full-image pixels (x, y)

  mutable std::mutex mutex_;
  mutable std::list<std::int64_t> lru_;  ///< most recent first
  mutable std::unordered_map<std::int64_t, std::pair<TilePtr, std::list<std::int64_t>::iterator>> cache_;
  mutable std::uint64_t generated_ = 0;
};

}  // namespace magvis::sim
