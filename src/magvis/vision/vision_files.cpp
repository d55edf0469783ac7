#include "magvis/vision/vision_files.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <mutex>

#include "magvis/core/constants.hpp"
#include "magvis/io/gdal_raster.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/vision/gdal_imagery.hpp"

namespace magvis::vision {

using io::H5Array;
using io::H5Bytes;
using io::H5File;

namespace c = magvis::constants;

namespace {

const char* kindName(vision::GeoKind k) {
  switch (k) {
    case vision::GeoKind::kLocal: return "local";
    case vision::GeoKind::kWorldLonLat: return "world_lonlat";
    case vision::GeoKind::kWorldUtm: return "world_utm";
    case vision::GeoKind::kCrs: return "world_crs";
  }
  return "?";
}

H5Array scalar(double v) { return H5Array{{}, {v}}; }
H5Array vec(std::vector<double> v) {
  H5Array a;
  a.dims = {v.size()};
  a.data = std::move(v);
  return a;
}

Result<void> writeGeoref(H5File& f, const std::string& g, const vision::GeoReference& r) {
  if (auto e = f.writeString(g + "/kind", kindName(r.kind())); !e) return e;
  if (auto e = f.write(g + "/origin_lat_deg", scalar(r.origin.lat_rad * c::kRadToDeg)); !e) return e;
  if (auto e = f.write(g + "/origin_lon_deg", scalar(r.origin.lon_rad * c::kRadToDeg)); !e) return e;
  if (auto e = f.write(g + "/gsd_m", scalar(r.gsd_m)); !e) return e;
  if (auto e = f.write(g + "/world_file", vec({r.wf.begin(), r.wf.end()})); !e) return e;
  if (auto e = f.write(g + "/utm_zone", scalar(r.utm_zone)); !e) return e;
  if (auto e = f.write(g + "/utm_north", scalar(r.utm_north ? 1.0 : 0.0)); !e) return e;
  if (r.kind() == vision::GeoKind::kCrs)
    if (auto e = f.writeString(g + "/crs", r.crs); !e) return e;
  if (auto e = f.write(g + "/terrain_h_m", scalar(r.terrain_h_m)); !e) return e;
  if (!r.dem_h_m.empty()) {
    H5Array d;
    d.dims = {static_cast<std::size_t>(r.dem_rows), static_cast<std::size_t>(r.dem_cols)};
    d.data.assign(r.dem_h_m.begin(), r.dem_h_m.end());
    if (auto e = f.write(g + "/dem_h_m", d); !e) return e;
    if (auto e = f.write(g + "/dem_step_px", scalar(r.dem_step)); !e) return e;
  }
  return {};
}

Result<vision::GeoReference> readGeoref(const H5File& f, const std::string& g) {
  auto kind = f.readString(g + "/kind");
  if (!kind) return kind.error();
  auto num = [&](const char* name) { return f.readScalar(g + "/" + name); };
  vision::GeoReference r;
  if (*kind == "local") {
    auto lat = num("origin_lat_deg"), lon = num("origin_lon_deg"), gsd = num("gsd_m");
    if (!lat) return lat.error();
    if (!lon) return lon.error();
    if (!gsd) return gsd.error();
    if (!(*gsd > 0.0) || !std::isfinite(*gsd))
      return Error{f.path() + ": dataset '" + g + "/gsd_m' = " + std::to_string(*gsd) + " (must be positive)"};
    if (!(std::abs(*lat) < 90.0) || !(std::abs(*lon) <= 360.0))
      return Error{f.path() + ": '" + g + "/origin_lat_deg' or 'origin_lon_deg' out of range (" + std::to_string(*lat) +
                   ", " + std::to_string(*lon) + ")"};
    r = vision::GeoReference::local(geo::Lla{*lat * c::kDegToRad, *lon * c::kDegToRad, 0.0}, *gsd);
  } else if (*kind == "world_lonlat" || *kind == "world_utm" || *kind == "world_crs") {
    auto wf = f.read(g + "/world_file");
    if (!wf) return wf.error();
    if (wf->size() != 6)
      return Error{f.path() + ": '" + g + "/world_file' must have 6 values, has " + std::to_string(wf->size())};
    std::array<double, 6> w{};
    for (std::size_t i = 0; i < 6; ++i) w[i] = wf->data[i];
    Result<vision::GeoReference> made = Error{""};
    if (*kind == "world_lonlat") {
      made = vision::GeoReference::worldLonLat(w);
    } else if (*kind == "world_crs") {
      auto crs = f.readString(g + "/crs");
      if (!crs) return crs.error();
      made = vision::GeoReference::worldCrs(w, *crs);
    } else {
      auto zone = num("utm_zone"), north = num("utm_north");
      if (!zone) return zone.error();
      if (!north) return north.error();
      made = vision::GeoReference::worldUtm(w, static_cast<int>(*zone), *north != 0.0);
    }
    if (!made) return Error{f.path() + ": '" + g + "': " + made.error().message};
    r = *made;
  } else {
    return Error{f.path() + ": dataset '" + g + "/kind' = '" + *kind +
                 "' (expected local, world_lonlat, world_utm or world_crs)"};
  }
  auto th = num("terrain_h_m");
  if (!th) return th.error();
  r.terrain_h_m = *th;
  if (f.has(g + "/dem_h_m")) {
    auto d = f.read(g + "/dem_h_m");
    if (!d) return d.error();
    auto step = num("dem_step_px");
    if (!step) return step.error();
    if (d->dims.size() != 2 || !(*step >= 1.0))
      return Error{f.path() + ": '" + g + "/dem_h_m' must be 2-D with dem_step_px >= 1"};
    r.dem_rows = static_cast<int>(d->dims[0]);
    r.dem_cols = static_cast<int>(d->dims[1]);
    r.dem_step = static_cast<int>(*step);
    r.dem_h_m.assign(d->data.begin(), d->data.end());
  }
  return r;
}

constexpr std::size_t kLandmarkCols = 9;  // x y size angle response octave lat_deg lon_deg h_m

}  // namespace

Result<void> writeLandmarks(const std::string& path, const LandmarkDatabase& db,
                            const vision::ReferenceImagery* pixels) {
  auto f = H5File::open(path, H5File::Mode::kTruncate);
  if (!f) return f.error();
  if (auto e = f->writeString("/format", "magvis landmarks 1"); !e) return e;
  if (auto e = f->writeString("/source", db.source); !e) return e;
  if (auto e = writeGeoref(*f, "/reference", db.georef); !e) return e;
  if (auto e = f->write("/reference/rows_px", scalar(db.grid.rows_px)); !e) return e;
  if (auto e = f->write("/reference/cols_px", scalar(db.grid.cols_px)); !e) return e;
  if (auto e = f->write("/reference/tile_px", scalar(db.grid.tile_px)); !e) return e;
  const vision::DetectorOptions& d = db.detector;
  if (auto e = f->writeString("/detector/kind", vision::toString(d.kind)); !e) return e;
  if (auto e = f->write("/detector/tile_features", scalar(d.tile_features)); !e) return e;
  if (auto e = f->write("/detector/orb_scale", scalar(d.orb_scale)); !e) return e;
  if (auto e = f->write("/detector/orb_levels", scalar(d.orb_levels)); !e) return e;
  if (auto e = f->write("/detector/orb_fast_threshold", scalar(d.orb_fast_threshold)); !e) return e;
  if (auto e = f->write("/detector/border_px", scalar(d.border_px)); !e) return e;

  std::size_t total = 0;
  int desc_cols = 0;
  bool binary = true;
  for (const auto& t : db.tiles) {
    total += t.landmarks.size();
    if (t.desc.rows != static_cast<int>(t.landmarks.size()))
      return Error{path + ": tile (" + std::to_string(t.tr) + ", " + std::to_string(t.tc) + ") has " +
                   std::to_string(t.landmarks.size()) + " landmarks but " + std::to_string(t.desc.rows) +
                   " descriptors"};
    if (t.desc.rows > 0) {
      if (desc_cols != 0 && (t.desc.cols != desc_cols || t.desc.binary != binary))
        return Error{path + ": tiles have different descriptor sizes"};
      desc_cols = t.desc.cols;
      binary = t.desc.binary;
    }
  }
  H5Array tiles;
  tiles.dims = {db.tiles.size(), 4};  // tr tc first_landmark valid_fraction
  H5Array lm;
  lm.dims = {total, kLandmarkCols};
  lm.data.reserve(total * kLandmarkCols);
  H5Bytes bdesc;
  H5Array fdesc;
  std::size_t first = 0;
  for (const auto& t : db.tiles) {
    tiles.data.insert(tiles.data.end(), {double(t.tr), double(t.tc), double(first), t.valid_fraction});
    first += t.landmarks.size();
    for (const auto& l : t.landmarks)
      lm.data.insert(lm.data.end(), {double(l.x), double(l.y), double(l.size), double(l.angle), double(l.response),
                                     double(l.octave), l.lat_rad * c::kRadToDeg, l.lon_rad * c::kRadToDeg, l.h_m});
    if (binary) {
      bdesc.data.insert(bdesc.data.end(), t.desc.bytes.begin(), t.desc.bytes.end());
    } else {
      const auto* p = reinterpret_cast<const float*>(t.desc.bytes.data());
      for (std::size_t k = 0; k < t.desc.bytes.size() / sizeof(float); ++k) fdesc.data.push_back(p[k]);
    }
  }
  if (auto e = f->write("/tiles", tiles); !e) return e;
  if (auto e = f->write("/landmarks", lm); !e) return e;
  if (binary) {
    bdesc.dims = {total, static_cast<std::size_t>(desc_cols)};
    if (auto e = f->writeBytes("/descriptors", bdesc); !e) return e;
  } else {
    fdesc.dims = {total, static_cast<std::size_t>(desc_cols)};
    if (auto e = f->write("/descriptors", fdesc); !e) return e;
  }
  if (pixels == nullptr) return {};
  const vision::TileGrid g = db.grid;
  if (pixels->grid().rows_px != g.rows_px || pixels->grid().cols_px != g.cols_px)
    return Error{path + ": the pixels are " + std::to_string(pixels->grid().cols_px) + " x " +
                 std::to_string(pixels->grid().rows_px) + ", the database's reference " + std::to_string(g.cols_px) +
                 " x " + std::to_string(g.rows_px)};
  auto w = io::H5ImageWriter::create(*f, "/image", static_cast<std::size_t>(g.rows_px),
                                     static_cast<std::size_t>(g.cols_px), static_cast<std::size_t>(g.tile_px));
  if (!w) return w.error();
  for (int tr = 0; tr < g.tileRows(); ++tr)
    for (int tc = 0; tc < g.tileCols(); ++tc) {
      const int r0 = tr * g.tile_px, c0 = tc * g.tile_px;
      const int rows = std::min(g.tile_px, g.rows_px - r0), cols = std::min(g.tile_px, g.cols_px - c0);
      const vision::GrayImage t = pixels->region(r0, c0, rows, cols);
      if (auto e = w->write(static_cast<std::size_t>(r0), static_cast<std::size_t>(c0), static_cast<std::size_t>(rows),
                            static_cast<std::size_t>(cols), t.px.data());
          !e)
        return e;
    }
  return pixels->status();  // a window that could not be read: an error, not a database with holes
}

Result<LandmarkDatabase> readLandmarks(const std::string& path) {
  auto f = H5File::open(path, H5File::Mode::kRead);
  if (!f) return f.error();
  auto fmt = f->readString("/format");
  if (!fmt) return Error{path + ": not a magvis landmark database (no /format)"};
  if (*fmt != "magvis landmarks 1") return Error{path + ": /format = '" + *fmt + "' (expected 'magvis landmarks 1')"};
  LandmarkDatabase db;
  if (auto s = f->readString("/source")) db.source = *s;
  db.has_pixels = f->has("/image");
  auto g = readGeoref(*f, "/reference");
  if (!g) return g.error();
  db.georef = *g;
  for (auto [name, dst] : {std::pair<const char*, int*>{"/reference/rows_px", &db.grid.rows_px},
                           {"/reference/cols_px", &db.grid.cols_px},
                           {"/reference/tile_px", &db.grid.tile_px}}) {
    auto v = f->readScalar(name);
    if (!v) return v.error();
    if (!(*v >= 1.0)) return Error{path + ": dataset '" + name + "' = " + std::to_string(*v) + " (must be >= 1)"};
    *dst = static_cast<int>(*v);
  }
  if (db.has_pixels) {
    auto shape = f->shape("/image");
    if (!shape) return shape.error();
    const std::vector<std::size_t> want{static_cast<std::size_t>(db.grid.rows_px),
                                        static_cast<std::size_t>(db.grid.cols_px)};
    if (*shape != want) {
      std::string got;
      for (std::size_t n : *shape) got += (got.empty() ? "" : " x ") + std::to_string(n);
      return Error{path + ": dataset '/image' is " + got + ", the reference " + std::to_string(db.grid.rows_px) +
                   " x " + std::to_string(db.grid.cols_px) + " (/reference/rows_px x cols_px)"};
    }
  }
  auto kind = f->readString("/detector/kind");
  if (!kind) return kind.error();
  auto dk = vision::detectorFromString(*kind);
  if (!dk) return Error{path + ": /detector/kind: " + dk.error().message};
  db.detector.kind = *dk;
  auto num = [&](const char* n, auto& dst) -> Result<void> {
    auto v = f->readScalar(n);
    if (!v) return v.error();
    dst = static_cast<std::remove_reference_t<decltype(dst)>>(*v);
    return {};
  };
  if (auto e = num("/detector/tile_features", db.detector.tile_features); !e) return e.error();
  if (auto e = num("/detector/orb_scale", db.detector.orb_scale); !e) return e.error();
  if (auto e = num("/detector/orb_levels", db.detector.orb_levels); !e) return e.error();
  if (auto e = num("/detector/orb_fast_threshold", db.detector.orb_fast_threshold); !e) return e.error();
  if (auto e = num("/detector/border_px", db.detector.border_px); !e) return e.error();

  auto tiles = f->read("/tiles");
  if (!tiles) return tiles.error();
  auto lm = f->read("/landmarks");
  if (!lm) return lm.error();
  if (tiles->dims.size() != 2 || tiles->dims[1] != 4) return Error{path + ": dataset '/tiles' must be N x 4"};
  if (lm->dims.size() != 2 || lm->dims[1] != kLandmarkCols)
    return Error{path + ": dataset '/landmarks' must be M x " + std::to_string(kLandmarkCols)};
  const std::size_t nt = tiles->dims[0], nl = lm->dims[0];
  bool binary = true;
  H5Bytes bdesc;
  H5Array fdesc;
  std::size_t cols = 0;
  if (auto b = f->readBytes("/descriptors")) {
    bdesc = std::move(*b);
    if (bdesc.dims.size() != 2 || bdesc.dims[0] != nl)
      return Error{path + ": dataset '/descriptors' must be M x bytes"};
    cols = bdesc.dims[1];
  } else {
    auto fl = f->read("/descriptors");
    if (!fl) return fl.error();
    fdesc = std::move(*fl);
    binary = false;
    if (fdesc.dims.size() != 2 || fdesc.dims[0] != nl)
      return Error{path + ": dataset '/descriptors' must be M x floats"};
    cols = fdesc.dims[1];
  }
  const vision::TileGrid& grid = db.grid;
  for (std::size_t i = 0; i < nt; ++i) {
    const double* row = &tiles->data[i * 4];
    vision::LandmarkTile t;
    t.tr = static_cast<int>(row[0]);
    t.tc = static_cast<int>(row[1]);
    t.kind = db.detector.kind;
    t.valid_fraction = row[3];
    if (!grid.contains(t.tr, t.tc))
      return Error{path + ": /tiles row " + std::to_string(i) + ": tile (" + std::to_string(t.tr) + ", " +
                   std::to_string(t.tc) + ") is outside the " + std::to_string(grid.tileRows()) + " x " +
                   std::to_string(grid.tileCols()) + " grid"};
    const auto b = static_cast<std::size_t>(row[2]);
    const std::size_t e = i + 1 < nt ? static_cast<std::size_t>(tiles->data[(i + 1) * 4 + 2]) : nl;
    if (b > e || e > nl)
      return Error{path + ": /tiles row " + std::to_string(i) + ": bad first landmark " + std::to_string(b)};
    t.desc.binary = binary;
    t.desc.rows = static_cast<int>(e - b);
    t.desc.cols = static_cast<int>(cols);
    for (std::size_t k = b; k < e; ++k) {
      const double* L = &lm->data[k * kLandmarkCols];
      vision::Landmark l;
      l.x = static_cast<float>(L[0]);
      l.y = static_cast<float>(L[1]);
      l.size = static_cast<float>(L[2]);
      l.angle = static_cast<float>(L[3]);
      l.response = static_cast<float>(L[4]);
      l.octave = static_cast<int>(L[5]);
      l.lat_rad = L[6] * c::kDegToRad;
      l.lon_rad = L[7] * c::kDegToRad;
      l.h_m = L[8];
      if (!std::isfinite(l.lat_rad) || !std::isfinite(l.lon_rad) || !std::isfinite(l.h_m))
        return Error{path + ": /landmarks row " + std::to_string(k) + " has a non-finite position"};
      t.landmarks.push_back(l);
    }
    if (binary) {
      t.desc.bytes.assign(bdesc.data.begin() + static_cast<std::ptrdiff_t>(b * cols),
                          bdesc.data.begin() + static_cast<std::ptrdiff_t>(e * cols));
    } else {
      t.desc.bytes.resize((e - b) * cols * sizeof(float));
      auto* p = reinterpret_cast<float*>(t.desc.bytes.data());
      for (std::size_t k = 0; k < (e - b) * cols; ++k) p[k] = static_cast<float>(fdesc.data[b * cols + k]);
    }
    db.tiles.push_back(std::move(t));
  }
  return db;
}

namespace {

// The pixels a landmark database holds, read window by window.
class DatabaseImagery : public vision::ReferenceImagery {
 public:
  DatabaseImagery(io::H5File f, io::H5ImageReader r, vision::GeoReference g, int tile_px)
      : file_(std::move(f)), reader_(std::move(r)), georef_(std::move(g)), tile_px_(tile_px) {}
  const vision::GeoReference& georef() const override { return georef_; }
  vision::TileGrid grid() const override {
    return vision::TileGrid{static_cast<int>(reader_.rows()), static_cast<int>(reader_.cols()), tile_px_};
  }
  vision::GrayImage region(int r0, int c0, int rows, int cols) const override {
    vision::GrayImage out;
    out.rows = std::max(rows, 0);
    out.cols = std::max(cols, 0);
    out.px.assign(static_cast<std::size_t>(out.rows) * static_cast<std::size_t>(out.cols), 0);
    // The part inside the image; the rest stays 0 (no data).
    const int R = static_cast<int>(reader_.rows()), C = static_cast<int>(reader_.cols());
    const int y0 = std::max(r0, 0), y1 = std::min(r0 + out.rows, R);
    const int x0 = std::max(c0, 0), x1 = std::min(c0 + out.cols, C);
    if (y1 <= y0 || x1 <= x0) return out;
    std::vector<std::uint8_t> block(static_cast<std::size_t>(y1 - y0) * static_cast<std::size_t>(x1 - x0));
    auto e = reader_.read(static_cast<std::size_t>(y0), static_cast<std::size_t>(x0), static_cast<std::size_t>(y1 - y0),
                          static_cast<std::size_t>(x1 - x0), block.data());
    if (!e) {
      std::lock_guard<std::mutex> l(m_);
      if (status_) status_ = e;
      return out;
    }
    for (int y = y0; y < y1; ++y)
      std::copy_n(block.data() + static_cast<std::size_t>(y - y0) * static_cast<std::size_t>(x1 - x0), x1 - x0,
                  out.px.data() + static_cast<std::size_t>(y - r0) * static_cast<std::size_t>(out.cols) + (x0 - c0));
    return out;
  }
  Result<void> status() const override {
    std::lock_guard<std::mutex> l(m_);
    return status_;
  }
  std::string describe() const override { return "the pixels stored in " + file_.path(); }

