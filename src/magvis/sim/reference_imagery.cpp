#include "magvis/sim/reference_imagery.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/sim/noise.hpp"

namespace magvis::sim {

namespace c = magvis::constants;

namespace {

// Salts of the independent noise sources (xor-ed into the seed).
enum Salt : std::uint64_t {
  kSaltEdgeN = 0x1000,
  kSaltEdgeE = 0x2000,
  kSaltCloudN = 0x3000,
  kSaltCloudE = 0x4000,
  kSaltBand = 0x5000,
  kSaltBandCols = 0x6000,
  kSaltBoundary = 0x7000,
  kSaltParcel = 0x8000,
  kSaltTexture = 0x9000,
  kSaltSpot = 0xA000,
  kSaltPixel = 0xB000,
  kSaltRoadNode = 0xC000,
  kSaltRoadLink = 0xD000,
  kSaltLot = 0xE000,
  kSaltForest = 0xF000,
  kSaltWater = 0x10000,
  kSaltChange = 0x11000,
  kSaltMosaic = 0x12000,
  kSaltRelief = 0x13000,
};

// Scales of the drawing [m].
constexpr double kEdgeAmp_m = 12.0;  // class boundaries wander this far from the raster's cell edges
constexpr double kEdgeScale_m = 40.0;
constexpr double kBand_m = 190.0;       // parcel rows: nominal height, jittered ±20 %
constexpr double kRoadCell_m = 1800.0;  // road network nodes: one per cell, jittered
constexpr double kRoadHalf_m = 3.5;     // asphalt half width
constexpr double kShoulder_m = 1.8;     // dark shoulder beyond it
constexpr double kSpotCell_m = 24.0;    // bushes, bales: at most one per cell
constexpr double kTownBlock_m = 84.0;   // street grid
constexpr double kStreet_m = 10.0;
constexpr double kLotX_m = 14.0, kLotY_m = 16.0;

inline std::uint64_t salted(std::uint64_t seed, std::uint64_t salt) { return noise::mix(seed ^ (salt * 0x9E37ULL)); }

inline float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

inline std::int64_t floorInt(double v) { return static_cast<std::int64_t>(std::floor(v)); }

// Trapezoid wave of period 1 in [-1, 1]: steep flanks, flat tops (crop rows).
inline float rows01(double t) {
  const double f = t - std::floor(t);
  return clampf(static_cast<float>(3.0 * (std::abs(2.0 * f - 1.0) * 2.0 - 1.0)), -1.0f, 1.0f);
}

// A town lot's building (kLotX_m × kLotY_m lots, 85 % built): its rectangle
// in lot metres, its height and roof.
struct LotBuilding {
  bool built = false;
  double a0 = 0, a1 = 0, b0 = 0, b1 = 0;  // [a0, a1) × [b0, b1), lot metres
  double height_m = 0.0;
  bool bright = false, ridge_x = false;
};
LotBuilding lotBuilding(std::uint64_t s_lot, std::int64_t li, std::int64_t lj, double building_h) {
  LotBuilding b;
  const std::uint64_t h = noise::hash(s_lot, li, lj);
  const float u0 = noise::unit(h), u1 = noise::unit(noise::mix(h)), u2 = noise::unit(noise::mix(h + 1));
  b.a0 = 2.0 + 2.5 * u1;
  b.a1 = kLotX_m - 2.0 - 2.5 * u2;
  b.b0 = 2.0 + 2.0 * u2;
  b.b1 = kLotY_m - 3.0 - 2.0 * u1;
  b.built = u0 < 0.85f;
  b.bright = noise::unit(noise::mix(h + 2)) < 0.55f;
  b.ridge_x = u1 < 0.5f;
  b.height_m = building_h * (0.6 + 0.8 * static_cast<double>(noise::unit(noise::mix(h + 3))));
  return b;
}
// The building of a change patch of side `cell` (kind 1): a large block.
LotBuilding patchBuilding(std::uint64_t h, double cell, double building_h) {
  LotBuilding b;
  const float u1 = noise::unit(noise::mix(h + 11)), u2 = noise::unit(noise::mix(h + 12)),
              u3 = noise::unit(noise::mix(h + 13)), u4 = noise::unit(noise::mix(h + 14));
  b.built = true;
  b.a0 = cell * (0.12 + 0.2 * u1);
  b.a1 = cell * (0.88 - 0.2 * u2);
  b.b0 = cell * (0.12 + 0.2 * u3);
  b.b1 = cell * (0.88 - 0.2 * u4);
  b.bright = noise::unit(noise::mix(h + 15)) < 0.6f;
  b.ridge_x = u1 < 0.5f;
  b.height_m = building_h * (0.6 + 0.8 * static_cast<double>(noise::unit(noise::mix(h + 16))));
  return b;
}
inline bool inside(const LotBuilding& b, double lx, double ly) {
  return b.built && lx >= b.a0 && lx < b.a1 && ly >= b.b0 && ly < b.b1;
}
// Its roof (two halves of a ridge) at lot metres (lx, ly) inside it.
inline float roofTone(const LotBuilding& b, double lx, double ly) {
  const bool half = b.ridge_x ? (ly - b.b0 < 0.5 * (b.b1 - b.b0)) : (lx - b.a0 < 0.5 * (b.a1 - b.a0));
  return b.bright ? (half ? 215.0f : 190.0f) : (half ? 80.0f : 62.0f);
}

}  // namespace

// Per-row state of the parcel patchwork: the band (row of parcels) the row lies in.
struct ProceduralImagery::Block {
  std::vector<Segment> roads;
  std::int64_t band = 0;
  double band_y0 = 0.0, band_y1 = 0.0;  // image metres
  bool track_top = false, track_bottom = false;
  double col_spacing = 0.0, col_offset = 0.0;
};

ProceduralImagery::ProceduralImagery(std::shared_ptr<const TerrainMap> terrain, const ReferenceImageryOptions& o)
    : terrain_(std::move(terrain)), o_(o) {
  const TerrainMap& t = *terrain_;
  const RouteFrame& f = t.frame();
  n_nw_ = t.north0_m() + t.rows() * t.cell_m();
  e_nw_ = t.east0_m();
  geo::Lla origin;
  f.toLatLon(Vec2(n_nw_, e_nw_), origin.lat_rad, origin.lon_rad);
  origin.h_m = o_.terrain_h_m;
  georef_ = vision::GeoReference::local(origin, o_.gsd_m);
  georef_.terrain_h_m = o_.terrain_h_m;
  // The georeference's metres per radian (at the NW corner, on the ellipsoid)
  // against the route frame's: both are linear in latitude and longitude.
  s_north_ = f.m_per_rad_lat / geo::metresPerRadianLat(origin.lat_rad, 0.0);
  s_east_ = f.m_per_rad_lon / geo::metresPerRadianLon(origin.lat_rad, 0.0);
  const Vec2 ne = f.toNe(origin.lat_rad, origin.lon_rad);
  n_nw_ = ne.x();
  e_nw_ = ne.y();
  grid_.rows_px = static_cast<int>(std::ceil(t.rows() * t.cell_m() / o_.gsd_m));
  grid_.cols_px = static_cast<int>(std::ceil(t.cols() * t.cell_m() / o_.gsd_m));
  grid_.tile_px = o_.tile_px;

  // Cells whose 8 neighbours all have the same class (cloud): the noisy edge
  // (≤ kEdgeAmp_m < one cell) cannot change them.
  const int ny = t.rows(), nx = t.cols();
  uniform_.assign(static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx), 0);
  auto idx = [nx](int i, int j) {
    return static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(j);
  };
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < nx; ++j) {
      bool same_class = true, same_cloud = true;
      const std::uint8_t k = t.classes()[idx(i, j)], cl = t.clouds()[idx(i, j)];
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj) {
          const int ii = i + di, jj = j + dj;
          const bool inside = ii >= 0 && jj >= 0 && ii < ny && jj < nx;
          const std::uint8_t kk = inside ? t.classes()[idx(ii, jj)] : static_cast<std::uint8_t>(TerrainClass::kField);
          const std::uint8_t cc = inside ? t.clouds()[idx(ii, jj)] : std::uint8_t{0};
          same_class = same_class && kk == k;
          same_cloud = same_cloud && cc == cl;
        }
      uniform_[idx(i, j)] = static_cast<std::uint8_t>((same_class ? 1 : 0) | (same_cloud ? 2 : 0));
    }

  for (const GroundMarker& m : o_.markers)
    marker_px_.push_back(georef_.toPixel(m.lat_deg * c::kDegToRad, m.lon_deg * c::kDegToRad));

  // Shadows fall away from the sun: per metre of height, 1 / tan(elevation) along azimuth + 180°.
  const double az = o_.epoch.sun_azimuth_deg * c::kDegToRad;
  const double per_m = 1.0 / std::tan(std::clamp(o_.epoch.sun_elevation_deg, 5.0, 89.0) * c::kDegToRad);
  change_salt_ = salted(o_.epoch.change_seed, kSaltChange);
  sun_x_ = -std::sin(az) * per_m;
  sun_y_ = std::cos(az) * per_m;

  // Cells within a tree's shadow (and the class edges' wander) of a forest
  // cell, and within reach of a town's buildings: the per-pixel tests of
  // generate() and builtUp() look only there.
  {
    const double reach_m = o_.tree_height_m * per_m + 2.0 * kEdgeAmp_m;
    const int R = std::max(1, static_cast<int>(std::ceil(reach_m / t.cell_m())));
    near_.assign(uniform_.size(), 0);
    for (int i = 0; i < ny; ++i)
      for (int j = 0; j < nx; ++j) {
        const std::uint8_t k = t.classes()[idx(i, j)];
        if (k != static_cast<std::uint8_t>(TerrainClass::kForest) &&
            k != static_cast<std::uint8_t>(TerrainClass::kTown))
          continue;
        const int r = k == static_cast<std::uint8_t>(TerrainClass::kForest) ? R : 1;
        const std::uint8_t bit = k == static_cast<std::uint8_t>(TerrainClass::kForest) ? 1 : 2;
        for (int ii = std::max(0, i - r); ii <= std::min(ny - 1, i + r); ++ii)
          for (int jj = std::max(0, j - r); jj <= std::min(nx - 1, j + r); ++jj) near_[idx(ii, jj)] |= bit;
      }
  }

  // Relief: the DEM on a lattice of dem_cell_m metres (the same points for
  // every sample distance that divides it), normalised to ± amplitude over
  // the lattice.
  if (o_.relief.amplitude_m > 0.0) {
    const int step = std::max(1, static_cast<int>(std::lround(o_.relief.dem_cell_m / o_.gsd_m)));
    const int nr = static_cast<int>(std::ceil(static_cast<double>(grid_.rows_px) / step)) + 1;
    const int nc = static_cast<int>(std::ceil(static_cast<double>(grid_.cols_px) / step)) + 1;
    std::vector<float> raw(static_cast<std::size_t>(nr) * static_cast<std::size_t>(nc));
    const std::uint64_t sr = salted(o_.relief.seed, kSaltRelief);
    for (int i = 0; i < nr; ++i)
      for (int j = 0; j < nc; ++j)
        raw[static_cast<std::size_t>(i) * static_cast<std::size_t>(nc) + static_cast<std::size_t>(j)] = noise::fractal(
            sr, j * step * o_.gsd_m, i * step * o_.gsd_m, o_.relief.scale_m, 4);
    const auto [lo_it, hi_it] = std::minmax_element(raw.begin(), raw.end());
    const double lo = *lo_it, span = *hi_it > *lo_it ? *hi_it - *lo_it : 1.0;
    georef_.dem_rows = nr;
    georef_.dem_cols = nc;
    georef_.dem_step = step;
    georef_.dem_h_m.resize(raw.size());
    for (std::size_t k = 0; k < raw.size(); ++k)
      georef_.dem_h_m[k] = static_cast<float>(o_.terrain_h_m +
                                              o_.relief.amplitude_m * (2.0 * (raw[k] - lo) / span - 1.0));
  }
}

