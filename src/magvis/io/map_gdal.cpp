// Anomaly maps through GDAL (io/gdal_raster.hpp): GeoTIFF, Geosoft GXF,
// GMT/netCDF, ER Mapper ERS, Surfer GRD and every other raster GDAL reads; the
// MAMMAL GeoTIFF convention written and read.
//
// Reading:
//  - The values are band F when a band has that description (MAMMAL), else the
//    only band; a multi-band raster without F is refused. STD becomes the
//    per-cell 1σ, ALT the map altitude (a constant: a drape surface is
//    refused); dX/dY are not read (the interpolant gives the gradient).
//  - Grid nodes are the pixel centres. No-data cells (the band's no-data value,
//    or NaN) become the mask and hold NaN, never 0.
//  - A geographic CRS on the WGS-84 or GRS80 ellipsoid is taken as it is (the
//    ~1 m WGS-84/NAD83 frame difference is far below a map cell). Any other CRS
//    (UTM, Web Mercator, another datum) is resampled by magvis onto a
//    geographic WGS-84 grid of about the source spacing: each node is the
//    natural bicubic spline of the source grid (mag::Map's interpolant, seed
//    §2.1.2) at the node's position in the source CRS, masked where the 4×4
//    source stencil touches a no-data cell or the node falls outside the source;
//    σ is bilinear. The map's info says so.
#include <algorithm>
#include <cmath>
#include <limits>

#include "magvis/core/constants.hpp"
#include "magvis/core/format.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/io/gdal_raster.hpp"
#include "magvis/io/map_file.hpp"

namespace magvis::io {

namespace {

namespace c = magvis::constants;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A band in north-up order flipped to rows of ascending y (row 0 at the south).
void flipRows(std::vector<double>& v, int w, int h) {
  const auto W = static_cast<std::size_t>(w);
  for (int r = 0; r < h / 2; ++r)
    std::swap_ranges(v.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(r) * W),
                     v.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(r + 1) * W),
                     v.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(h - 1 - r) * W));
}

bool wgs84Like(const RasterInfo& i) {
  return std::abs(i.semi_major_m - 6378137.0) < 1e-3 && std::abs(i.inv_flattening - 298.257223563) < 1e-3;
}

struct SourceGrid {
  int nx = 0, ny = 0;
  double x0 = 0, y0 = 0, dx = 0, dy = 0;  // node (0, 0) and spacing, rows ascending in y
  std::vector<double> values, sigma;      // ny·nx, NaN where no data
  double alt_m = 0.0;
};

}  // namespace