 private:
  io::H5File file_;
  io::H5ImageReader reader_;
  vision::GeoReference georef_;
  int tile_px_;
  mutable std::mutex m_;
  mutable Result<void> status_;
};

}  // namespace

Result<std::shared_ptr<const vision::ReferenceImagery>> readLandmarkPixels(const std::string& path,
                                                                           const LandmarkDatabase& db) {
  if (!db.has_pixels)
    return Error{path + ": the database holds no reference pixels (no /image: built with --no-pixels)"};
  auto f = H5File::open(path, H5File::Mode::kRead);
  if (!f) return f.error();
  auto r = io::H5ImageReader::open(*f, "/image");
  if (!r) return r.error();
  if (r->rows() != static_cast<std::size_t>(db.grid.rows_px) || r->cols() != static_cast<std::size_t>(db.grid.cols_px))
    return Error{path + ": dataset '/image' is " + std::to_string(r->rows()) + " x " + std::to_string(r->cols()) +
                 ", the reference " + std::to_string(db.grid.rows_px) + " x " + std::to_string(db.grid.cols_px)};
  return std::shared_ptr<const vision::ReferenceImagery>(
      std::make_shared<DatabaseImagery>(std::move(*f), std::move(*r), db.georef, db.grid.tile_px));
}

Result<void> writeReferenceH5(const std::string& path, const vision::GrayImage& image, const vision::GeoReference& g) {
  auto f = H5File::open(path, H5File::Mode::kTruncate);
  if (!f) return f.error();
  if (auto e = f->writeString("/format", "magvis reference 1"); !e) return e;
  H5Bytes px;
  px.dims = {static_cast<std::size_t>(image.rows), static_cast<std::size_t>(image.cols)};
  px.data = image.px;
  if (auto e = f->writeBytes("/image", px); !e) return e;
  return writeGeoref(*f, "/reference", g);
}

namespace {

bool endsWithNoCase(const std::string& s, const std::string& e) {
  if (s.size() < e.size()) return false;
  for (std::size_t i = 0; i < e.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - e.size() + i])) != e[i]) return false;
  return true;
}