Vec2 ProceduralImagery::mosaicShift(int row, int col) const {
  if (!(o_.epoch.georef_sigma_m > 0.0)) return Vec2::Zero();
  const double b = o_.epoch.georef_block_m;
  const std::int64_t bi = floorInt(row * o_.gsd_m / b), bj = floorInt(col * o_.gsd_m / b);
  const std::uint64_t h = noise::hash(salted(o_.epoch.georef_seed, kSaltMosaic), bi, bj);
  // Box-Muller from two uniforms of the block's hash.
  const double u1 = std::max(1e-9, static_cast<double>(noise::unit(h))), u2 = noise::unit(noise::mix(h));
  const double r = o_.epoch.georef_sigma_m * std::sqrt(-2.0 * std::log(u1));
  return Vec2(r * std::cos(2.0 * c::kPi * u2), r * std::sin(2.0 * c::kPi * u2));
}

int ProceduralImagery::changeAt(double x_m, double y_m, std::uint64_t& h) const {
  if (o_.epoch.change_seed == 0 || !(o_.epoch.change_fraction > 0.0)) return 0;
  const double cell = o_.epoch.change_cell_m;
  h = noise::hash(change_salt_, floorInt(y_m / cell), floorInt(x_m / cell));
  if (!(noise::unit(h) < o_.epoch.change_fraction)) return 0;
  const float k = noise::unit(noise::mix(h));
  return k < 0.5f ? 1 : (k < 0.75f ? 2 : 3);
}

