#pragma once
// The landmark database (seed §2.2.2-2.2.3): keypoints of the reference
// imagery with their descriptors and world coordinates, built per tile so a
// search window touches only the tiles it overlaps (ARCHITECTURE.md §7).
// Keypoints are detected on the tile with a border of `border_px` pixels
// around it and kept when they fall inside the tile itself, so features at tile
// edges are neither lost nor doubled. For ORB the border is raised to the
// pyramid's reach, edgeThreshold × scale^(levels−1) pixels (112 with the
// defaults), since ORB ignores that many pixels of each level at an image edge.
// Keypoint positions are mapped from their pyramid level to full-image pixels
// exactly (centre-aligned level sizes), in tiles and in frames alike.
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/vision/reference.hpp"

namespace magvis::vision {

enum class DetectorKind : std::uint8_t { kOrb = 0, kAkaze = 1, kSift = 2 };
const char* toString(DetectorKind k);
Result<DetectorKind> detectorFromString(const std::string& s);

struct DetectorOptions {
  DetectorKind kind = DetectorKind::kOrb;
  int max_features = 1000;      ///< per camera frame (ORB/SIFT; AKAZE keeps the strongest this many)
  int tile_features = 3000;     ///< per reference tile
  float orb_scale = 1.2f;       ///< ORB pyramid scale factor
  int orb_levels = 8;           ///< ORB pyramid levels
  int orb_fast_threshold = 12;  ///< ORB FAST threshold
  int border_px = 32;           ///< detection border around a tile [pixels]
};

/// Descriptor storage: rows × cols of uint8 (ORB, AKAZE: binary, Hamming) or
/// float32 (SIFT: L2), row-major in `bytes`.
struct Descriptors {
  bool binary = true;
  int rows = 0, cols = 0;  ///< cols: bytes per row (binary) or floats per row
  std::vector<std::uint8_t> bytes;
};

struct Landmark {
  float x = 0.0f, y = 0.0f;  ///< reference pixel (full-image coordinates)
  float size = 0.0f, angle = 0.0f, response = 0.0f;
  int octave = 0;
  double lat_rad = 0.0, lon_rad = 0.0, h_m = 0.0;  ///< world position
};

struct LandmarkTile {
  int tr = 0, tc = 0;
  DetectorKind kind = DetectorKind::kOrb;
  std::vector<Landmark> landmarks;
  Descriptors desc;             ///< one row per landmark
  double valid_fraction = 1.0;  ///< share of the tile's pixels with data
};

/// Detects and describes one tile of `ref`.
LandmarkTile buildTile(const ReferenceImagery& ref, int tr, int tc, const DetectorOptions& o);

/// Landmark tiles on demand: from a database loaded whole (io::readLandmarks),
/// or built from a ReferenceImagery the first time a tile is asked for, then
/// kept. Thread-safe.
class LandmarkStore {
 public:
  /// Tiles built from `ref` when first needed.
  LandmarkStore(std::shared_ptr<const ReferenceImagery> ref, const DetectorOptions& o);
  /// A database built offline (all its tiles); `grid`/`georef` of its
  /// imagery, and its pixels when the database carries them (`pixels`: for
  /// the area correlator; no tile is built from them).
  LandmarkStore(TileGrid grid, GeoReference georef, DetectorOptions o, std::vector<LandmarkTile> tiles,
                std::shared_ptr<const ReferenceImagery> pixels = nullptr);

  const TileGrid& grid() const { return grid_; }
  const GeoReference& georef() const { return georef_; }
  const DetectorOptions& detector() const { return o_; }
  /// The tile, or nullptr outside the grid.
  std::shared_ptr<const LandmarkTile> tile(int tr, int tc) const;
  std::size_t tilesBuilt() const;
  /// The reference pixels the tiles come from (nullptr when the store holds
  /// a database without them).
  const std::shared_ptr<const ReferenceImagery>& imagery() const { return ref_; }

 private:
  std::shared_ptr<const ReferenceImagery> ref_;
  bool on_demand_ = false;  ///< tiles built from ref_ when first asked for
  TileGrid grid_;
  GeoReference georef_;
  DetectorOptions o_;
  mutable std::mutex m_;
  mutable std::unordered_map<std::int64_t, std::shared_ptr<const LandmarkTile>> tiles_;
};

}  // namespace magvis::vision