// A TIFF with its own georeference, read window by window; nullptr (and no
// error) when the file has none, for the world file to give it.
Result<std::unique_ptr<vision::ReferenceImagery>> readGeoTiff(const std::string& path, int tile_px, int utm_zone,
                                                              bool utm_north, double terrain_h_m) {
  auto raster = io::GdalRaster::open(path);
  if (!raster || !raster->info().has_geotransform || raster->info().crs_wkt.empty())
    return std::unique_ptr<vision::ReferenceImagery>();
  const io::RasterInfo info = raster->info();
  vision::GdalImageryOptions o;
  o.tile_px = tile_px;
  auto im = vision::GdalImagery::fromRaster(std::move(*raster), o);
  if (!im) return im.error();
  if (utm_zone > 0 && (info.utm_zone != utm_zone || info.utm_north != utm_north))
    return Error{path + ": UTM zone " + std::to_string(utm_zone) + (utm_north ? " north" : " south") +
                 " was given (--utm-zone, --south: for world files), but the GeoTIFF is georeferenced in " +
                 (info.crs_name.empty() ? std::string("another CRS") : info.crs_name) +
                 (info.crs_authority.empty() ? "" : " (" + info.crs_authority + ")") +
                 "; leave the zone out to use the file's own CRS"};
  (*im)->setTerrainHeight(terrain_h_m);
  return std::unique_ptr<vision::ReferenceImagery>(std::move(*im));
}

}  // namespace

