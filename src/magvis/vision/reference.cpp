#include "magvis/vision/reference.hpp"

#include "magvis/core/format.hpp"
#include "magvis/io/gdal_raster.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <vector>

namespace magvis::vision {

GrayImage InMemoryImagery::region(int r0, int c0, int rows, int cols) const {
  GrayImage out(std::max(rows, 0), std::max(cols, 0), 0);
  if (out.empty()) return out;
  // Intersection of the request with the image; everything else stays 0 (no data).
  const int ra = std::max(r0, 0), rb = std::min(r0 + rows, image_.rows);
  const int ca = std::max(c0, 0), cb = std::min(c0 + cols, image_.cols);
  if (ra >= rb || ca >= cb) return out;
  const auto n = static_cast<std::size_t>(cb - ca);
  for (int r = ra; r < rb; ++r)
    std::memcpy(&out.at(r - r0, ca - c0),
                image_.px.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(image_.cols) +
                    static_cast<std::size_t>(ca),
                n);
  return out;
}

Result<GrayImage> readImageFile(const std::string& path) {
  // The size from the file's header (GDAL reads headers only) before the
  // decoder allocates it: a 20000 x 20000 PNG is refused here, not by an
  // out-of-memory abort under a memory limit.
  if (auto ras = io::GdalRaster::open(path)) {
    const double px = static_cast<double>(ras->info().width) * static_cast<double>(ras->info().height);
    if (px > kMaxImagePixels)
      return Error{path + ": the image is " + std::to_string(ras->info().width) + " x " +
                   std::to_string(ras->info().height) + " pixels (" + format("%.3g", px) + "); at most " +
                   format("%.3g", kMaxImagePixels) + " pixels are read (tile larger imagery: docs/vision.md)"};
  }
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot read the image (" + e.msg + ")"};
  }
  if (m.empty()) return Error{path + ": cannot read the image (missing, unreadable or not PNG/JPEG/TIFF)"};
  if (m.depth() != CV_8U) m.convertTo(m, CV_8U);
  GrayImage out(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r) std::memcpy(&out.at(r, 0), m.ptr<std::uint8_t>(r), static_cast<std::size_t>(m.cols));
  return out;
}

namespace {
bool fileExists(const std::string& p) { return std::ifstream(p).good(); }
}  // namespace

Result<std::unique_ptr<InMemoryImagery>> readReferenceImage(const std::string& path, int utm_zone, bool utm_north,
                                                            int tile_px) {
  if (tile_px <= 0) return Error{path + ": tile size " + std::to_string(tile_px) + " px must be positive"};
  auto img = readImageFile(path);
  if (!img) return img.error();
  // World file beside the image: the stem with the extension's first and last
  // letters + 'w' (.pgw, .jgw, .tfw), the extension + 'w' (.pngw), or .wld.
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash) && dot + 1 < path.size();
  const std::string stem = has_ext ? path.substr(0, dot) : path;
  std::vector<std::string> tried;
  if (has_ext) {
    const std::string ext = path.substr(dot + 1);
    if (ext.size() >= 2) tried.push_back(stem + "." + ext.front() + ext.back() + "w");
    tried.push_back(stem + "." + ext + "w");
  }
  tried.push_back(stem + ".wld");
  std::string found;
  for (const auto& t : tried)
    if (fileExists(t)) {
      found = t;
      break;
    }
  if (found.empty()) {
    std::string list;
    for (const auto& t : tried) list += (list.empty() ? "" : ", ") + t;
    return Error{path + ": no world file beside the image (tried " + list + ")"};
  }
  auto wf = readWorldFile(found);
  if (!wf) return wf.error();
  auto g = utm_zone > 0 ? GeoReference::worldUtm(*wf, utm_zone, utm_north) : GeoReference::worldLonLat(*wf);
  if (!g) return Error{found + ": " + g.error().message};
  if (auto r = checkImageCorners(*g, img->rows, img->cols); !r) return Error{found + ": " + r.error().message};
  return std::make_unique<InMemoryImagery>(std::move(*img), std::move(*g), tile_px);
}

Result<void> writeImageFile(const std::string& path, const GrayImage& image) {
  if (image.empty()) return Error{path + ": cannot write an empty image"};
  const cv::Mat m(image.rows, image.cols, CV_8UC1, const_cast<std::uint8_t*>(image.px.data()));
  try {
    if (!cv::imwrite(path, m)) return Error{path + ": cannot write the image"};
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot write the image (" + e.msg + ")"};
  }
  return {};
}

}  // namespace magvis::vision