Result<mag::Map> readMapGdal(const std::string& path, const MapReadOptions& o) {
  auto ras = GdalRaster::open(path);
  if (!ras) return ras.error();
  RasterInfo info = ras->info();
  if (!info.has_geotransform) return Error{path + ": the raster has no georeference (no geotransform)"};
  if (!info.northUp())
    return Error{path + ": the raster is rotated (geotransform terms " +
                 format("%g, %g", info.geotransform[2], info.geotransform[4]) +
                 "); only north-up or south-up grids are read"};
  // ER Mapper's own names for WGS-84 longitude/latitude, which GDAL 3.6
  // leaves without a CRS when its ERS dictionary (ecw_cs.wkt) is not installed.
  if (info.crs_wkt.empty() && o.crs.empty() && info.driver == "ERS" && ras->metadataItem("DATUM", "ERS") == "WGS84" &&
      ras->metadataItem("PROJ", "ERS") == "GEODETIC") {
    if (auto r = setRasterCrs(info, "EPSG:4326"); !r) return r.error();
  }
  if (info.crs_wkt.empty()) {
    if (o.crs.empty())
      return Error{path + ": the file names no coordinate reference system; give it (e.g. --crs EPSG:4326 for "
                          "longitude/latitude on WGS-84, EPSG:32615 for UTM zone 15N)"};
    if (auto r = setRasterCrs(info, o.crs); !r) return r.error();
  } else if (!o.crs.empty()) {
    return Error{path + ": the file has its own CRS (" + info.crs_name + "); --crs is for files without one"};
  }
  int fb = ras->bandNamed("F");
  if (fb == 0) {
    if (info.bands.size() != 1)
      return Error{
          path + ": " + std::to_string(info.bands.size()) +
          " bands and none described 'F'; a map is a single-band grid or a MAMMAL GeoTIFF (bands F, STD, ...)"};
    fb = 1;
  }
  const int w = info.width, h = info.height;
  if (w < 2 || h < 2)
    return Error{path + ": the grid is " + std::to_string(w) + "x" + std::to_string(h) + ", needs 2x2"};
  const auto& gt = info.geotransform;
  const bool north_up = gt[5] < 0.0;
  if (!(gt[1] > 0.0) || gt[5] == 0.0)
    return Error{path + ": the pixel size is " + format("%g x %g", gt[1], gt[5]) + "; columns must run east"};

  // Reads a band into rows of ascending y with its no-data cells as NaN.
  const auto band = [&](int b, const char* what) -> Result<std::vector<double>> {
    auto v = ras->readDoubles(b, 0, 0, w, h);
    if (!v) return v.error();
    const auto nd = info.bands[static_cast<std::size_t>(b - 1)].nodata;
    if (nd) {
      for (double& x : *v)
        if (x == *nd || (std::isnan(*nd) && std::isnan(x))) x = kNaN;
    }
    (void)what;
    if (north_up) flipRows(*v, w, h);
    return v;
  };
  SourceGrid src;
  src.nx = w;
  src.ny = h;
  src.dx = gt[1];
  src.dy = std::abs(gt[5]);
  src.x0 = gt[0] + 0.5 * gt[1];
  src.y0 = north_up ? gt[3] + (h - 0.5) * gt[5] : gt[3] + 0.5 * gt[5];
  auto values = band(fb, "F");
  if (!values) return values.error();
  src.values = std::move(*values);
  if (int sb = ras->bandNamed("STD")) {
    auto s = band(sb, "STD");
    if (!s) return s.error();
    src.sigma = std::move(*s);
  }
  if (int ab = ras->bandNamed("ALT")) {
    auto a = band(ab, "ALT");
    if (!a) return a.error();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (double x : *a)
      if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
    if (!(hi >= lo)) return Error{path + ": band ALT has no finite value"};
    if (hi - lo > 1e-6)
      return Error{path + ": band ALT varies from " + format("%.3f to %.3f m", lo, hi) +
                   " (a drape surface); magvis maps have one altitude"};
    if (o.alt_m && std::abs(*o.alt_m - lo) > 1e-9)
      return Error{path + ": band ALT gives " + format("%.3f m", lo) + "; --alt is for maps without an ALT band"};
    src.alt_m = lo;
  } else if (o.alt_m) {
    src.alt_m = *o.alt_m;
  } else {
    return Error{path + ": no ALT band; give the altitude of the map surface (height above the ellipsoid, --alt)"};
  }

  std::string provenance = info.driver + " " + path + ", CRS " + info.crs_name +
                           (info.crs_authority.empty() ? "" : " (" + info.crs_authority + ")");
  MapAxes axes;
  axes.alt_m = src.alt_m;
  if (info.geographic && wgs84Like(info)) {
    for (int j = 0; j < w; ++j) axes.xx_deg.push_back(src.x0 + j * src.dx);
    for (int i = 0; i < h; ++i) axes.yy_deg.push_back(src.y0 + i * src.dy);
    axes.mask.resize(src.values.size());
    for (std::size_t k = 0; k < src.values.size(); ++k) axes.mask[k] = std::isfinite(src.values[k]) ? 1.0 : 0.0;
    axes.values_nT = std::move(src.values);
    if (!src.sigma.empty()) {
      for (std::size_t k = 0; k < src.sigma.size(); ++k)
        if (axes.mask[k] == 0.0) src.sigma[k] = kNaN;
      axes.sigma_nT = std::move(src.sigma);
    }
    axes.info = "read from " + provenance;
    return mapFromAxes(std::move(axes), path);
  }

  // Resampled: the source grid as a mag::Map on scaled axes (metres × 1e-7 as
  // "radians"), so that its interpolant and mask rule are the map's own.
  const std::string crs = info.crs_wkt.empty() ? o.crs : info.crs_wkt;
  auto tr = CrsTransform::create(crs, path);
  if (!tr) return tr.error();
  constexpr double kScale = 1e-7;
  mag::MapGrid sg;
  sg.lat0_rad = src.y0 * kScale;
  sg.lon0_rad = src.x0 * kScale;
  sg.dlat_rad = src.dy * kScale;
  sg.dlon_rad = src.dx * kScale;
  sg.ny = h;
  sg.nx = w;
  sg.alt_m = 0.0;
  sg.mask.resize(src.values.size());
  for (std::size_t k = 0; k < src.values.size(); ++k) sg.mask[k] = std::isfinite(src.values[k]) ? 1 : 0;
  sg.values_nT = std::move(src.values);
  if (!src.sigma.empty()) {
    for (std::size_t k = 0; k < src.sigma.size(); ++k)
      if (!sg.mask[k]) src.sigma[k] = kNaN;
    sg.sigma_nT = std::move(src.sigma);
  }
  auto sm = mag::Map::create(std::move(sg), path);
  if (!sm) return sm.error();

  // The source's footprint in lon/lat: its boundary nodes transformed.
  std::vector<double> bx, by;
  for (int j = 0; j < w; ++j) {
    bx.push_back(src.x0 + j * src.dx), by.push_back(src.y0);
    bx.push_back(src.x0 + j * src.dx), by.push_back(src.y0 + (h - 1) * src.dy);
  }
  for (int i = 0; i < h; ++i) {
    bx.push_back(src.x0), by.push_back(src.y0 + i * src.dy);
    bx.push_back(src.x0 + (w - 1) * src.dx), by.push_back(src.y0 + i * src.dy);
  }
  std::vector<int> ok;
  tr->toLonLat(bx, by, ok);
  double lon_lo = 1e300, lon_hi = -1e300, lat_lo = 1e300, lat_hi = -1e300;
  for (std::size_t k = 0; k < bx.size(); ++k) {
    if (!ok[k]) continue;
    lon_lo = std::min(lon_lo, bx[k]), lon_hi = std::max(lon_hi, bx[k]);
    lat_lo = std::min(lat_lo, by[k]), lat_hi = std::max(lat_hi, by[k]);
  }
  if (!(lon_hi > lon_lo && lat_hi > lat_lo))
    return Error{path + ": the grid's corners cannot be transformed from " + info.crs_name + " to WGS-84"};
  // About the source spacing at the centre (the smaller of the two, in metres).
  const double lat_c = 0.5 * (lat_lo + lat_hi) * c::kDegToRad;
  const double step_m = std::min(src.dx, src.dy);
  const double dlat_deg = step_m / geo::metresPerRadianLat(lat_c, src.alt_m) * c::kRadToDeg;
  const double dlon_deg = step_m / geo::metresPerRadianLon(lat_c, src.alt_m) * c::kRadToDeg;
  // Counted in double first: a tiny pixel size gives counts beyond int.
  const double nx_d = std::floor((lon_hi - lon_lo) / dlon_deg) + 1.0;
  const double ny_d = std::floor((lat_hi - lat_lo) / dlat_deg) + 1.0;
  if (!(nx_d * ny_d <= static_cast<double>(std::size_t{1} << 31)))
    return Error{path + ": the resampled grid would have " + format("%.6g x %.6g", nx_d, ny_d) +
                 " cells (at most 2^31; pixel size " + format("%g x %g", src.dx, src.dy) + ")"};
  const int nx = static_cast<int>(nx_d), ny = static_cast<int>(ny_d);
  const auto N = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  for (int j = 0; j < nx; ++j) axes.xx_deg.push_back(lon_lo + j * dlon_deg);
  for (int i = 0; i < ny; ++i) axes.yy_deg.push_back(lat_lo + i * dlat_deg);
  axes.values_nT.assign(N, kNaN);
  axes.mask.assign(N, 0.0);
  if (sm->hasSigma()) axes.sigma_nT.assign(N, kNaN);
  std::vector<double> qx(static_cast<std::size_t>(nx)), qy(static_cast<std::size_t>(nx));
  for (int i = 0; i < ny; ++i) {  // a row at a time: constant memory beyond the grids
    for (int j = 0; j < nx; ++j) {
      qx[static_cast<std::size_t>(j)] = axes.xx_deg[static_cast<std::size_t>(j)];
      qy[static_cast<std::size_t>(j)] = axes.yy_deg[static_cast<std::size_t>(i)];
    }
    tr->fromLonLat(qx, qy, ok);
    for (int j = 0; j < nx; ++j) {
      const auto q = static_cast<std::size_t>(j);
      if (!ok[q]) continue;
      const auto s = sm->at(qy[q] * kScale, qx[q] * kScale, mag::Interpolation::kBicubic);
      if (!s.valid) continue;
      const std::size_t k = static_cast<std::size_t>(i) * static_cast<std::size_t>(nx) + q;
      axes.values_nT[k] = s.value_nT;
      axes.mask[k] = 1.0;
      if (!axes.sigma_nT.empty()) axes.sigma_nT[k] = s.sigma_nT;
    }
  }
  axes.info = "resampled by magvis from " + provenance + " (" + std::to_string(w) + "x" + std::to_string(h) +
              format(" cells of %g x %g", src.dx, src.dy) + " CRS units) to WGS-84 longitude/latitude, natural bicubic";
  return mapFromAxes(std::move(axes), path);
}

