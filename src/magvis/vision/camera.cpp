#include "magvis/vision/camera.hpp"

#include <cpl_error.h>
#include <cpl_minixml.h>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"

namespace magvis::vision {

Mat3 Intrinsics::K() const {
  Mat3 k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

double Intrinsics::hfov_rad() const { return 2.0 * std::atan2(0.5 * width, fx); }

Intrinsics pinhole(int width, int height, double hfov_deg) {
  Intrinsics k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = 0.5 * width / std::tan(0.5 * hfov_deg * constants::kDegToRad);
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  return k;
}

namespace {

// The calibration file's fields before they are checked: OpenCV's layout
// (cv::FileStorage), read by yaml-cpp (YAML and JSON) or GDAL's XML parser
// (XML) rather than by OpenCV 4.6, whose parsers loop forever on some input
// (found by fuzz_calibration: a NUL byte, a misplaced ':').
struct RawMatrix {
  long long rows = 0, cols = 0;
  std::vector<double> data;
};
struct RawCalibration {
  std::optional<long long> width, height;
  std::optional<RawMatrix> K, D;
};

constexpr long long kMaxMatrixValues = 64;  // a 3×3 camera matrix, at most 14 distortion terms

std::string trim(const std::string& t) {
  const auto b = t.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return t.substr(b, t.find_last_not_of(" \t\r\n") - b + 1);
}

// A whole number, or kNotWhole.
constexpr long long kNotWhole = std::numeric_limits<long long>::min();
long long wholeNumber(const std::string& text) {
  const std::string t = trim(text);
  long long v = 0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size()) return kNotWhole;
  return v;
}

std::optional<double> realNumber(const std::string& text) {
  const std::string t = trim(text);
  if (t.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size()) return std::nullopt;
  return v;
}

// rows × cols declared, checked before the values are read.
Result<void> checkDeclaredSize(long long rows, long long cols, const std::string& path, const char* key) {
  if (rows < 0 || cols < 0 || static_cast<double>(rows) * static_cast<double>(cols) > kMaxMatrixValues)
    return Error{path + ": field '" + key + "' declares rows " + std::to_string(rows) + ", cols " +
                 std::to_string(cols) + " (whole numbers, at most 64 values)"};
  return {};
}

Result<void> checkValueCount(const RawMatrix& m, const std::string& path, const char* key) {
  if (static_cast<long long>(m.data.size()) != m.rows * m.cols)
    return Error{path + ": field '" + key + "' declares " + std::to_string(m.rows) + "x" + std::to_string(m.cols) +
                 " but holds " + std::to_string(m.data.size()) + " values"};
  return {};
}

// ---- YAML and JSON (yaml-cpp) ----

Result<RawMatrix> yamlMatrix(const YAML::Node& n, const std::string& path, const char* key) {
  RawMatrix m;
  const auto scalars = [&](const YAML::Node& seq) -> Result<void> {
    if (!seq.IsSequence() || static_cast<long long>(seq.size()) > kMaxMatrixValues)
      return Error{path + ": field '" + std::string(key) + "': data must be a list of at most 64 numbers"};
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const auto v = seq[i].IsScalar() ? realNumber(seq[i].Scalar()) : std::nullopt;
      if (!v) return Error{path + ": field '" + std::string(key) + "' value " + std::to_string(i) + " is not a number"};
      m.data.push_back(*v);
    }
    return {};
  };
  if (n.IsSequence()) {  // a plain list: a column of values
    if (auto r = scalars(n); !r) return r.error();
    m.rows = static_cast<long long>(m.data.size());
    m.cols = 1;
    return m;
  }
  if (!n.IsMap()) return Error{path + ": field '" + std::string(key) + "' is not a matrix (rows, cols, data)"};
  const YAML::Node r = n["rows"], c = n["cols"];
  const long long rows = r && r.IsScalar() ? wholeNumber(r.Scalar()) : kNotWhole;
  const long long cols = c && c.IsScalar() ? wholeNumber(c.Scalar()) : kNotWhole;
  if (rows == kNotWhole || cols == kNotWhole) {
    const auto text = [](const YAML::Node& v) { return v && v.IsScalar() ? "'" + v.Scalar() + "'" : std::string("?"); };
    return Error{path + ": field '" + std::string(key) + "' declares rows " + text(r) + ", cols " + text(c) +
                 " (whole numbers, at most 64 values)"};
  }
  if (auto e = checkDeclaredSize(rows, cols, path, key); !e) return e.error();
  m.rows = rows;
  m.cols = cols;
  const YAML::Node d = n["data"];
  if (!d) return Error{path + ": field '" + std::string(key) + "' has no data"};
  if (auto e = scalars(d); !e) return e.error();
  if (auto e = checkValueCount(m, path, key); !e) return e.error();
  return m;
}

Result<RawCalibration> readYamlCalibration(const std::string& path, std::string text) {
  // OpenCV starts its YAML with "%YAML:1.0", not a YAML directive: the line is
  // blanked (line numbers stay).
  if (text.rfind("%YAML", 0) == 0) text.replace(0, std::min(text.find('\n'), text.size()), "");
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Error{path + ": not an OpenCV calibration file (" + e.what() + ")"};
  }
  if (!root.IsMap())
    return Error{path + ": not an OpenCV calibration file (the document is not a mapping of image_width, ...)"};
  RawCalibration c;
  try {
    for (const auto& [key, out] : {std::pair<const char*, std::optional<long long>*>{"image_width", &c.width},
                                   std::pair<const char*, std::optional<long long>*>{"image_height", &c.height}}) {
      const YAML::Node n = root[key];
      if (!n) continue;
      const long long v = n.IsScalar() ? wholeNumber(n.Scalar()) : kNotWhole;
      *out = v != kNotWhole ? v : -1;
    }
    for (const auto& [key, out] :
         {std::pair<const char*, std::optional<RawMatrix>*>{"camera_matrix", &c.K},
          std::pair<const char*, std::optional<RawMatrix>*>{"distortion_coefficients", &c.D}}) {
      const YAML::Node n = root[key];
      if (!n) continue;
      auto m = yamlMatrix(n, path, key);
      if (!m) return m.error();
      *out = std::move(*m);
    }
  } catch (const YAML::Exception& e) {
    return Error{path + ": not an OpenCV calibration file (" + e.what() + ")"};
  }
  return c;
}

