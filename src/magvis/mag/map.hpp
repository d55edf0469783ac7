#pragma once
// Scalar magnetic anomaly map on a uniform latitude/longitude grid at one
// altitude (HAE), values in nT, with an optional validity mask. Seed chapter
// §2.1.2 (anomaly maps). Queries never throw: off-map or masked points come
// back with valid = false.
//
// Layout: values are row-major with rows along latitude (ny rows, ascending
// from lat0) and columns along longitude (nx, ascending from lon0), so
// value(i, j) is at (lat0 + i dlat, lon0 + j dlon).
//
// Interpolation:
//  - kBilinear: the bilinear interpolant of the four surrounding cells
//    (MagNav.jl `map_itp(...; order=:linear)`), gradient its exact derivative.
//  - kBicubic: tensor-product natural cubic spline (second derivative zero at
//    the edges), evaluated through its cubic B-spline coefficients
//    (de Boor 2001 ch. IX; Unser 1999). This is the interpolant of
//    Interpolations.jl `BSpline(Cubic(Line(OnGrid())))`, MagNav.jl's default.
//    Defined over the whole map (the natural end condition supplies the ghost
//    coefficients at the edges). With a mask, every run of valid cells along
//    a row or column is its own natural spline, so masked cells never enter
//    the values of valid queries.
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"

namespace magvis::mag {

enum class Interpolation { kBilinear, kBicubic };

/// The largest grid a map may declare: 1e8 cells (ny·nx), 0.8 GB of values
/// at 8 bytes a cell before σ, mask and spline coefficients (EMAG2 at 2 arc
/// minutes has 5.8e7). Every reader checks a file's declared size against it
/// before it allocates anything of that size.
constexpr std::uint64_t kMaxMapCells = 100'000'000;
/// An error naming `where`, the declared ny × nx, the cells and the memory
/// when the grid exceeds kMaxMapCells (computed without overflow).
Result<void> checkMapSize(std::uint64_t ny, std::uint64_t nx, const std::string& where);

struct MapGrid {
  double lat0_rad = 0.0;           ///< latitude of row 0 [rad]
  double lon0_rad = 0.0;           ///< longitude of column 0 [rad]
  double dlat_rad = 0.0;           ///< row spacing [rad], > 0
  double dlon_rad = 0.0;           ///< column spacing [rad], > 0
  int ny = 0;                      ///< rows (latitude)
  int nx = 0;                      ///< columns (longitude)
  double alt_m = 0.0;              ///< altitude of the map surface, height above ellipsoid [m]
  std::vector<double> values_nT;   ///< ny·nx, row-major
  std::vector<std::uint8_t> mask;  ///< empty, or ny·nx with 1 = valid cell
  /// Empty, or ny·nx per-cell 1σ of the map values [nT] (a survey's error
  /// estimate, the STD band of a MAMMAL GeoTIFF); finite and ≥ 0 in valid cells.
  std::vector<double> sigma_nT;
  std::string info;  ///< free-text metadata
};

/// The checks of Map::create on everything but the values: sizes (at least
/// 2×2, within kMaxMapCells), positive finite spacing, latitudes within
/// [-90, 90] deg, longitudes within [-180, 360] deg spanning at most 360 deg, a
/// finite altitude. Errors name `source`, the field ('yy', 'xx') and the range.
Result<void> checkMapHeader(const MapGrid& grid, const std::string& source);

struct MapSample {
  double value_nT = 0.0;
  double d_dlat_nT_per_rad = 0.0;  ///< ∂value/∂latitude [nT/rad]
  double d_dlon_nT_per_rad = 0.0;  ///< ∂value/∂longitude [nT/rad]
  double dN_nT_per_m = 0.0;        ///< ∂value/∂north [nT/m]
  double dE_nT_per_m = 0.0;        ///< ∂value/∂east [nT/m]
  /// The map's 1σ here [nT]: bilinear in the four surrounding cells' σ; NaN
  /// when the map carries no uncertainty.
  double sigma_nT = std::numeric_limits<double>::quiet_NaN();
  bool valid = false;
};

struct MapSummary {
  double lat_min_deg = 0.0, lat_max_deg = 0.0, lon_min_deg = 0.0, lon_max_deg = 0.0;
  double dlat_deg = 0.0, dlon_deg = 0.0, dy_m = 0.0, dx_m = 0.0;
  int ny = 0, nx = 0;
  double alt_m = 0.0;
  double min_nT = 0.0, max_nT = 0.0, mean_nT = 0.0, rms_nT = 0.0;      ///< over valid cells
  double masked_fraction = 0.0;                                        ///< cells masked or NaN / all cells
  bool has_sigma = false;                                              ///< the map carries a per-cell 1σ
  double sigma_min_nT = 0.0, sigma_max_nT = 0.0, sigma_mean_nT = 0.0;  ///< over valid cells
};

class Map {
 public:
  /// Checks the grid (positive spacing, sizes within kMaxMapCells, mask
  /// size, no NaN in valid cells, latitudes within [-90, 90] deg, longitudes
  /// within [-180, 360] deg spanning at most 360 deg). `source` names the origin (a file) in error messages. The spline
  /// coefficients are computed by the first bicubic query (once, thread-safe;
  /// copies of a map share them), so maps that are only read, summarized or
  /// continued never pay for them.
  static Result<Map> create(MapGrid grid, const std::string& source = "map");

  /// Value and gradient at (lat, lon). valid = false off the map, within the
  /// interpolation stencil of a masked cell (2×2 nodes bilinear, 4×4 bicubic).
  /// The query longitude is taken modulo 360 deg into the map's own
  /// convention, so a map in 0..360 deg answers a query at -93 deg (267 deg).
  MapSample at(double lat_rad, double lon_rad, Interpolation method = Interpolation::kBilinear) const;

  const MapGrid& grid() const { return g_; }
  double value(int i, int j) const { return g_.values_nT[static_cast<std::size_t>(i * g_.nx + j)]; }
  bool cellValid(int i, int j) const;
  bool hasSigma() const { return !g_.sigma_nT.empty(); }
  double latMax() const { return g_.lat0_rad + (g_.ny - 1) * g_.dlat_rad; }
  double lonMax() const { return g_.lon0_rad + (g_.nx - 1) * g_.dlon_rad; }
  /// Extent, spacing and value statistics (what `magvis map info` prints).
  MapSummary summary() const;
  /// Grid spacing in metres at the map's centre latitude and altitude: east (dx), north (dy).
  double dxMetres() const;
  double dyMetres() const;

 private:
  struct Spline;  // (ny+2)·(nx+2) B-spline coefficients with one ghost ring, made on first use
  explicit Map(MapGrid g);
  const std::vector<double>& splineCoefficients() const;
  static std::vector<double> computeSplineCoefficients(const MapGrid& g);
  MapGrid g_;
  std::shared_ptr<Spline> spline_;  // shared by copies (the grid is immutable)
  // 1/(metres per radian) of latitude and longitude at each row's latitude,
  // interpolated linearly inside a cell: relative error ≈ dlat²(1 + 2 tan²L)/8,
  // below 1e-7 for 1 km cells up to 70° latitude (saves two trig calls a query).
  std::vector<double> inv_m_per_rad_lat_, inv_m_per_rad_lon_;
};

}  // namespace magvis::mag