int ProceduralImagery::cellClass(double x_m, double y_m) const {
  const TerrainMap& t = *terrain_;
  auto lookup = [&](double x, double y, bool& uniform) -> int {
    const double north = n_nw_ - y * s_north_, east = e_nw_ + x * s_east_;
    const auto i = floorInt((north - t.north0_m()) / t.cell_m()), j = floorInt((east - t.east0_m()) / t.cell_m());
    if (i < 0 || j < 0 || i >= t.rows() || j >= t.cols()) {
      uniform = false;
      return static_cast<int>(TerrainClass::kField);
    }
    const auto k = static_cast<std::size_t>(i) * static_cast<std::size_t>(t.cols()) + static_cast<std::size_t>(j);
    uniform = (uniform_[k] & 1) != 0;
    return t.classes()[k];
  };
  bool uniform = false;
  const int k = lookup(x_m, y_m, uniform);
  if (uniform) return k;
  const double dx = kEdgeAmp_m * noise::fractal(salted(o_.seed, kSaltEdgeE), x_m, y_m, kEdgeScale_m, 2);
  const double dy = kEdgeAmp_m * noise::fractal(salted(o_.seed, kSaltEdgeN), x_m, y_m, kEdgeScale_m, 2);
  return lookup(x_m + dx, y_m + dy, uniform);
}