// ---- XML (GDAL's CPL XML parser) ----

Result<RawCalibration> readXmlCalibration(const std::string& path, const std::string& text) {
  std::unique_ptr<CPLXMLNode, void (*)(CPLXMLNode*)> doc(CPLParseXMLString(text.c_str()), CPLDestroyXMLNode);
  CPLErrorReset();
  const CPLXMLNode* storage = doc ? CPLSearchXMLNode(doc.get(), "=opencv_storage") : nullptr;
  if (!storage) return Error{path + ": not an OpenCV calibration file (no <opencv_storage> element)"};
  RawCalibration c;
  for (const auto& [key, out] : {std::pair<const char*, std::optional<long long>*>{"image_width", &c.width},
                                 std::pair<const char*, std::optional<long long>*>{"image_height", &c.height}}) {
    const char* v = CPLGetXMLValue(storage, key, nullptr);
    if (!v) continue;
    const long long n = wholeNumber(v);
    *out = n != kNotWhole ? n : -1;
  }
  for (const auto& [key, out] : {std::pair<const char*, std::optional<RawMatrix>*>{"camera_matrix", &c.K},
                                 std::pair<const char*, std::optional<RawMatrix>*>{"distortion_coefficients", &c.D}}) {
    const CPLXMLNode* n = CPLGetXMLNode(storage, key);
    if (!n) continue;
    const char* r = CPLGetXMLValue(n, "rows", nullptr);
    const char* cl = CPLGetXMLValue(n, "cols", nullptr);
    const long long rows = r ? wholeNumber(r) : kNotWhole;
    const long long cols = cl ? wholeNumber(cl) : kNotWhole;
    if (rows == kNotWhole || cols == kNotWhole)
      return Error{path + ": field '" + std::string(key) + "' declares rows '" + (r ? r : "?") + "', cols '" +
                   (cl ? cl : "?") + "' (whole numbers, at most 64 values)"};
    if (auto e = checkDeclaredSize(rows, cols, path, key); !e) return e.error();
    RawMatrix m;
    m.rows = rows;
    m.cols = cols;
    std::istringstream values(CPLGetXMLValue(n, "data", ""));
    std::string word;
    while (values >> word) {
      const auto v = realNumber(word);
      if (!v || static_cast<long long>(m.data.size()) >= kMaxMatrixValues)
        return Error{path + ": field '" + std::string(key) + "' data: '" + word.substr(0, 40) +
                     "' is not a number, or more than 64 values"};
      m.data.push_back(*v);
    }
    if (auto e = checkValueCount(m, path, key); !e) return e.error();
    *out = std::move(m);
  }
  return c;
}