namespace {

// The map's georeference as GDAL's north-up geotransform (pixel corners; the
// grid nodes are the pixel centres).
std::array<double, 6> geotransformOf(const mag::Map& map) {
  const mag::MapGrid& g = map.grid();
  const double r2d = c::kRadToDeg;
  return {(g.lon0_rad - 0.5 * g.dlon_rad) * r2d,
          g.dlon_rad * r2d,
          0.0,
          (map.latMax() + 0.5 * g.dlat_rad) * r2d,
          0.0,
          -g.dlat_rad * r2d};
}

// A per-cell array of the map in north-up file order, NaN at invalid cells.
template <class F>
std::vector<double> northUp(const mag::Map& map, F cell) {
  const mag::MapGrid& g = map.grid();
  const auto W = static_cast<std::size_t>(g.nx);
  std::vector<double> out(W * static_cast<std::size_t>(g.ny), kNaN);
  for (int i = 0; i < g.ny; ++i) {
    const std::size_t row = static_cast<std::size_t>(g.ny - 1 - i) * W;
    for (int j = 0; j < g.nx; ++j)
      if (map.cellValid(i, j)) out[row + static_cast<std::size_t>(j)] = cell(i, j);
  }
  return out;
}

}  // namespace

Result<void> writeMapGeoTiff(const std::string& path, const mag::Map& map, bool gradients) {
  const mag::MapGrid& g = map.grid();
  const auto W = static_cast<std::size_t>(g.nx);
  const auto f = northUp(map, [&](int i, int j) { return map.value(i, j); });
  std::vector<double> sd, dx, dy;
  if (map.hasSigma())
    sd = northUp(
        map, [&](int i, int j) { return g.sigma_nT[static_cast<std::size_t>(i) * W + static_cast<std::size_t>(j)]; });
  if (gradients) {
    const auto grad = [&](int i, int j) {
      return map.at(g.lat0_rad + i * g.dlat_rad, g.lon0_rad + j * g.dlon_rad, mag::Interpolation::kBicubic);
    };
    dx = northUp(map, [&](int i, int j) {
      const auto s = grad(i, j);
      return s.valid ? s.dE_nT_per_m : kNaN;
    });
    dy = northUp(map, [&](int i, int j) {
      const auto s = grad(i, j);
      return s.valid ? s.dN_nT_per_m : kNaN;
    });
  }
  const std::vector<double> alt(f.size(), g.alt_m);
  std::vector<GeoTiffBand> bands{{"F", &f}};
  if (!sd.empty()) bands.push_back({"STD", &sd});
  if (gradients) bands.push_back({"dX", &dx}), bands.push_back({"dY", &dy});
  bands.push_back({"ALT", &alt});
  std::vector<std::pair<std::string, std::string>> md{{"AREA_OR_POINT", "Area"}};
  md.emplace_back("UNITS", "F, STD: nT; dX (east), dY (north): nT/m; ALT: m above the WGS-84 ellipsoid");
  if (!g.info.empty()) md.emplace_back("MAGVIS_INFO", g.info);
  return writeRaster(path, "GTiff", g.nx, g.ny, geotransformOf(map), "EPSG:4326", bands, md);
}