bool ProceduralImagery::cellCloud(double x_m, double y_m) const {
  const TerrainMap& t = *terrain_;
  auto lookup = [&](double x, double y, bool& uniform) -> bool {
    const double north = n_nw_ - y * s_north_, east = e_nw_ + x * s_east_;
    const auto i = floorInt((north - t.north0_m()) / t.cell_m()), j = floorInt((east - t.east0_m()) / t.cell_m());
    if (i < 0 || j < 0 || i >= t.rows() || j >= t.cols()) {
      uniform = false;
      return false;
    }
    const auto k = static_cast<std::size_t>(i) * static_cast<std::size_t>(t.cols()) + static_cast<std::size_t>(j);
    uniform = (uniform_[k] & 2) != 0;
    return t.clouds()[k] != 0;
  };
  bool uniform = false;
  const bool cl = lookup(x_m, y_m, uniform);
  if (uniform) return cl;
  const double dx = 2.0 * kEdgeAmp_m * noise::fractal(salted(o_.seed, kSaltCloudE), x_m, y_m, 2.0 * kEdgeScale_m, 2);
  const double dy = 2.0 * kEdgeAmp_m * noise::fractal(salted(o_.seed, kSaltCloudN), x_m, y_m, 2.0 * kEdgeScale_m, 2);
  return lookup(x_m + dx, y_m + dy, uniform);
}

TerrainClass ProceduralImagery::classAt(double row, double col) const {
  return static_cast<TerrainClass>(cellClass(col * o_.gsd_m, row * o_.gsd_m));
}

bool ProceduralImagery::cloudAt(double row, double col) const { return cellCloud(col * o_.gsd_m, row * o_.gsd_m); }

void ProceduralImagery::coverAt(double row, double col, TerrainClass& cls, bool& cloud) const {
  const TerrainMap& t = *terrain_;
  const double x = col * o_.gsd_m, y = row * o_.gsd_m;
  const double north = n_nw_ - y * s_north_, east = e_nw_ + x * s_east_;
  const auto i = floorInt((north - t.north0_m()) / t.cell_m()), j = floorInt((east - t.east0_m()) / t.cell_m());
  if (i >= 0 && j >= 0 && i < t.rows() && j < t.cols()) {
    const auto k = static_cast<std::size_t>(i) * static_cast<std::size_t>(t.cols()) + static_cast<std::size_t>(j);
    if (uniform_[k] == 3) {  // the common case: one lookup
      cls = static_cast<TerrainClass>(t.classes()[k]);
      cloud = t.clouds()[k] != 0;
      return;
    }
  }
  cloud = cellCloud(x, y);
  cls = static_cast<TerrainClass>(cellClass(x, y));
}

// Road network: one node per kRoadCell_m cell (jittered), links to the east
// and south neighbours with probability 0.45 each.
void ProceduralImagery::roadsNear(double x0, double y0, double x1, double y1, std::vector<Segment>& out) const {
  const std::uint64_t s_node = salted(o_.seed, kSaltRoadNode), s_link = salted(o_.seed, kSaltRoadLink);
  auto node = [&](std::int64_t I, std::int64_t J, double& x, double& y) {
    const std::uint64_t h = noise::hash(s_node, I, J);
    x = (static_cast<double>(J) + 0.5 + 0.6 * (noise::unit(h) - 0.5)) * kRoadCell_m;
    y = (static_cast<double>(I) + 0.5 + 0.6 * (noise::unit(noise::mix(h)) - 0.5)) * kRoadCell_m;
  };
  const double margin = kRoadHalf_m + kShoulder_m + 1.0;
  const std::int64_t i0 = floorInt(y0 / kRoadCell_m) - 1, i1 = floorInt(y1 / kRoadCell_m) + 1;
  const std::int64_t j0 = floorInt(x0 / kRoadCell_m) - 1, j1 = floorInt(x1 / kRoadCell_m) + 1;
  for (std::int64_t I = i0; I <= i1; ++I)
    for (std::int64_t J = j0; J <= j1; ++J) {
      double ax = 0, ay = 0;
      node(I, J, ax, ay);
      const std::uint64_t h = noise::hash(s_link, I, J);
      for (int d = 0; d < 2; ++d) {
        const float u = d == 0 ? noise::unit(h) : noise::unit(noise::mix(h));
        if (u >= 0.45f) continue;
        double bx = 0, by = 0;
        node(d == 0 ? I : I + 1, d == 0 ? J + 1 : J, bx, by);
        if (std::max(ax, bx) + margin < x0 || std::min(ax, bx) - margin > x1 || std::max(ay, by) + margin < y0 ||
            std::min(ay, by) - margin > y1)
          continue;
        out.push_back(Segment{ax, ay, bx, by});
      }
    }
}