// A calibration file is a small text file: at most 1 MiB, no control
// characters but tab, line feed and carriage return.
Result<std::string> readCalibrationText(const std::string& path) {
  constexpr std::size_t kMaxBytes = 1 << 20;
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open the camera calibration file"};
  std::string text;
  text.resize(kMaxBytes + 1);
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxBytes)
    return Error{path + ": more than 1 MiB is not a camera calibration file (a small text file)"};
  std::size_t line = 1, column = 1;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", c);
      return Error{path + ":" + std::to_string(line) + ":" + std::to_string(column) + ": control byte " + hex +
                   " in the camera calibration file (a text file: YAML, XML or JSON)"};
    }
    if (c == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return text;
}

}  // namespace

Result<Intrinsics> readCalibration(const std::string& path) {
  auto text = readCalibrationText(path);
  if (!text) return text.error();
  const std::size_t first = text->find_first_not_of(" \t\r\n");
  auto raw = first != std::string::npos && (*text)[first] == '<' ? readXmlCalibration(path, *text)
                                                                 : readYamlCalibration(path, *text);
  if (!raw) return raw.error();
  Intrinsics k;
  for (const auto& [key, v] : {std::pair<const char*, const std::optional<long long>&>{"image_width", raw->width},
                               std::pair<const char*, const std::optional<long long>&>{"image_height", raw->height}}) {
    if (!v) return Error{path + ": missing field '" + key + "'"};
    if (*v <= 0 || *v > 1000000) return Error{path + ": field '" + key + "' must be a positive integer"};
  }
  k.width = static_cast<int>(*raw->width);
  k.height = static_cast<int>(*raw->height);
  if (!raw->K) return Error{path + ": missing field 'camera_matrix'"};
  if (!raw->D) return Error{path + ": missing field 'distortion_coefficients'"};
  const RawMatrix& K = *raw->K;
  if (K.rows != 3 || K.cols != 3)
    return Error{path + ": camera_matrix must be 3x3, not " + std::to_string(K.rows) + "x" + std::to_string(K.cols)};
  const std::vector<double>& d = raw->D->data;
  const int nd = static_cast<int>(d.size());
  if (nd < 4)
    return Error{path + ": distortion_coefficients needs at least 4 values (k1 k2 p1 p2), has " + std::to_string(nd)};
  for (int i = 5; i < nd; ++i)
    if (d[static_cast<std::size_t>(i)] != 0.0)
      return Error{path + ": distortion_coefficients[" + std::to_string(i) +
                   "] = " + std::to_string(d[static_cast<std::size_t>(i)]) +
                   ": only k1 k2 p1 p2 k3 are supported (the rational and thin-prism terms must be 0)"};
  for (int i = 0; i < std::min(nd, 5); ++i) k.dist[static_cast<std::size_t>(i)] = d[static_cast<std::size_t>(i)];
  const auto at = [&](int r, int c) { return K.data[static_cast<std::size_t>(r * 3 + c)]; };
  k.fx = at(0, 0);
  k.fy = at(1, 1);
  k.cx = at(0, 2);
  k.cy = at(1, 2);
  if (!(k.fx > 0.0) || !(k.fy > 0.0) || !std::isfinite(k.fx) || !std::isfinite(k.fy) || !std::isfinite(k.cx) ||
      !std::isfinite(k.cy))
    return Error{path + ": camera_matrix has fx = " + std::to_string(k.fx) + ", fy = " + std::to_string(k.fy) +
                 " (must be positive and finite)"};
  if (at(0, 1) != 0.0)
    return Error{path + ": camera_matrix has a skew term " + std::to_string(at(0, 1)) + " (not supported)"};
  for (int i = 0; i < std::min(nd, 5); ++i)
    if (!std::isfinite(k.dist[static_cast<std::size_t>(i)]))
      return Error{path + ": distortion_coefficients[" + std::to_string(i) + "] is not finite"};
  return k;
}