Result<MapFileInfo> rasterMapInfo(const std::string& path) {
  auto ras = GdalRaster::open(path);
  if (!ras) return ras.error();
  const RasterInfo& r = ras->info();
  MapFileInfo i;
  i.format = "GDAL " + r.driver + ", " + std::to_string(r.width) + " x " + std::to_string(r.height) + " pixels";
  i.crs = r.crs_wkt.empty() ? std::string("none in the file")
                            : r.crs_name + (r.crs_authority.empty() ? "" : " (" + r.crs_authority + ")");
  for (std::size_t b = 0; b < r.bands.size(); ++b) {
    const RasterBand& rb = r.bands[b];
    i.bands.push_back(std::to_string(b + 1) + " " + (rb.description.empty() ? "(no description)" : rb.description) +
                      ": " + rb.type + ", no-data " + (rb.nodata ? format("%g", *rb.nodata) : std::string("none")));
  }
  return i;
}

Result<void> writeMapRaster(const std::string& path, const std::string& driver, const mag::Map& map,
                            std::vector<std::string>* dropped) {
  const mag::MapGrid& g = map.grid();
  const auto f = northUp(map, [&](int i, int j) { return map.value(i, j); });
  if (dropped) {
    dropped->push_back(format("the altitude (%.3f m): give --alt when reading it", g.alt_m));
    if (map.hasSigma()) dropped->push_back("the per-cell 1σ (STD)");
  }
  return writeRaster(path, driver, g.nx, g.ny, geotransformOf(map), "EPSG:4326", {{"F", &f}});
}

}  // namespace magvis::io