void ProceduralImagery::generate(int r0, int c0, int rows, int cols, std::uint8_t* out, int stride) const {
  const double g = o_.gsd_m;
  // The mosaic block's shift (the caller keeps a call inside one block).
  const Vec2 shift = mosaicShift(r0, c0);
  const double sx = shift.x(), sy = shift.y();
  Block b;
  roadsNear(c0 * g + sx, r0 * g + sy, (c0 + cols) * g + sx, (r0 + rows) * g + sy, b.roads);
  const double tree_x = o_.tree_height_m * sun_x_, tree_y = o_.tree_height_m * sun_y_;
  const double cell = o_.epoch.change_cell_m;
  const std::uint64_t s_band = salted(o_.seed, kSaltBand), s_cols = salted(o_.seed, kSaltBandCols),
                      s_bound = salted(o_.seed, kSaltBoundary), s_parcel = salted(o_.seed, kSaltParcel),
                      s_tex = salted(o_.seed ^ o_.epoch.seed, kSaltTexture), s_spot = salted(o_.seed, kSaltSpot),
                      s_pix = salted(o_.seed ^ o_.epoch.seed, kSaltPixel), s_lot = salted(o_.seed, kSaltLot),
                      s_forest = salted(o_.seed, kSaltForest), s_water = salted(o_.seed, kSaltWater);
  auto bandEdge = [&](std::int64_t k) {
    return (static_cast<double>(k) + 0.4 * (noise::unit(noise::hash(s_band, k, 0)) - 0.5)) * kBand_m;
  };
  auto colEdge = [&](std::int64_t m) {
    return b.col_offset +
           (static_cast<double>(m) + 0.4 * (noise::unit(noise::hash(s_cols, b.band, m)) - 0.5)) * b.col_spacing;
  };

  for (int rr = 0; rr < rows; ++rr) {
    const int row = r0 + rr;
    const double y = row * g + sy;
    // The band of parcels this row lies in (edges jitter ±20 % of the band).
    std::int64_t k = floorInt(y / kBand_m);
    if (y < bandEdge(k))
      --k;
    else if (y >= bandEdge(k + 1))
      ++k;
    b.band = k;
    b.band_y0 = bandEdge(k);
    b.band_y1 = bandEdge(k + 1);
    b.track_top = noise::unit(noise::hash(s_bound, k, -1)) < 0.15f;
    b.track_bottom = noise::unit(noise::hash(s_bound, k + 1, -1)) < 0.15f;
    b.col_spacing = 130.0 + 90.0 * noise::unit(noise::hash(s_cols, k, -7));
    b.col_offset = b.col_spacing * noise::unit(noise::hash(s_cols, k, -9));
    const double dy_edge = std::min(y - b.band_y0, b.band_y1 - y);
    const bool dy_track = (y - b.band_y0 < b.band_y1 - y) ? b.track_top : b.track_bottom;

    std::int64_t m_cached = 0;
    double x_lo = 1.0, x_hi = 0.0;  // bounds of the cached parcel (empty)
    bool track_left = false, track_right = false;
    std::uint64_t ph = 0;
    float p_tone = 0, p_stripe_amp = 0, p_spot_p = 0, p_tex = 0;
    double p_cos = 1, p_sin = 0, p_period = 8;

    std::uint8_t* o = out + static_cast<std::ptrdiff_t>(rr) * stride;
    for (int cc = 0; cc < cols; ++cc) {
      const int col = c0 + cc;
      const double x = col * g + sx;
      int cls = cellClass(x, y);
      float v = 0.0f;
      bool roads_apply = false;
      // Change: another land in this patch (this epoch's).
      std::uint64_t ch = 0;
      const int change = (cls == static_cast<int>(TerrainClass::kField) ||
                          cls == static_cast<int>(TerrainClass::kForest))
                             ? changeAt(x, y, ch)
                             : 0;
      bool patch_done = false;
      if (change == 1) {
        const LotBuilding pb = patchBuilding(ch, cell, o_.building_height_m);
        const double lx = x - std::floor(x / cell) * cell, ly = y - std::floor(y / cell) * cell;
        if (inside(pb, lx, ly)) {
          v = roofTone(pb, lx, ly);
          patch_done = true;
        } else if (inside(pb, lx - pb.height_m * sun_x_, ly - pb.height_m * sun_y_)) {
          v = 32.0f;
          patch_done = true;
        } else {
          v = 128.0f + 8.0f * noise::lattice(s_tex, x / 3.0, y / 3.0);  // the yard around it
          patch_done = true;
          roads_apply = true;
        }
      } else if (change == 2) {
        cls = static_cast<int>(TerrainClass::kForest);  // grown on a field
      } else if (change == 3) {
        // Cleared: bare soil of the patch's own tone.
        v = 95.0f + 70.0f * noise::unit(noise::mix(ch + 21)) + 10.0f * noise::lattice(s_tex, x / 3.0, y / 3.0) +
            3.0f * noise::signedUnit(noise::hash(s_pix, row, col));
        patch_done = true;
        roads_apply = true;
      }
      if (patch_done) {
      } else if (cls == static_cast<int>(TerrainClass::kWater)) {
        v = 38.0f + 3.0f * noise::fractal(s_water, x, y, 700.0, 1);
      } else if (cls == static_cast<int>(TerrainClass::kForest)) {
        v = 52.0f + 3.0f * noise::fractal(s_forest, x, y, 30.0, 2);
      } else if (cls == static_cast<int>(TerrainClass::kTown)) {
        roads_apply = true;
        const double bx = x - std::floor(x / kTownBlock_m) * kTownBlock_m;
        const double by = y - std::floor(y / kTownBlock_m) * kTownBlock_m;
        if (bx < kStreet_m || by < kStreet_m) {
          // Street with darker gutters along the blocks.
          v = 125.0f;
          if (bx < kStreet_m && by >= kStreet_m && std::min(bx, kStreet_m - bx) < 1.0) v = 80.0f;
          if (by < kStreet_m && bx >= kStreet_m && std::min(by, kStreet_m - by) < 1.0) v = 80.0f;
        } else {
          const std::int64_t li = floorInt(y / kLotY_m), lj = floorInt(x / kLotX_m);
          const double lx = x - static_cast<double>(lj) * kLotX_m, ly = y - static_cast<double>(li) * kLotY_m;
          const LotBuilding lb = lotBuilding(s_lot, li, lj, o_.building_height_m);
          const bool in_bldg = inside(lb, lx, ly);
          const bool in_shadow = !in_bldg && inside(lb, lx - lb.height_m * sun_x_, ly - lb.height_m * sun_y_);
          if (in_bldg) {
            v = roofTone(lb, lx, ly);
          } else if (in_shadow) {
            v = 32.0f;
          } else {
            v = 100.0f + 10.0f * noise::lattice(s_tex, x / 3.0, y / 3.0);
          }
        }
      } else {
        roads_apply = true;
        // Parcel patchwork: find the parcel of this band holding x.
        if (!(x >= x_lo && x < x_hi)) {
          std::int64_t m = floorInt((x - b.col_offset) / b.col_spacing);
          if (x < colEdge(m))
            --m;
          else if (x >= colEdge(m + 1))
            ++m;
          m_cached = m;
          x_lo = colEdge(m);
          x_hi = colEdge(m + 1);
          track_left = noise::unit(noise::hash(s_bound, k, m)) < 0.2f;
          track_right = noise::unit(noise::hash(s_bound, k, m + 1)) < 0.2f;
          ph = noise::hash(s_parcel, k, m_cached);
          // Another epoch re-draws a share of the parcels (re-planted, bare, re-divided rows).
          if (o_.epoch.seed != 0 &&
              noise::unit(noise::hash(salted(o_.epoch.seed, kSaltParcel), k, m_cached)) < o_.epoch.parcel_change)
            ph = noise::hash(salted(o_.seed ^ o_.epoch.seed, kSaltParcel), k, m_cached);
          const float u1 = noise::unit(ph), u2 = noise::unit(noise::mix(ph)), u3 = noise::unit(noise::mix(ph + 1)),
                      u4 = noise::unit(noise::mix(ph + 2)), u5 = noise::unit(noise::mix(ph + 3));
          p_tone = 70.0f + 120.0f * u1;
          const bool crop = u2 < 0.65f;
          p_stripe_amp = crop ? 12.0f + 20.0f * u3 : 0.0f;
          double angle = 0.0;
          if (u4 < 0.7f)
            angle = (u4 < 0.35f ? 0.0 : 0.5 * c::kPi) + 0.08 * (u5 - 0.5);
          else
            angle = c::kPi * static_cast<double>(u5);
          p_cos = std::cos(angle);
          p_sin = std::sin(angle);
          p_period = 4.0 + 8.0 * static_cast<double>(u3);
          p_spot_p = 0.05f + 0.3f * u5;
          p_tex = crop ? 6.0f : 6.0f + 10.0f * u3;
        }
        const double dx_edge = std::min(x - x_lo, x_hi - x);
        const bool dx_track = (x - x_lo < x_hi - x) ? track_left : track_right;
        const double d_edge = std::min(dx_edge, dy_edge);
        const bool track = dx_edge < dy_edge ? dx_track : dy_track;
        if (track && d_edge < 2.0) {
          v = 185.0f + 6.0f * noise::signedUnit(noise::hash(s_pix, row, col));
        } else if (track && d_edge < 3.2) {
          v = 85.0f;
        } else if (!track && d_edge < 1.0) {
          v = 58.0f;  // furrow or hedge along the field edge
        } else {
          v = p_tone + p_stripe_amp * rows01((x * p_cos + y * p_sin) / p_period) +
              p_tex * noise::lattice(s_tex, x / 3.0, y / 3.0) + 3.0f * noise::signedUnit(noise::hash(s_pix, row, col));
          // Bushes, bales, puddles: at most one round spot per kSpotCell_m cell.
          const std::int64_t si = floorInt(y / kSpotCell_m), sj = floorInt(x / kSpotCell_m);
          const std::uint64_t sh = noise::hash(s_spot, si, sj);
          if (noise::unit(sh) < p_spot_p) {
            const std::uint64_t sh2 = noise::mix(sh);
            const double r = 1.5 + 2.5 * static_cast<double>(noise::unit(sh2));
            const double cx = (static_cast<double>(sj) + 0.2 +
                               0.6 * static_cast<double>(noise::unit(noise::mix(sh2)))) *
                              kSpotCell_m;
            const double cy = (static_cast<double>(si) + 0.2 +
                               0.6 * static_cast<double>(noise::unit(noise::mix(sh2 + 1)))) *
                              kSpotCell_m;
            const double d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
            if (d2 < r * r) v = noise::unit(noise::mix(sh2 + 2)) < 0.7f ? 45.0f : 215.0f;
          }
        }
      }
      if (roads_apply) {
        for (const Segment& s : b.roads) {
          const double ex = s.x1 - s.x0, ey = s.y1 - s.y0;
          const double len2 = ex * ex + ey * ey;
          const double t = std::clamp(((x - s.x0) * ex + (y - s.y0) * ey) / len2, 0.0, 1.0);
          const double px = s.x0 + t * ex - x, py = s.y0 + t * ey - y;
          const double d = std::sqrt(px * px + py * py);
          if (d < kRoadHalf_m) {
            v = 168.0f + 4.0f * noise::signedUnit(noise::hash(s_pix, row, col));
            break;
          }
          if (d < kRoadHalf_m + kShoulder_m) v = 55.0f;
        }
      }
      // Shadows of the forest's edge on the open land beside it.
      if (roads_apply && o_.tree_height_m > 0.0 && (nearAt(x, y) & 1) &&
          (cellClass(x - tree_x, y - tree_y) == static_cast<int>(TerrainClass::kForest) ||
           cellClass(x - 0.5 * tree_x, y - 0.5 * tree_y) == static_cast<int>(TerrainClass::kForest)))
        v *= 0.55f;
      for (std::size_t mi = 0; mi < marker_px_.size(); ++mi) {
        const double r_px = o_.markers[mi].radius_m / g;
        const double d = std::hypot(col - marker_px_[mi].x(), row - marker_px_[mi].y());
        const double cover = std::clamp(r_px + 0.5 - d, 0.0, 1.0);
        if (cover > 0.0) v = static_cast<float>((1.0 - cover) * v + cover * o_.markers[mi].tone);
      }
      if (o_.epoch.gamma != 1.0 || o_.epoch.invert) {
        float w = clampf(v / 255.0f, 0.0f, 1.0f);
        if (o_.epoch.gamma != 1.0) w = std::pow(w, static_cast<float>(o_.epoch.gamma));
        if (o_.epoch.invert) w = 1.0f - w;
        v = 255.0f * w;
      }
      o[cc] = static_cast<std::uint8_t>(clampf(v + 0.5f, 0.0f, 255.0f));
    }
  }
}