Result<void> writeCalibration(const std::string& path, const Intrinsics& k) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) return Error{path + ": cannot write the camera calibration file"};
    fs << "image_width" << k.width << "image_height" << k.height;
    const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
    const cv::Mat D = (cv::Mat_<double>(1, 5) << k.dist[0], k.dist[1], k.dist[2], k.dist[3], k.dist[4]);
    fs << "camera_matrix" << K << "distortion_coefficients" << D;
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot write the camera calibration file (" + e.msg + ")"};
  }
  return {};
}

Mounting downwardMount(const Vec3& lever_arm_b_m, double roll_deg, double pitch_deg, double yaw_deg) {
  Mat3 nominal;                           // columns: camera x, y, z in body axes
  nominal.col(0) = Vec3(0.0, 1.0, 0.0);   // image right = body right
  nominal.col(1) = Vec3(-1.0, 0.0, 0.0);  // image down = aft
  nominal.col(2) = Vec3(0.0, 0.0, 1.0);   // optical axis = down
  Mounting m;
  m.C_b_c = geo::eulerToDcm(roll_deg * constants::kDegToRad, pitch_deg * constants::kDegToRad,
                            yaw_deg * constants::kDegToRad) *
            nominal;
  m.l_b_c = lever_arm_b_m;
  return m;
}

namespace {
// Normalised undistorted (x, y) -> distorted normalised coordinates.
Vec2 distort(const std::array<double, 5>& d, double x, double y) {
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  return {x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x),
          y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y};
}
}  // namespace

bool Camera::project(const Vec3& X_c, Vec2& uv) const {
  if (!(X_c.z() > 0.0)) return false;
  const Vec2 p = distort(k_.dist, X_c.x() / X_c.z(), X_c.y() / X_c.z());
  uv = Vec2(k_.fx * p.x() + k_.cx, k_.fy * p.y() + k_.cy);
  return true;
}

Vec2 Camera::undistort(const Vec2& uv) const {
  const Vec2 pd((uv.x() - k_.cx) / k_.fx, (uv.y() - k_.cy) / k_.fy);
  // Fixed point x = pd − (distort(x) − x), then Newton-like refinement; the
  // distortion of real lenses inside the image converges in a few steps.
  Vec2 p = pd;
  for (int i = 0; i < 20; ++i) {
    const Vec2 e = distort(k_.dist, p.x(), p.y()) - pd;
    if (e.norm() < 1e-12) break;
    // Numerical Jacobian of distort at p.
    const double h = 1e-7;
    Mat2 J;
    J.col(0) = (distort(k_.dist, p.x() + h, p.y()) - distort(k_.dist, p.x() - h, p.y())) / (2.0 * h);
    J.col(1) = (distort(k_.dist, p.x(), p.y() + h) - distort(k_.dist, p.x(), p.y() - h)) / (2.0 * h);
    p -= J.partialPivLu().solve(e);
  }
  return p;
}

Vec3 Camera::ray(const Vec2& uv) const {
  const Vec2 p = undistort(uv);
  return Vec3(p.x(), p.y(), 1.0).normalized();
}

}  // namespace magvis::vision
