#include "magvis/vision/area_fix.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "magvis/geo/wgs84.hpp"

namespace magvis::vision {

AreaFix locateByCorrelation(const GrayImage& frame, const Camera& camera, const PosePrior& prior,
                            const ReferenceImagery& reference, const AreaFixOptions& o) {
  AreaFix out;
  const GeoReference& g = reference.georef();
  const Mounting& mount = camera.mounting();
  const Mat3 C_n_c = prior.C_n_b * mount.C_b_c;
  const geo::Lla cam = geo::nedToLla(prior.C_n_b * mount.l_b_c, prior.lla);
  const Vec2 p0 = g.toPixel(prior.lla.lat_rad, prior.lla.lon_rad);
  const double agl = cam.h_m - g.heightAt(p0.x(), p0.y());
  const double gsd = g.gsdAt(p0.x(), p0.y());
  if (!(agl > 0.0) || !(gsd > 0.0) || !p0.allFinite()) {
    out.reason = "prior";
    return out;
  }
  // The footprint's box in reference pixels: the rays of the frame's corners
  // and edge midpoints meeting the ground at the prior's terrain height.
  const Intrinsics& K = camera.intrinsics();
  double xmin = HUGE_VAL, xmax = -HUGE_VAL, ymin = HUGE_VAL, ymax = -HUGE_VAL;
  Vec2 centre = Vec2::Zero();  // the footprint's centre from the camera's nadir [m, N, E]
  for (const double u : {0.0, 0.5, 1.0})
    for (const double v : {0.0, 0.5, 1.0}) {
      const Vec3 r = C_n_c * camera.ray(Vec2(u * (K.width - 1), v * (K.height - 1)));
      if (!(r.z() > 0.05)) {
        out.reason = "prior";
        return out;
      }
      centre += r.head<2>() * (agl / r.z() / 9.0);
      const geo::Lla q = geo::nedToLla(r * (agl / r.z()), cam);
      const Vec2 px = g.toPixel(q.lat_rad, q.lon_rad);
      xmin = std::min(xmin, px.x()), xmax = std::max(xmax, px.x());
      ymin = std::min(ymin, px.y()), ymax = std::max(ymax, px.y());
    }
  if (!std::isfinite(xmin + xmax + ymin + ymax)) {
    out.reason = "prior";
    return out;
  }
  const int k = std::max(1, static_cast<int>(std::ceil(std::max(xmax - xmin, ymax - ymin) / o.max_ortho_px)));
  out.step_px = k;
  const Eigen::SelfAdjointEigenSolver<Mat2> es(prior.cov_ned_m2.topLeftCorner<2, 2>());
  const double radius_m = o.window_sigma * std::sqrt(std::max(es.eigenvalues().maxCoeff(), 0.0)) + o.window_margin_m;
  if (!(radius_m <= o.max_window_m)) {
    out.reason = "prior";
    return out;
  }
  const int blocks = static_cast<int>(std::ceil(radius_m / (gsd * k)));  // search radius [blocks]
  const int x0 = static_cast<int>(std::floor(xmin)), y0 = static_cast<int>(std::floor(ymin));
  const int cols = static_cast<int>(std::floor((xmax - x0) / k)) + 1,
            rows = static_cast<int>(std::floor((ymax - y0) / k)) + 1;
  // The ortho frame sampled S × S times per block (S = 1 for k = 1, else 2,
  // at the centres of the block's quarters), then averaged per block: near
  // the box filter the window gets (texture finer than a block aliases
  // alike in both). Each sample's frame pixel comes from the exact mapping
  // (ground point at the terrain height → prior camera → distortion) at
  // nodes every kNode samples, interpolated bilinearly between them (the
  // mapping is smooth: the DEM's samples are tens of metres apart).
  constexpr int kNode = 8;
  const int S = std::min(k, 2);
  const double q = static_cast<double>(k) / S;  // reference pixels per sample
  const int R = rows * S, C = cols * S;
  const int nr = R / kNode + 2, nc = C / kNode + 2;
  std::vector<Vec2> node(static_cast<std::size_t>(nr) * static_cast<std::size_t>(nc));
  std::vector<std::uint8_t> node_ok(node.size(), 0);
  const Mat3 C_c_n = C_n_c.transpose();
  for (int i = 0; i < nr; ++i)
    for (int j = 0; j < nc; ++j) {
      const double x = x0 + (j * kNode + 0.5) * q - 0.5, y = y0 + (i * kNode + 0.5) * q - 0.5;
      double lat = 0.0, lon = 0.0;
      g.toLatLon(x, y, lat, lon);
      const Vec3 d = geo::llaToNed(geo::Lla{lat, lon, g.heightAt(x, y)}, cam);
      Vec2 uv;
      const std::size_t n = static_cast<std::size_t>(i) * static_cast<std::size_t>(nc) + static_cast<std::size_t>(j);
      if (camera.project(C_c_n * d, uv) && uv.allFinite()) {
        node[n] = uv;
        node_ok[n] = 1;
      }
    }
  cv::Mat ortho_full(R, C, CV_8U, cv::Scalar(0)), valid_full(R, C, CV_8U, cv::Scalar(0));
  for (int y = 0; y < R; ++y) {
    const int i = y / kNode;
    const double ty = static_cast<double>(y - i * kNode) / kNode;
    auto* orow = ortho_full.ptr<std::uint8_t>(y);
    auto* vrow = valid_full.ptr<std::uint8_t>(y);
    for (int x = 0; x < C; ++x) {
      const int j = x / kNode;
      const double tx = static_cast<double>(x - j * kNode) / kNode;
      const std::size_t n00 = static_cast<std::size_t>(i) * static_cast<std::size_t>(nc) + static_cast<std::size_t>(j);
      const std::size_t n10 = n00 + static_cast<std::size_t>(nc);
      if (!(node_ok[n00] && node_ok[n00 + 1] && node_ok[n10] && node_ok[n10 + 1])) continue;
      const Vec2 uv = (node[n00] * (1 - tx) + node[n00 + 1] * tx) * (1 - ty) +
                      (node[n10] * (1 - tx) + node[n10 + 1] * tx) * ty;
      if (!(uv.x() >= 0.0 && uv.y() >= 0.0 && uv.x() <= frame.cols - 1.0 && uv.y() <= frame.rows - 1.0)) continue;
      const int c0 = std::min(static_cast<int>(uv.x()), frame.cols - 2),
                r0 = std::min(static_cast<int>(uv.y()), frame.rows - 2);
      const double a = uv.x() - c0, b = uv.y() - r0;
      const double v = (1 - a) * (1 - b) * frame.at(r0, c0) + a * (1 - b) * frame.at(r0, c0 + 1) +
                       (1 - a) * b * frame.at(r0 + 1, c0) + a * b * frame.at(r0 + 1, c0 + 1);
      orow[x] = static_cast<std::uint8_t>(std::lround(v));
      vrow[x] = 255;
    }
  }
  GrayImage ortho(rows, cols), valid(rows, cols);
  std::size_t inside = 0;
  {
    cv::Mat o_dst(rows, cols, CV_8U, ortho.px.data()), v_dst;
    if (S == 1) {
      ortho_full.copyTo(o_dst);
      v_dst = valid_full;
    } else {
      cv::resize(ortho_full, o_dst, cv::Size(cols, rows), 0.0, 0.0, cv::INTER_AREA);
      cv::resize(valid_full, v_dst, cv::Size(cols, rows), 0.0, 0.0, cv::INTER_AREA);
    }
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j)
        if (v_dst.at<std::uint8_t>(i, j) == 255) {  // every pixel of the block inside the frame
          valid.at(i, j) = 1;
          ++inside;
        }
  }
  if (static_cast<double>(inside) < o.min_valid * rows * cols) {
    out.reason = "footprint";
    return out;
  }
  // The window: the ortho frame's box grown by the search radius, averaged over k × k blocks.
  const int wr = rows + 2 * blocks, wc = cols + 2 * blocks;
  const auto t_read = std::chrono::steady_clock::now();
  const GrayImage full = reference.region(y0 - blocks * k, x0 - blocks * k, wr * k, wc * k);
  out.reference_read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_read).count();
  GrayImage window(wr, wc);
  if (k == 1) {
    window = full;
  } else {
    const cv::Mat src(full.rows, full.cols, CV_8U, const_cast<std::uint8_t*>(full.px.data()));
    cv::Mat dst(wr, wc, CV_8U, window.px.data());
    cv::resize(src, dst, cv::Size(wc, wr), 0.0, 0.0, cv::INTER_AREA);
  }
  out.correlation = correlateOrientation(window, ortho, o.correlation, &valid);
  if (!out.correlation.found) {
    out.reason = out.correlation.reason;
    return out;
  }
  // δ in reference pixels, and the aircraft moved by it on the ground.
  const Vec2 delta = (out.correlation.offset_px - Vec2(blocks, blocks)) * k;
  double la = 0.0, lo = 0.0, lb = 0.0, lob = 0.0, lc = 0.0, loc = 0.0;
  g.toLatLon(p0.x(), p0.y(), la, lo);
  g.toLatLon(p0.x() + 1.0, p0.y(), lb, lob);
  g.toLatLon(p0.x(), p0.y() + 1.0, lc, loc);
  const geo::Lla at0{la, lo, prior.lla.h_m};
  Mat2 J;  // N, E per reference pixel (x, y)
  J.col(0) = geo::llaToNed(geo::Lla{lb, lob, prior.lla.h_m}, at0).head<2>();
  J.col(1) = geo::llaToNed(geo::Lla{lc, loc, prior.lla.h_m}, at0).head<2>();
  // The fix: the prior moved by J δ (so that a georeference's own pixel
  // round-trip error does not enter).
  out.shift_m = J * delta;
  const geo::Lla fixed = geo::nedToLla(Vec3(out.shift_m.x(), out.shift_m.y(), 0.0), prior.lla);
  const double tilt2 = 0.5 * (prior.cov_tilt_rad2(0, 0) + prior.cov_tilt_rad2(1, 1));
  const Mat2 cov_px = out.correlation.cov_px2 + Mat2::Identity() * (o.resampling_sigma_px * o.resampling_sigma_px);
  // A height error δh scales the ortho frame about the nadir by δh / agl,
  // which the correlator sees as the footprint's centre moved by centre δh / agl.
  const Vec2 J_h = centre / agl;
  const double var_h = std::max(prior.cov_ned_m2(2, 2), 0.0) + o.terrain_sigma_m * o.terrain_sigma_m;
  const Mat2 cov = J * (cov_px * (k * k)) * J.transpose() + J_h * J_h.transpose() * var_h +
                   Mat2::Identity() * (agl * agl * tilt2 + o.georef_sigma_m * o.georef_sigma_m);
  out.fix.lat_rad = fixed.lat_rad;
  out.fix.lon_rad = fixed.lon_rad;
  out.fix.h_m = prior.lla.h_m;
  out.fix.has_height = false;
  out.fix.cov_ned_m2 = Mat3::Identity() * 1e6;
  out.fix.cov_ned_m2.topLeftCorner<2, 2>() = cov;
  out.found = true;
  return out;
}

}  // namespace magvis::vision