std::uint8_t ProceduralImagery::pixel(int row, int col) const {
  if (row < 0 || col < 0 || row >= grid_.rows_px || col >= grid_.cols_px) return 0;
  if (postProcessed()) return region(row, col, 1, 1).px[0];  // the tile's: blur and compression need it whole
  std::uint8_t v = 0;
  generate(row, col, 1, 1, &v, 1);
  return v;
}

void ProceduralImagery::generateTile(int r0, int c0, int rows, int cols, std::uint8_t* out, int stride) const {
  const double blur = o_.epoch.blur_px;
  const int m = blur > 0.0 ? static_cast<int>(std::ceil(3.0 * blur)) + 1 : 0;
  const int R = rows + 2 * m, C = cols + 2 * m;
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(R) * static_cast<std::size_t>(C));
  // One generate() per mosaic block the (grown) tile meets.
  const auto block = [&](int px) {
    return o_.epoch.georef_sigma_m > 0.0 ? floorInt(px * o_.gsd_m / o_.epoch.georef_block_m) : std::int64_t{0};
  };
  for (int ra = 0; ra < R;) {
    int rb = ra + 1;
    while (rb < R && block(r0 - m + rb) == block(r0 - m + ra)) ++rb;
    for (int ca = 0; ca < C;) {
      int cb = ca + 1;
      while (cb < C && block(c0 - m + cb) == block(c0 - m + ca)) ++cb;
      generate(r0 - m + ra, c0 - m + ca, rb - ra, cb - ca, buf.data() + static_cast<std::ptrdiff_t>(ra) * C + ca, C);
      ca = cb;
    }
    ra = rb;
  }
  cv::Mat img(R, C, CV_8U, buf.data());
  if (blur > 0.0) cv::GaussianBlur(img, img, cv::Size(0, 0), blur, blur, cv::BORDER_REFLECT);
  cv::Mat core = img(cv::Rect(m, m, cols, rows));
  cv::Mat result = core;
  if (o_.epoch.jpeg_quality > 0) {
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", core, bytes, {cv::IMWRITE_JPEG_QUALITY, std::clamp(o_.epoch.jpeg_quality, 1, 100)});
    result = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  }
  for (int r = 0; r < rows; ++r)
    std::copy(result.ptr<std::uint8_t>(r), result.ptr<std::uint8_t>(r) + cols, out + r * stride);
}

