#include "magvis/vision/landmarks.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <opencv2/core/ocl.hpp>
#include <opencv2/imgproc.hpp>

#include "magvis/vision/detail/cv_features.hpp"

namespace magvis::vision {

const char* toString(DetectorKind k) {
  switch (k) {
    case DetectorKind::kOrb: return "orb";
    case DetectorKind::kAkaze: return "akaze";
    case DetectorKind::kSift: return "sift";
  }
  return "?";
}

Result<DetectorKind> detectorFromString(const std::string& s) {
  std::string l = s;
  std::transform(l.begin(), l.end(), l.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (l == "orb") return DetectorKind::kOrb;
  if (l == "akaze") return DetectorKind::kAkaze;
  if (l == "sift") return DetectorKind::kSift;
  return Error{"detector '" + s + "' is not one of orb, akaze, sift"};
}

namespace detail {

void cpuOnly() {
  static std::once_flag once;
  std::call_once(once, [] { cv::setNumThreads(0); });
  cv::ocl::setUseOpenCL(false);  // per thread in OpenCV
}

cv::Ptr<cv::Feature2D> makeFeature2D(const DetectorOptions& o, int n) {
  switch (o.kind) {
    case DetectorKind::kOrb:
      return cv::ORB::create(n, o.orb_scale, o.orb_levels, kOrbEdgeThreshold, 0, 2, cv::ORB::HARRIS_SCORE,
                             kOrbPatchSize, o.orb_fast_threshold);
    case DetectorKind::kAkaze: return cv::AKAZE::create();
    case DetectorKind::kSift: return cv::SIFT::create(n);
  }
  return cv::ORB::create(n);
}

void detectAndDescribe(cv::Feature2D& f, DetectorKind kind, const cv::Mat& img, const cv::Mat& mask, int n,
                       std::vector<cv::KeyPoint>& kps, cv::Mat& desc) {
  kps.clear();
  if (kind == DetectorKind::kAkaze) {
    f.detect(img, kps, mask);
    cv::KeyPointsFilter::retainBest(kps, n);
    if (static_cast<int>(kps.size()) > n) kps.resize(static_cast<std::size_t>(n));
    f.compute(img, kps, desc);
  } else {
    f.detectAndCompute(img, mask, kps, desc);
  }
  if (kind == DetectorKind::kOrb) {
    // ORB reports a keypoint found at pixel i of pyramid level L at i·s
    // (s = scaleFactor^L), but level L is the image resized, centre on
    // centre, to round(W / s) × round(H / s) pixels, so pixel i of the level
    // is at (i + ½)·W / round(W / s) − ½ of the image (and the same in y).
    // Without this the coarse-level keypoints are off by up to ~1.5 pixels, an
    // anisotropic scale error that does not average out in the pose.
    const auto* orb = dynamic_cast<const cv::ORB*>(&f);
    const double sf = orb ? orb->getScaleFactor() : 1.2;
    const double W = img.cols, H = img.rows;
    for (auto& k : kps) {
      if (k.octave <= 0) continue;
      const double sc = std::pow(sf, k.octave);
      const double Wl = std::max(1.0, std::round(W / sc)), Hl = std::max(1.0, std::round(H / sc));
      k.pt.x = static_cast<float>((k.pt.x / sc + 0.5) * (W / Wl) - 0.5);
      k.pt.y = static_cast<float>((k.pt.y / sc + 0.5) * (H / Hl) - 0.5);
    }
  }
}

}  // namespace detail

namespace {

// Border needed so that every keypoint of the tile core is detectable in the
// bordered region: ORB ignores edgeThreshold pixels *of each pyramid level*, so
// a coarse-level keypoint needs edgeThreshold × scale^(levels−1) full-image
// pixels around it. border_px is raised to that when smaller.
int effectiveBorder(const DetectorOptions& o) {
  int b = std::max(o.border_px, 0);
  if (o.kind == DetectorKind::kOrb) {
    const double need = detail::kOrbEdgeThreshold * std::pow(static_cast<double>(o.orb_scale), o.orb_levels - 1) + 2.0;
    b = std::max(b, static_cast<int>(std::ceil(need)));
  }
  return b;
}

}  // namespace

LandmarkTile buildTile(const ReferenceImagery& ref, int tr, int tc, const DetectorOptions& o) {
  detail::cpuOnly();
  LandmarkTile t;
  t.tr = tr;
  t.tc = tc;
  t.kind = o.kind;
  t.desc.binary = o.kind != DetectorKind::kSift;
  const TileGrid g = ref.grid();
  if (!g.contains(tr, tc)) {
    t.valid_fraction = 0.0;
    return t;
  }
  const int T = g.tile_px, b = effectiveBorder(o);
  const int r0 = tr * T, c0 = tc * T;
  const int core_rows = std::min(T, g.rows_px - r0), core_cols = std::min(T, g.cols_px - c0);
  GrayImage reg = ref.region(r0 - b, c0 - b, core_rows + 2 * b, core_cols + 2 * b);
  const cv::Mat img(reg.rows, reg.cols, CV_8UC1, reg.px.data());

  // Mask: the tile core, where the image has data (0 = no data), shrunk by 3
  // pixels so the edges of no-data areas do not make corners.
  cv::Mat valid = img > 0;
  const cv::Rect core(b, b, core_cols, core_rows);
  t.valid_fraction = static_cast<double>(cv::countNonZero(valid(core))) / static_cast<double>(core.area());
  if (t.valid_fraction == 0.0) return t;
  cv::Mat mask = cv::Mat::zeros(img.size(), CV_8UC1);
  valid(core).copyTo(mask(core));
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(7, 7)));
  mask(core) &= valid(core);

