#include "magvis/vision/gdal_imagery.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <vector>

namespace magvis::vision {

Result<GeoReference> georeferenceOf(const io::RasterInfo& info) {
  if (!info.has_geotransform) return Error{info.path + ": no geotransform (the file is not georeferenced)"};
  if (info.crs_wkt.empty()) return Error{info.path + ": a geotransform but no CRS (the file is not georeferenced)"};
  const auto& gt = info.geotransform;
  // GDAL: the outer corner of the top-left pixel; a world file: its centre.
  const std::array<double, 6> wf{
      gt[1], gt[4], gt[2], gt[5], gt[0] + 0.5 * gt[1] + 0.5 * gt[2], gt[3] + 0.5 * gt[4] + 0.5 * gt[5]};
  Result<GeoReference> g = Error{""};
  if (info.wgs84_lonlat) {
    g = GeoReference::worldLonLat(wf);
  } else if (info.utm_zone > 0) {
    g = GeoReference::worldUtm(wf, info.utm_zone, info.utm_north);
  } else {
    g = GeoReference::worldCrs(wf, info.crs_wkt);
  }
  if (!g) return Error{info.path + ": " + g.error().message};
  return g;
}

namespace {

// The bands to read: grey, or red, green and blue, each with an optional alpha.
struct Bands {
  int grey = 0, red = 0, green = 0, blue = 0, alpha = 0;
};

Result<Bands> chooseBands(const io::RasterInfo& info) {
  const int n = static_cast<int>(info.bands.size());
  auto named = [&](const char* colour) {
    for (int b = 0; b < n; ++b)
      if (info.bands[static_cast<std::size_t>(b)].color == colour) return b + 1;
    return 0;
  };
  if (named("Palette"))
    return Error{info.path +
                 ": a palette (colour table) image; expand it to RGB first (gdal_translate -expand rgb IN OUT)"};
  Bands s;
  s.alpha = named("Alpha");
  s.red = named("Red");
  s.green = named("Green");
  s.blue = named("Blue");
  if (!(s.red && s.green && s.blue)) {
    s.red = s.green = s.blue = 0;
    if (const int g = named("Gray")) {
      s.grey = g;
    } else if (n == 1 || (n == 2 && s.alpha == 2)) {
      s.grey = 1;
    } else if (n >= 3 && s.alpha != 1 && s.alpha != 2 && s.alpha != 3) {
      s.red = 1;  // no colours named: bands 1..3 are taken as red, green, blue
      s.green = 2;
      s.blue = 3;
    } else {
      return Error{info.path + ": cannot tell which of its " + std::to_string(n) +
                   " bands are grey or red, green and blue (GDAL names no colours)"};
    }
  }
  for (int b : {s.grey, s.red, s.green, s.blue, s.alpha})
    if (b > 0 && info.bands[static_cast<std::size_t>(b - 1)].type != "Byte")
      return Error{info.path + ": band " + std::to_string(b) + " is " +
                   info.bands[static_cast<std::size_t>(b - 1)].type +
                   "; reference orthophotos must be 8-bit (Byte): convert it, choosing the range, with e.g. "
                   "gdal_translate -ot Byte -scale MIN MAX 1 255 IN OUT"};
  return s;
}

}  // namespace

GdalImagery::GdalImagery(io::GdalRaster raster, GeoReference georef, const GdalImageryOptions& o)
    : raster_(std::move(raster)), georef_(std::move(georef)), o_(o) {}

Result<std::unique_ptr<GdalImagery>> GdalImagery::open(const std::string& path, const GdalImageryOptions& o) {
  auto raster = io::GdalRaster::open(path);
  if (!raster) return raster.error();
  return fromRaster(std::move(*raster), o);
}

Result<std::unique_ptr<GdalImagery>> GdalImagery::fromRaster(io::GdalRaster raster, const GdalImageryOptions& o) {
  const io::RasterInfo& info = raster.info();
  if (o.tile_px <= 0) return Error{info.path + ": tile size " + std::to_string(o.tile_px) + " px must be positive"};
  auto bands = chooseBands(info);
  if (!bands) return bands.error();
  auto g = georeferenceOf(info);
  if (!g) return g.error();
  std::unique_ptr<GdalImagery> im(new GdalImagery(std::move(raster), std::move(*g), o));
  im->grey_ = bands->grey;
  im->red_ = bands->red;
  im->green_ = bands->green;
  im->blue_ = bands->blue;
  im->alpha_ = bands->alpha;
  return im;
}

std::string GdalImagery::layout() const { return std::string(grey_ ? "grey" : "RGB") + (alpha_ ? " + alpha" : ""); }

std::string GdalImagery::describe() const {
  const io::RasterInfo& in = info();
  return in.driver + ", " + (in.crs_name.empty() ? std::string("unnamed CRS") : in.crs_name) +
         (in.crs_authority.empty() ? "" : " (" + in.crs_authority + ")") + ", " + layout() + (grey_ ? "" : " to grey");
}

Result<void> GdalImagery::status() const {
  std::lock_guard<std::mutex> lock(m_);
  if (error_.empty()) return {};
  return Error{error_};
}

GrayImage GdalImagery::region(int r0, int c0, int rows, int cols) const {
  GrayImage out(std::max(rows, 0), std::max(cols, 0), 0);
  if (out.empty()) return out;
  const io::RasterInfo& in = info();
  const int ra = std::max(r0, 0), rb = std::min(r0 + rows, in.height);
  const int ca = std::max(c0, 0), cb = std::min(c0 + cols, in.width);
  if (ra >= rb || ca >= cb) return out;
  const int w = cb - ca, h = rb - ra;

  // The window of each band (colour first, then alpha), read under the lock.
  std::vector<int> want = grey_ ? std::vector<int>{grey_} : std::vector<int>{red_, green_, blue_};
  if (alpha_) want.push_back(alpha_);
  std::vector<std::vector<std::uint8_t>> px(want.size());
  {
    std::lock_guard<std::mutex> lock(m_);
    for (std::size_t k = 0; k < want.size(); ++k) {
      auto b = raster_.readBytes(want[k], ca, ra, w, h, w, h);
      if (!b) {
        if (error_.empty()) error_ = b.error().message;
        return out;
      }
      px[k] = std::move(*b);
    }
    pixels_read_ += static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) * want.size();
    if (o_.cache_bytes >= 0 && io::gdalCacheBytes() > o_.cache_bytes) raster_.dropCache();
  }