std::uint8_t ProceduralImagery::nearAt(double x_m, double y_m) const {
  const TerrainMap& t = *terrain_;
  const double north = n_nw_ - y_m * s_north_, east = e_nw_ + x_m * s_east_;
  const auto i = floorInt((north - t.north0_m()) / t.cell_m()), j = floorInt((east - t.east0_m()) / t.cell_m());
  if (i < 0 || j < 0 || i >= t.rows() || j >= t.cols()) return 0;
  return near_[static_cast<std::size_t>(i) * static_cast<std::size_t>(t.cols()) + static_cast<std::size_t>(j)];
}

bool ProceduralImagery::builtUp(double row, double col) const {
  const double x = col * o_.gsd_m, y = row * o_.gsd_m;
  if ((nearAt(x, y) & 2) && cellClass(x, y) == static_cast<int>(TerrainClass::kTown)) return true;
  std::uint64_t h = 0;
  return changeAt(x, y, h) == 1;
}

double ProceduralImagery::buildingHeight(double row, double col) const {
  const Vec2 shift = mosaicShift(static_cast<int>(std::floor(row)), static_cast<int>(std::floor(col)));
  const double x = col * o_.gsd_m + shift.x(), y = row * o_.gsd_m + shift.y();
  const int cls = cellClass(x, y);
  if (cls == static_cast<int>(TerrainClass::kTown)) {
    const double bx = x - std::floor(x / kTownBlock_m) * kTownBlock_m;
    const double by = y - std::floor(y / kTownBlock_m) * kTownBlock_m;
    if (bx < kStreet_m || by < kStreet_m) return 0.0;
    const std::int64_t li = floorInt(y / kLotY_m), lj = floorInt(x / kLotX_m);
    const LotBuilding lb = lotBuilding(salted(o_.seed, kSaltLot), li, lj, o_.building_height_m);
    return inside(lb, x - static_cast<double>(lj) * kLotX_m, y - static_cast<double>(li) * kLotY_m) ? lb.height_m : 0.0;
  }
  if (cls == static_cast<int>(TerrainClass::kField) || cls == static_cast<int>(TerrainClass::kForest)) {
    std::uint64_t h = 0;
    if (changeAt(x, y, h) == 1) {
      const double cell = o_.epoch.change_cell_m;
      const LotBuilding pb = patchBuilding(h, cell, o_.building_height_m);
      if (inside(pb, x - std::floor(x / cell) * cell, y - std::floor(y / cell) * cell)) return pb.height_m;
    }
  }
  return 0.0;
}