  auto f = detail::makeFeature2D(o, o.tile_features);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  detail::detectAndDescribe(*f, o.kind, img, mask, o.tile_features, kps, desc);

  // Keep keypoints inside the core (sub-pixel positions may round outside) on data.
  const GeoReference& geo = ref.georef();
  std::vector<int> keep;
  keep.reserve(kps.size());
  for (int i = 0; i < static_cast<int>(kps.size()); ++i) {
    const cv::Point2f p = kps[static_cast<std::size_t>(i)].pt;
    const float lx = p.x - static_cast<float>(b), ly = p.y - static_cast<float>(b);
    if (!(lx >= -0.5f && ly >= -0.5f && lx < static_cast<float>(core_cols) - 0.5f &&
          ly < static_cast<float>(core_rows) - 0.5f))
      continue;
    const int ix = std::clamp(static_cast<int>(std::lround(p.x)), 0, img.cols - 1);
    const int iy = std::clamp(static_cast<int>(std::lround(p.y)), 0, img.rows - 1);
    if (img.at<std::uint8_t>(iy, ix) == 0) continue;
    keep.push_back(i);
  }
  t.landmarks.reserve(keep.size());
  const int cols = desc.empty() ? 0 : desc.cols;
  const std::size_t row_bytes = desc.empty() ? 0 : static_cast<std::size_t>(desc.cols) * desc.elemSize();
  t.desc.rows = static_cast<int>(keep.size());
  t.desc.cols = cols;
  t.desc.bytes.resize(keep.size() * row_bytes);
  for (std::size_t k = 0; k < keep.size(); ++k) {
    const cv::KeyPoint& kp = kps[static_cast<std::size_t>(keep[k])];
    Landmark l;
    l.x = kp.pt.x - static_cast<float>(b) + static_cast<float>(c0);
    l.y = kp.pt.y - static_cast<float>(b) + static_cast<float>(r0);
    l.size = kp.size;
    l.angle = kp.angle;
    l.response = kp.response;
    l.octave = kp.octave;
    geo.toLatLon(l.x, l.y, l.lat_rad, l.lon_rad);
    l.h_m = geo.heightAt(l.x, l.y);
    t.landmarks.push_back(l);
    std::memcpy(t.desc.bytes.data() + k * row_bytes, desc.ptr(keep[k]), row_bytes);
  }
  return t;
}

namespace {
std::int64_t key(int tr, int tc) {
  return (static_cast<std::int64_t>(tr) << 32) | static_cast<std::int64_t>(static_cast<std::uint32_t>(tc));
}
}  // namespace

LandmarkStore::LandmarkStore(std::shared_ptr<const ReferenceImagery> ref, const DetectorOptions& o)
    : ref_(std::move(ref)), on_demand_(true), grid_(ref_->grid()), georef_(ref_->georef()), o_(o) {}

LandmarkStore::LandmarkStore(TileGrid grid, GeoReference georef, DetectorOptions o, std::vector<LandmarkTile> tiles,
                             std::shared_ptr<const ReferenceImagery> pixels)
    : ref_(std::move(pixels)), grid_(grid), georef_(std::move(georef)), o_(o) {
  for (auto& t : tiles) {
    const std::int64_t k = key(t.tr, t.tc);
    tiles_[k] = std::make_shared<const LandmarkTile>(std::move(t));
  }
}

std::shared_ptr<const LandmarkTile> LandmarkStore::tile(int tr, int tc) const {
  if (!grid_.contains(tr, tc)) return nullptr;
  const std::int64_t k = key(tr, tc);
  {
    std::lock_guard<std::mutex> lock(m_);
    auto it = tiles_.find(k);
    if (it != tiles_.end()) return it->second;
    if (!on_demand_) {
      // A database loaded whole: a tile it does not list has no landmarks.
      auto empty = std::make_shared<LandmarkTile>();
      empty->tr = tr;
      empty->tc = tc;
      empty->kind = o_.kind;
      empty->desc.binary = o_.kind != DetectorKind::kSift;
      empty->valid_fraction = 0.0;
      return tiles_.emplace(k, std::move(empty)).first->second;
    }
  }
  // Built outside the lock so other tiles stay available; buildTile is
  // deterministic, so when two threads race the first insert wins and both
  // return identical contents.
  auto built = std::make_shared<const LandmarkTile>(buildTile(*ref_, tr, tc, o_));
  std::lock_guard<std::mutex> lock(m_);
  return tiles_.emplace(k, std::move(built)).first->second;
}

std::size_t LandmarkStore::tilesBuilt() const {
  std::lock_guard<std::mutex> lock(m_);
  return tiles_.size();
}

}  // namespace magvis::vision
