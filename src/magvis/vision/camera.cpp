#include "magvis/vision/camera.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>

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
// An opencv-matrix node's declared rows × cols, checked before OpenCV
// allocates them (it trusts the file: "rows: 2147483647" asks for gigabytes).
// A node that is not a map (a plain sequence) is sized by its content.
Result<void> checkMatrixSize(const cv::FileNode& n, const std::string& path, const char* key) {
  constexpr double kMaxValues = 64;  // a 3×3 camera matrix, at most 14 distortion terms
  if (!n.isMap()) return {};
  const cv::FileNode r = n["rows"], c = n["cols"];
  const auto text = [](const cv::FileNode& v) {
    return v.isInt() ? std::to_string(static_cast<int>(v)) : std::string(v.isString() ? "'" + v.string() + "'" : "?");
  };
  if (!r.isInt() || !c.isInt() || static_cast<int>(r) < 0 || static_cast<int>(c) < 0 ||
      static_cast<double>(static_cast<int>(r)) * static_cast<int>(c) > kMaxValues)
    return Error{path + ": field '" + key + "' declares rows " + text(r) + ", cols " + text(c) +
                 " (whole numbers, at most 64 values)"};
  return {};
}
Result<Intrinsics> readOpenCvCalibration(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) return Error{path + ": cannot open the camera calibration file"};
  } catch (const cv::Exception& e) {
    return Error{path + ": not an OpenCV calibration file (" + e.msg + ")"};
  } catch (const std::exception& e) {  // OpenCV 4.6's YAML parser lets std::length_error out on some input
    return Error{path + ": not an OpenCV calibration file (OpenCV's parser failed: " + e.what() + ")"};
  }
  Intrinsics k;
  auto need = [&](const char* key) -> Result<cv::FileNode> {
    cv::FileNode n = fs[key];
    if (n.empty()) return Error{path + ": missing field '" + key + "'"};
    return n;
  };
  for (const char* key : {"image_width", "image_height"}) {
    auto n = need(key);
    if (!n) return n.error();
    if (!n->isInt() || static_cast<int>(*n) <= 0)
      return Error{path + ": field '" + key + "' must be a positive integer"};
  }
  k.width = static_cast<int>(fs["image_width"]);
  k.height = static_cast<int>(fs["image_height"]);
  cv::Mat K, D;
  try {
    auto nk = need("camera_matrix");
    if (!nk) return nk.error();
    if (auto r = checkMatrixSize(*nk, path, "camera_matrix"); !r) return r.error();
    *nk >> K;
    auto nd = need("distortion_coefficients");
    if (!nd) return nd.error();
    if (auto r = checkMatrixSize(*nd, path, "distortion_coefficients"); !r) return r.error();
    *nd >> D;
  } catch (const cv::Exception& e) {
    return Error{path + ": camera_matrix or distortion_coefficients is not a matrix (" + e.msg + ")"};
  }
  if (K.rows != 3 || K.cols != 3)
    return Error{path + ": camera_matrix must be 3x3, not " + std::to_string(K.rows) + "x" + std::to_string(K.cols)};
  K.convertTo(K, CV_64F);
  D.convertTo(D, CV_64F);
  const int nd = static_cast<int>(D.total());
  if (nd < 4)
    return Error{path + ": distortion_coefficients needs at least 4 values (k1 k2 p1 p2), has " + std::to_string(nd)};
  const double* d = D.ptr<double>();
  for (int i = 5; i < nd; ++i)
    if (d[i] != 0.0)
      return Error{path + ": distortion_coefficients[" + std::to_string(i) + "] = " + std::to_string(d[i]) +
                   ": only k1 k2 p1 p2 k3 are supported (the rational and thin-prism terms must be 0)"};
  for (int i = 0; i < std::min(nd, 5); ++i) k.dist[static_cast<std::size_t>(i)] = d[i];
  k.fx = K.at<double>(0, 0);
  k.fy = K.at<double>(1, 1);
  k.cx = K.at<double>(0, 2);
  k.cy = K.at<double>(1, 2);
  if (!(k.fx > 0.0) || !(k.fy > 0.0) || !std::isfinite(k.cx) || !std::isfinite(k.cy))
    return Error{path + ": camera_matrix has fx = " + std::to_string(k.fx) + ", fy = " + std::to_string(k.fy) +
                 " (must be positive and finite)"};
  if (K.at<double>(0, 1) != 0.0)
    return Error{path + ": camera_matrix has a skew term " + std::to_string(K.at<double>(0, 1)) + " (not supported)"};
  return k;
}
}  // namespace

namespace {
// A calibration file is a small text file. OpenCV 4.6's YAML parser loops
// forever on a NUL byte (found by fuzzing), so the file's bytes are checked
// first: at most 1 MiB, no control characters but tab, line feed and
// carriage return.
Result<void> checkCalibrationText(const std::string& path) {
  constexpr std::uintmax_t kMaxBytes = 1 << 20;
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open the camera calibration file"};
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.size() > kMaxBytes)
    return Error{path + ": " + std::to_string(text.size()) +
                 " bytes is not a camera calibration file (at most 1 MiB of text)"};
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
  return {};
}
}  // namespace

Result<Intrinsics> readCalibration(const std::string& path) {
  if (auto r = checkCalibrationText(path); !r) return r.error();
  // OpenCV throws from any node access on a file of the wrong shape (a root
  // that is a scalar or a sequence: "isMap()" asserted by operator[]).
  try {
    return readOpenCvCalibration(path);
  } catch (const cv::Exception& e) {
    return Error{path + ": not an OpenCV calibration file (" + e.msg + ")"};
  }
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