std::uint64_t ProceduralImagery::tilesGenerated() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return generated_;
}

ProceduralImagery::TilePtr ProceduralImagery::tile(int tr, int tc) const {
  const std::int64_t key = static_cast<std::int64_t>(tr) * 1000003LL + tc;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    auto it = cache_.find(key);
    if (it != cache_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second.second);
      return it->second.first;
    }
  }
  // Generated outside the lock: two threads may make the same tile, with the same pixels.
  const int T = grid_.tile_px;
  const int r0 = tr * T, c0 = tc * T;
  const int rows = std::min(T, grid_.rows_px - r0), cols = std::min(T, grid_.cols_px - c0);
  auto px = std::make_shared<std::vector<std::uint8_t>>(static_cast<std::size_t>(T) * static_cast<std::size_t>(T), 0);
  generateTile(r0, c0, rows, cols, px->data(), T);
  const std::lock_guard<std::mutex> lock(mutex_);
  auto it = cache_.find(key);
  if (it != cache_.end()) return it->second.first;
  ++generated_;
  lru_.push_front(key);
  cache_.emplace(key, std::make_pair(TilePtr(px), lru_.begin()));
  while (static_cast<int>(cache_.size()) > std::max(1, o_.cache_tiles)) {
    cache_.erase(lru_.back());
    lru_.pop_back();
  }
  return px;
}

vision::GrayImage ProceduralImagery::region(int r0, int c0, int rows, int cols) const {
  vision::GrayImage img(std::max(0, rows), std::max(0, cols), 0);
  if (rows <= 0 || cols <= 0) return img;
  const int T = grid_.tile_px;
  const int ra = std::max(r0, 0), rb = std::min(r0 + rows, grid_.rows_px);
  const int ca = std::max(c0, 0), cb = std::min(c0 + cols, grid_.cols_px);
  if (ra >= rb || ca >= cb) return img;
  for (int tr = ra / T; tr <= (rb - 1) / T; ++tr)
    for (int tc = ca / T; tc <= (cb - 1) / T; ++tc) {
      const TilePtr t = tile(tr, tc);
      const int y0 = std::max(ra, tr * T), y1 = std::min(rb, tr * T + T);
      const int x0 = std::max(ca, tc * T), x1 = std::min(cb, tc * T + T);
      for (int y = y0; y < y1; ++y) {
        const std::uint8_t* src = t->data() + static_cast<std::ptrdiff_t>(y - tr * T) * T + (x0 - tc * T);
        std::copy(src, src + (x1 - x0), &img.at(y - r0, x0 - c0));
      }
    }
  return img;
}

}  // namespace magvis::sim