Result<std::unique_ptr<vision::ReferenceImagery>> readReference(const std::string& path, int tile_px, int utm_zone,
                                                                bool utm_north, double terrain_h_m) {
  const bool h5 = path.size() > 3 && (path.substr(path.size() - 3) == ".h5" || path.substr(path.size() - 5) == ".hdf5");
  if (!h5) {
    const bool tiff = endsWithNoCase(path, ".tif") || endsWithNoCase(path, ".tiff");
    if (tiff) {
      auto g = readGeoTiff(path, tile_px, utm_zone, utm_north, terrain_h_m);
      if (!g) return g.error();
      if (*g) return std::move(*g);
    }
    auto r = vision::readReferenceImage(path, utm_zone, utm_north, tile_px);
    if (!r && tiff) return Error{r.error().message + "; nor does the TIFF carry a georeference of its own (GeoTIFF)"};
    if (!r) return r.error();
    auto g = (*r)->georef();
    g.terrain_h_m = terrain_h_m;
    vision::GrayImage img = (*r)->image();
    return std::unique_ptr<vision::ReferenceImagery>(
        std::make_unique<vision::InMemoryImagery>(std::move(img), g, tile_px));
  }
  auto f = H5File::open(path, H5File::Mode::kRead);
  if (!f) return f.error();
  auto fmt = f->readString("/format");
  if (!fmt || *fmt != "magvis reference 1")
    return Error{path + ": not a magvis reference image (/format must be 'magvis reference 1')"};
  auto px = f->readBytes("/image");
  if (!px) return px.error();
  if (px->dims.size() != 2 || px->dims[0] == 0 || px->dims[1] == 0)
    return Error{path + ": dataset '/image' must be a non-empty rows x cols array"};
  auto g = readGeoref(*f, "/reference");
  if (!g) return g.error();
  vision::GrayImage img;
  img.rows = static_cast<int>(px->dims[0]);
  img.cols = static_cast<int>(px->dims[1]);
  img.px = std::move(px->data);
  return std::unique_ptr<vision::ReferenceImagery>(
      std::make_unique<vision::InMemoryImagery>(std::move(img), *g, tile_px));
}

}  // namespace magvis::vision
