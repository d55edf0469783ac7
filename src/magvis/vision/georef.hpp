#pragma once
// Georeference of a reference image: pixel (column x, row y; the centre of the
// top-left pixel is (0, 0)) <-> geodetic latitude and longitude. Three kinds:
//  - kLocal: north-up grid of ground sample distance gsd_m whose pixel (0, 0)
//    centre is at origin; north = −y·gsd, east = x·gsd, converted with the
//    metres per radian of latitude and longitude at the origin (equirectangular
//    about the origin, as sim::RouteFrame). magvis's own HDF5 reference format
//    and the simulated imagery use it.
//  - kWorldLonLat: an ESRI world file (.pgw/.jgw/.tfw: A, D, B, E, C, F, one per
//    line) in degrees of longitude and latitude: lon = A x + B y + C,
//    lat = D x + E y + F.
//  - kWorldUtm: the same world file in metres of a UTM zone (easting,
//    northing), converted with GeographicLib's UTMUPS.
//  - kCrs: the same world file in the coordinates of any other CRS GDAL
//    knows (Web Mercator, a national grid, a geographic CRS on another
//    datum), converted to and from WGS-84 latitude and longitude by GDAL/PROJ
//    (io::CrsTransform). The CRS is kept as WKT (`crs`). GeoTIFF orthophotos
//    get it for the CRSs the two kinds above do not cover (vision/gdal_imagery.hpp).
// Heights come from the terrain model (flat at terrain_h_m above the
// ellipsoid by default, or a DEM grid in the same pixel grid).
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "magvis/core/eigen.hpp"
#include "magvis/core/result.hpp"
#include "magvis/geo/wgs84.hpp"

namespace magvis::vision {

enum class GeoKind { kLocal, kWorldLonLat, kWorldUtm, kCrs };

class GeoReference {
 public:
  GeoReference() = default;
  /// North-up local grid: pixel (0, 0) centre at `origin` (its h_m is ignored).
  static GeoReference local(const geo::Lla& origin, double gsd_m);
  /// A world file's six numbers (A, D, B, E, C, F in file order) in degrees.
  static Result<GeoReference> worldLonLat(const std::array<double, 6>& wf);
  /// A world file's six numbers in metres of UTM `zone` (1..60), north or south.
  static Result<GeoReference> worldUtm(const std::array<double, 6>& wf, int zone, bool north);
  /// A world file's six numbers in the coordinates (x = easting or longitude,
  /// y = northing or latitude) of `crs`: WKT, "EPSG:3857", or any definition
  /// GDAL takes. Errors: GDAL does not know the CRS, or PROJ has no
  /// transformation between it and WGS 84.
  static Result<GeoReference> worldCrs(const std::array<double, 6>& wf, const std::string& crs);

  GeoKind kind() const { return kind_; }
  /// Pixel (x, y) -> latitude, longitude [rad]. kCrs: NaN where PROJ cannot
  /// transform the point (outside the CRS's domain); kWorldUtm: NaN outside
  /// the zone's range (GeographicLib's UTM limits).
  void toLatLon(double x, double y, double& lat_rad, double& lon_rad) const;
  /// Latitude, longitude [rad] -> pixel (x, y); kCrs, kWorldUtm: NaN as above.
  Vec2 toPixel(double lat_rad, double lon_rad) const;
  /// Mean ground sample distance [m/pixel] near pixel (x, y).
  double gsdAt(double x, double y) const;

  // Flat terrain model (the default) or a DEM on the same pixel grid, sampled
  // every dem_step pixels (bilinear); heights above the ellipsoid [m].
  double terrain_h_m = 0.0;
  int dem_rows = 0, dem_cols = 0, dem_step = 1;
  std::vector<float> dem_h_m;  ///< empty: flat at terrain_h_m
  double heightAt(double x, double y) const;

  // kLocal
  geo::Lla origin;
  double gsd_m = 1.0;
  // world files
  std::array<double, 6> wf{};  ///< A, D, B, E, C, F
  int utm_zone = 0;
  bool utm_north = true;
  std::string crs;  ///< kCrs: the CRS as GDAL exports it (WKT2), or as given to worldCrs

 private:
  struct CrsLink;  // the GDAL/PROJ transformation behind a mutex, shared by copies
  std::shared_ptr<const CrsLink> crs_link_;
  GeoKind kind_ = GeoKind::kLocal;
  double m_per_rad_lat_ = 0.0, m_per_rad_lon_ = 0.0;
  double inv_[4] = {0, 0, 0, 0};  ///< inverse of the 2×2 part of a world file
};

/// An error when a corner pixel of a rows × cols image has no latitude and
/// longitude under `g` (a UTM world file whose coordinates are outside the
/// zone's range); it names the pixel and its world coordinates.
Result<void> checkImageCorners(const GeoReference& g, int rows, int cols);

/// Reads an ESRI world file (six numbers). Errors name the file and line.
Result<std::array<double, 6>> readWorldFile(const std::string& path);

}  // namespace magvis::vision