  // No-data values of the colour (or grey) bands, as bytes.
  const std::size_t nc = grey_ ? 1 : 3;
  std::optional<std::uint8_t> nodata[3];
  bool any_nodata = false;
  for (std::size_t k = 0; k < nc; ++k) {
    const auto& nd = in.bands[static_cast<std::size_t>(want[k] - 1)].nodata;
    if (nd && *nd >= 0.0 && *nd <= 255.0 && *nd == std::floor(*nd)) {
      nodata[k] = static_cast<std::uint8_t>(*nd);
      any_nodata = true;
    }
  }
  const std::uint8_t* alpha = alpha_ ? px.back().data() : nullptr;
  for (int y = 0; y < h; ++y) {
    std::uint8_t* dst = &out.at(ra - r0 + y, ca - c0);
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = 0; x < w; ++x) {
      const std::size_t i = row + static_cast<std::size_t>(x);
      if (alpha && alpha[i] == 0) continue;  // stays 0: no data
      if (any_nodata) {
        bool all = true;
        for (std::size_t k = 0; k < nc; ++k)
          if (nodata[k] && px[k][i] != *nodata[k]) all = false;
        if (all) continue;
      }
      if (grey_) {
        dst[x] = px[0][i];
      } else {
        // libpng's rgb_to_gray as OpenCV asks for it (weights 0.299, 0.587
        // truncated to 15 bits, blue the remainder), truncated: what
        // cv::imread(IMREAD_GRAYSCALE) returns for the same picture as PNG.
        const std::uint32_t v = 9797u * px[0][i] + 19234u * px[1][i] + 3737u * px[2][i];
        dst[x] = static_cast<std::uint8_t>(v >> 15);
      }
    }
  }
  return out;
}

}  // namespace magvis::vision
