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

/// One epoch of the same land (docs/vision.md, "Two epochs"): the reference
/// orthophoto's, or the world a camera sees a season or a year later.
///  - season (seed ≠ 0): each parcel is re-drawn (tone, crop or bare, row
///    direction and period, texture) with probability parcel_change; the
///    fine texture and pixel noise are the epoch's own;
///  - sun: shadows of buildings and of forest edges fall away from the sun's
///    azimuth, as long as the heights over the tangent of its elevation;
///  - change (change_seed ≠ 0): a share change_fraction of change_cell_m
///    patches is another land: new buildings on a field, a field where the
///    forest was cleared, forest grown on a field;
///  - sensor: the grey levels pass through 255 (v/255)^gamma (inverted when
///    `invert`), then a Gaussian blur of blur_px and JPEG compression of
///    quality jpeg_quality (0: none), tile by tile (tiles are whole 8 × 8
///    blocks, so the result is a function of the pixel's position still);
///  - georeferencing (georef_sigma_m > 0): the land is drawn shifted by a
///    random offset per georef_block_m block, as a mosaic of orthophotos each
///    with its own error (the pixels' stated georeference is unchanged).
struct ImageryEpoch {
  std::uint64_t seed = 0;  ///< season draw (0: the land's own)
  double parcel_change = 0.3;
  double gamma = 1.0;
  bool invert = false;
  double sun_azimuth_deg = 315.0, sun_elevation_deg = 60.0;
  std::uint64_t change_seed = 0;
  double change_fraction = 0.0, change_cell_m = 120.0;
  double blur_px = 0.0;
  int jpeg_quality = 0;
  std::uint64_t georef_seed = 0;
  double georef_sigma_m = 0.0, georef_block_m = 2048.0;
};

/// Heights of the land: hills (value noise of scale_m, within ± amplitude_m
/// of terrain_h_m) in the georeference's DEM, and buildings standing on them
/// (ProceduralImagery::buildingHeight).
struct ReliefModel {
  double amplitude_m = 0.0;  ///< 0: flat
  double scale_m = 3000.0;
  std::uint64_t seed = 0;
  double dem_cell_m = 20.0;  ///< the DEM's sampling [m]
  bool buildings = false;    ///< buildings stand up when a camera renders it (sim/camera_sim.hpp)
};

struct ReferenceImageryOptions {
  double gsd_m = 1.0;        ///< ground sample distance [m/pixel]
  int tile_px = 512;         ///< tile size [pixels]
  double terrain_h_m = 0.0;  ///< flat terrain height above the ellipsoid [m]
  std::uint64_t seed = 11;
  int cache_tiles = 512;              ///< generated tiles kept (least recently used dropped) [-]
  std::vector<GroundMarker> markers;  ///< painted over everything else
  ImageryEpoch epoch;                 ///< the reference's own by default
  ReliefModel relief;                 ///< flat by default
  double building_height_m = 6.0;     ///< town buildings: this, ± 40 % [m]
  double tree_height_m = 15.0;        ///< forest edges [m]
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
  bool synthetic() const override { return true; }
  /// The land's shift at pixel (row, col) in this epoch's mosaic (the
  /// georeferencing error, georef_sigma_m): the pixel shows the land
  /// (x, y) + shift of the stated georeference [m, x east, y south].
  Vec2 mosaicShift(int row, int col) const;
  /// The terrain height at full-image pixel (col x, row y) [m above the
  /// ellipsoid] (the georeference's DEM).
  double groundHeight(double row, double col) const { return georef_.heightAt(col, row); }
  /// The height over the ground of a building standing at full-image pixel
  /// (col x, row y) (0: none) [m]; none is taller than maxBuildingHeight().
  double buildingHeight(double row, double col) const;
  double maxBuildingHeight() const { return 1.4 * o_.building_height_m; }
  /// Whether a building may stand within reach of pixel (row, col): a town,
  /// or a change patch of new buildings.
  bool builtUp(double row, double col) const;

 private:
  struct Segment {
    double x0, y0, x1, y1;  ///< image metres (x east, y south of the NW corner)
  };
  struct Block;
  using TilePtr = std::shared_ptr<const std::vector<std::uint8_t>>;
  void generate(int r0, int c0, int rows, int cols, std::uint8_t* out, int stride) const;
  /// generate() then the sensor's blur and compression (one tile).
  void generateTile(int r0, int c0, int rows, int cols, std::uint8_t* out, int stride) const;
  bool postProcessed() const { return o_.epoch.blur_px > 0.0 || o_.epoch.jpeg_quality > 0; }
  /// The change patch holding image metres (x, y): 0 none, 1 new buildings,
  /// 2 field → forest, 3 forest → field; `h` its hash.
  int changeAt(double x_m, double y_m, std::uint64_t& h) const;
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
  double sun_x_ = 0.0, sun_y_ = 0.0;   ///< shadow offset per metre of height (x east, y south) [m/m]
  std::vector<std::uint8_t> near_;  ///< per raster cell: bit 0 a forest within a tree's shadow, bit 1 a town next to it
  std::uint8_t nearAt(double x_m, double y_m) const;
  std::uint64_t change_salt_ = 0;

  mutable std::mutex mutex_;
  mutable std::list<std::int64_t> lru_;  ///< most recent first
  mutable std::unordered_map<std::int64_t, std::pair<TilePtr, std::list<std::int64_t>::iterator>> cache_;
  mutable std::uint64_t generated_ = 0;
};

}  // namespace magvis::sim
