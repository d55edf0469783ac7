#include "magvis/vision/georef.hpp"

#include <GeographicLib/UTMUPS.hpp>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>

#include "magvis/core/constants.hpp"
#include "magvis/io/gdal_raster.hpp"

namespace magvis::vision {

namespace c = magvis::constants;

// GDAL's coordinate transformations may not be used by two threads at once;
// a GeoReference is used from several (the fix worker, lazily built tiles).
struct GeoReference::CrsLink {
  explicit CrsLink(io::CrsTransform t) : transform(std::move(t)) {}
  mutable std::mutex m;
  io::CrsTransform transform;
};

GeoReference GeoReference::local(const geo::Lla& origin, double gsd_m) {
  GeoReference g;
  g.kind_ = GeoKind::kLocal;
  g.origin = origin;
  g.gsd_m = gsd_m;
  g.m_per_rad_lat_ = geo::metresPerRadianLat(origin.lat_rad, 0.0);
  g.m_per_rad_lon_ = geo::metresPerRadianLon(origin.lat_rad, 0.0);
  return g;
}

namespace {
Result<void> invert(const std::array<double, 6>& wf, double inv[4]) {
  // x_world = A x + B y + C; y_world = D x + E y + F; file order A, D, B, E, C, F.
  const double A = wf[0], D = wf[1], B = wf[2], E = wf[3];
  const double det = A * E - B * D;
  if (!std::isfinite(det) || std::abs(det) < 1e-300)
    return Error{"world file: the pixel size terms A, B, D, E are singular"};
  inv[0] = E / det;
  inv[1] = -B / det;
  inv[2] = -D / det;
  inv[3] = A / det;
  return {};
}
}  // namespace

Result<GeoReference> GeoReference::worldLonLat(const std::array<double, 6>& wf) {
  GeoReference g;
  g.kind_ = GeoKind::kWorldLonLat;
  g.wf = wf;
  if (auto r = invert(wf, g.inv_); !r) return r.error();
  return g;
}

Result<GeoReference> GeoReference::worldUtm(const std::array<double, 6>& wf, int zone, bool north) {
  if (zone < 1 || zone > 60) return Error{"UTM zone " + std::to_string(zone) + " is not in 1..60"};
  GeoReference g;
  g.kind_ = GeoKind::kWorldUtm;
  g.wf = wf;
  g.utm_zone = zone;
  g.utm_north = north;
  if (auto r = invert(wf, g.inv_); !r) return r.error();
  return g;
}

Result<GeoReference> GeoReference::worldCrs(const std::array<double, 6>& wf, const std::string& crs) {
  GeoReference g;
  g.kind_ = GeoKind::kCrs;
  g.wf = wf;
  g.crs = crs;
  if (auto r = invert(wf, g.inv_); !r) return r.error();
  auto t = io::CrsTransform::create(crs, "georeference");
  if (!t) return t.error();
  g.crs_link_ = std::make_shared<const CrsLink>(std::move(*t));
  return g;
}

void GeoReference::toLatLon(double x, double y, double& lat_rad, double& lon_rad) const {
  switch (kind_) {
    case GeoKind::kLocal:
      lat_rad = origin.lat_rad - y * gsd_m / m_per_rad_lat_;
      lon_rad = origin.lon_rad + x * gsd_m / m_per_rad_lon_;
      return;
    case GeoKind::kWorldLonLat: {
      const double lon = wf[0] * x + wf[2] * y + wf[4];
      const double lat = wf[1] * x + wf[3] * y + wf[5];
      lat_rad = lat * c::kDegToRad;
      lon_rad = lon * c::kDegToRad;
      return;
    }
    case GeoKind::kWorldUtm: {
      const double e = wf[0] * x + wf[2] * y + wf[4];
      const double n = wf[1] * x + wf[3] * y + wf[5];
      double lat = 0.0, lon = 0.0;
      try {
        GeographicLib::UTMUPS::Reverse(utm_zone, utm_north, e, n, lat, lon);
      } catch (const GeographicLib::GeographicErr&) {  // outside the zone's range
        lat = lon = std::numeric_limits<double>::quiet_NaN();
      }
      lat_rad = lat * c::kDegToRad;
      lon_rad = lon * c::kDegToRad;
      return;
    }
    case GeoKind::kCrs: {
      double X = wf[0] * x + wf[2] * y + wf[4];
      double Y = wf[1] * x + wf[3] * y + wf[5];
      bool ok = false;
      {
        std::lock_guard<std::mutex> lock(crs_link_->m);
        ok = crs_link_->transform.toLonLat(X, Y);
      }
      if (!ok) X = Y = std::numeric_limits<double>::quiet_NaN();
      lat_rad = Y * c::kDegToRad;
      lon_rad = X * c::kDegToRad;
      return;
    }
  }
}

Vec2 GeoReference::toPixel(double lat_rad, double lon_rad) const {
  double X = 0.0, Y = 0.0;
  switch (kind_) {
    case GeoKind::kLocal:
      return Vec2((lon_rad - origin.lon_rad) * m_per_rad_lon_ / gsd_m,
                  -(lat_rad - origin.lat_rad) * m_per_rad_lat_ / gsd_m);
    case GeoKind::kWorldLonLat:
      X = lon_rad * c::kRadToDeg;
      Y = lat_rad * c::kRadToDeg;
      break;
    case GeoKind::kWorldUtm: {
      int zone = utm_zone;
      bool northp = utm_north;
      double gamma = 0.0, k = 0.0;
      try {
        GeographicLib::UTMUPS::Forward(lat_rad * c::kRadToDeg, lon_rad * c::kRadToDeg, zone, northp, X, Y, gamma, k,
                                       utm_zone);
      } catch (const GeographicLib::GeographicErr&) {  // outside the zone's range, or not a latitude
        return Vec2(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
      }
      if (northp != utm_north) Y += northp ? -10000000.0 : 10000000.0;  // keep the file's false northing
      break;
    }
    case GeoKind::kCrs: {
      X = lon_rad * c::kRadToDeg;
      Y = lat_rad * c::kRadToDeg;
      bool ok = false;
      {
        std::lock_guard<std::mutex> lock(crs_link_->m);
        ok = crs_link_->transform.fromLonLat(X, Y);
      }
      if (!ok) return Vec2(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
      break;
    }
  }
  const double dx = X - wf[4], dy = Y - wf[5];
  return Vec2(inv_[0] * dx + inv_[1] * dy, inv_[2] * dx + inv_[3] * dy);
}

double GeoReference::gsdAt(double x, double y) const {
  if (kind_ == GeoKind::kLocal) return gsd_m;
  double la0, lo0, la1, lo1, la2, lo2;
  toLatLon(x, y, la0, lo0);
  toLatLon(x + 1.0, y, la1, lo1);
  toLatLon(x, y + 1.0, la2, lo2);
  const double mlat = geo::metresPerRadianLat(la0, 0.0), mlon = geo::metresPerRadianLon(la0, 0.0);
  const double dx = std::hypot((la1 - la0) * mlat, (lo1 - lo0) * mlon);
  const double dy = std::hypot((la2 - la0) * mlat, (lo2 - lo0) * mlon);
  return 0.5 * (dx + dy);
}

double GeoReference::heightAt(double x, double y) const {
  if (dem_h_m.empty() || dem_rows < 2 || dem_cols < 2) return terrain_h_m;
  const double gx = std::clamp(x / dem_step, 0.0, static_cast<double>(dem_cols - 1));
  const double gy = std::clamp(y / dem_step, 0.0, static_cast<double>(dem_rows - 1));
  const int i = std::min(static_cast<int>(gy), dem_rows - 2), j = std::min(static_cast<int>(gx), dem_cols - 2);
  const double ty = gy - i, tx = gx - j;
  auto h = [&](int r, int cc) {
    return static_cast<double>(
        dem_h_m[static_cast<std::size_t>(r) * static_cast<std::size_t>(dem_cols) + static_cast<std::size_t>(cc)]);
  };
  return (h(i, j) * (1 - tx) + h(i, j + 1) * tx) * (1 - ty) + (h(i + 1, j) * (1 - tx) + h(i + 1, j + 1) * tx) * ty;
}

Result<void> checkImageCorners(const GeoReference& g, int rows, int cols) {
  if (g.kind() == GeoKind::kLocal) return {};
  for (const auto& [x, y] :
       {std::pair<double, double>{0.0, 0.0}, {cols - 1.0, 0.0}, {0.0, rows - 1.0}, {cols - 1.0, rows - 1.0}}) {
    double lat = 0.0, lon = 0.0;
    g.toLatLon(x, y, lat, lon);
    if (std::isfinite(lat) && std::isfinite(lon)) continue;
    const double X = g.wf[0] * x + g.wf[2] * y + g.wf[4], Y = g.wf[1] * x + g.wf[3] * y + g.wf[5];
    std::ostringstream m;
    m.precision(10);
    m << "the world file puts pixel (" << x << ", " << y << ") at (" << X << ", " << Y << ")";
    if (g.kind() == GeoKind::kWorldUtm)
      m << " m, outside the range of UTM zone " << g.utm_zone << (g.utm_north ? " north" : " south");
    else
      m << ", which has no latitude and longitude";
    return Error{m.str()};
  }
  return {};
}

Result<std::array<double, 6>> readWorldFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open the world file"};
  std::array<double, 6> wf{};
  std::string line;
  int n = 0;
  int line_no = 0;
  while (n < 6 && std::getline(in, line)) {
    ++line_no;
    std::istringstream ss(line);
    std::string tok;
    if (!(ss >> tok)) continue;  // blank line
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(v))
      return Error{path + ": line " + std::to_string(line_no) + ": '" + tok + "' is not a number"};
    wf[static_cast<std::size_t>(n++)] = v;
  }
  if (n < 6) return Error{path + ": a world file has 6 numbers (A, D, B, E, C, F), found " + std::to_string(n)};
  return wf;
}

}  // namespace magvis::vision
