#include "magvis/vision/correlator.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "magvis/core/constants.hpp"

namespace magvis::vision {

namespace {

// The doubled-angle gradient field of an image (2 channels, float). With a
// validity mask the invalid pixels are filled with the valid ones' mean for
// the blur and the gradients, and the field is zero within the stencils'
// reach of them (`used` receives 1 where the field is kept).
cv::Mat orientationField(const GrayImage& img, const CorrelationOptions& o, const GrayImage* valid = nullptr,
                         cv::Mat* used = nullptr) {
  const cv::Mat u8(img.rows, img.cols, CV_8U, const_cast<std::uint8_t*>(img.px.data()));
  cv::Mat f;
  u8.convertTo(f, CV_32F);
  cv::Mat keep;
  if (valid) {
    const cv::Mat v8(valid->rows, valid->cols, CV_8U, const_cast<std::uint8_t*>(valid->px.data()));
    const cv::Mat ok = v8 > 0;
    f.setTo(cv::mean(f, ok)[0], ~ok);
    const int reach = 2 + static_cast<int>(std::ceil(3.0 * std::max(0.0, o.blur_sigma_px)));
    cv::erode(ok, keep, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * reach + 1, 2 * reach + 1)),
              cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(255));
  }
  if (o.blur_sigma_px > 0.0)
    cv::GaussianBlur(f, f, cv::Size(0, 0), o.blur_sigma_px, o.blur_sigma_px, cv::BORDER_REFLECT);
  cv::Mat gx, gy;
  cv::Sobel(f, gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REFLECT);  // grey levels per pixel
  cv::Sobel(f, gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REFLECT);
  cv::Mat z(img.rows, img.cols, CV_32FC2);
  const auto eps = static_cast<float>(o.epsilon);
  for (int r = 0; r < img.rows; ++r) {
    const float* x = gx.ptr<float>(r);
    const float* y = gy.ptr<float>(r);
    auto* out = z.ptr<cv::Vec2f>(r);
    for (int c = 0; c < img.cols; ++c) {
      const float m = std::sqrt(x[c] * x[c] + y[c] * y[c]);
      const float w = 1.0f / (m + eps);
      out[c] = cv::Vec2f((x[c] * x[c] - y[c] * y[c]) * w, 2.0f * x[c] * y[c] * w);
    }
  }
  if (valid) {
    z.setTo(cv::Scalar(0.0f, 0.0f), ~keep);
    if (used) keep.convertTo(*used, CV_32F, 1.0 / 255.0);
  } else if (used) {
    *used = cv::Mat::ones(img.rows, img.cols, CV_32F);
  }
  return z;
}

}  // namespace

CorrelationResult correlateOrientation(const GrayImage& window, const GrayImage& frame, const CorrelationOptions& o,
                                       const GrayImage* frame_valid) {
  CorrelationResult out;
  if (frame.rows < 8 || frame.cols < 8 || frame.rows > window.rows || frame.cols > window.cols ||
      window.px.size() != static_cast<std::size_t>(window.rows) * static_cast<std::size_t>(window.cols) ||
      frame.px.size() != static_cast<std::size_t>(frame.rows) * static_cast<std::size_t>(frame.cols) ||
      (frame_valid && (frame_valid->rows != frame.rows || frame_valid->cols != frame.cols ||
                       frame_valid->px.size() != frame.px.size()))) {
    out.reason = "size";
    return out;
  }
  cv::Mat used;
  const cv::Mat zw = orientationField(window, o), zf = orientationField(frame, o, frame_valid, &used);
  const double used_px = cv::sum(used)[0];
  if (used_px < 64.0) {
    out.reason = "size";
    return out;
  }
  // Zero-padded to one DFT size at least the window's: for the offsets
  // searched the frame never wraps.
  const int R = cv::getOptimalDFTSize(window.rows), C = cv::getOptimalDFTSize(window.cols);
  cv::Mat pw = cv::Mat::zeros(R, C, CV_32FC2), pf = cv::Mat::zeros(R, C, CV_32FC2);
  zw.copyTo(pw(cv::Rect(0, 0, window.cols, window.rows)));
  zf.copyTo(pf(cv::Rect(0, 0, frame.cols, frame.rows)));
  cv::Mat Fw, Ff, X, x;
  cv::dft(pw, Fw, cv::DFT_COMPLEX_OUTPUT);
  cv::dft(pf, Ff, cv::DFT_COMPLEX_OUTPUT);
  cv::mulSpectrums(Fw, Ff, X, 0, /*conjB=*/true);
  cv::idft(X, x, cv::DFT_SCALE | cv::DFT_COMPLEX_OUTPUT);
  // The window's energy under the frame's used pixels at each offset: the
  // correlation of |z_w|² with that mask, by the same transforms.
  cv::Mat ew = cv::Mat::zeros(R, C, CV_32F), em = cv::Mat::zeros(R, C, CV_32F);
  double frame_energy = 0.0;
  for (int r = 0; r < window.rows; ++r)
    for (int c = 0; c < window.cols; ++c) {
      const cv::Vec2f v = zw.at<cv::Vec2f>(r, c);
      ew.at<float>(r, c) = v[0] * v[0] + v[1] * v[1];
    }
  for (int r = 0; r < frame.rows; ++r)
    for (int c = 0; c < frame.cols; ++c) {
      const cv::Vec2f v = zf.at<cv::Vec2f>(r, c);
      frame_energy += static_cast<double>(v[0]) * v[0] + static_cast<double>(v[1]) * v[1];
      em.at<float>(r, c) = used.at<float>(r, c);
    }
  cv::Mat Ew, Em, Xe, energy;
  cv::dft(ew, Ew, cv::DFT_COMPLEX_OUTPUT);
  cv::dft(em, Em, cv::DFT_COMPLEX_OUTPUT);
  cv::mulSpectrums(Ew, Em, Xe, 0, /*conjB=*/true);
  cv::idft(Xe, energy, cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  const int nr = window.rows - frame.rows + 1, nc = window.cols - frame.cols + 1;
  cv::Mat s(nr, nc, CV_64F);
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < nc; ++c) {
      const double d = std::sqrt(std::max(static_cast<double>(energy.at<float>(r, c)), 0.0) * frame_energy);
      s.at<double>(r, c) = d > 0.0 ? x.at<cv::Vec2f>(r, c)[0] / d : 0.0;
    }
  cv::Point best;
  double peak = 0.0;
  cv::minMaxLoc(s, nullptr, &peak, nullptr, &best);
  out.peak = peak;
  // The sidelobe: every score outside the exclusion box. The second peak:
  // the highest local maximum other than the peak, outside its 3 × 3
  // neighbourhood: also inside the box, where texture periodic at a few
  // pixels (crop rows near the sample distance) puts its next peaks.
  const int ex = std::max(1, o.exclusion_px);
  double sum = 0.0, sum2 = 0.0, second = -1.0;
  std::size_t n = 0;
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < nc; ++c) {
      const double v = s.at<double>(r, c);
      if (std::max(std::abs(r - best.y), std::abs(c - best.x)) >= 2 && v > second && r > 0 && c > 0 && r < nr - 1 &&
          c < nc - 1) {
        bool local = true;
        for (int dr = -1; dr <= 1 && local; ++dr)
          for (int dc = -1; dc <= 1; ++dc)
            if ((dr || dc) && s.at<double>(r + dr, c + dc) > v) {
              local = false;
              break;
            }
        if (local) second = v;
      }
      if (std::abs(r - best.y) <= ex && std::abs(c - best.x) <= ex) continue;
      sum += v;
      sum2 += v * v;
      ++n;
    }
  if (n < 2) {
    out.reason = "size";
    return out;
  }
  const double mean = sum / static_cast<double>(n);
  const double sd = std::sqrt(std::max(sum2 / static_cast<double>(n) - mean * mean, 0.0));
  out.psr = sd > 0.0 ? (peak - mean) / sd : 0.0;
  out.second_ratio = peak > 0.0 ? second / peak : 1.0;
  if (best.x == 0 || best.y == 0 || best.x == nc - 1 || best.y == nr - 1) {
    out.reason = "edge";
    return out;
  }
  // A high peak with another as high is repeated texture; a low peak, or
  // one that does not stand out, is ground without a place.
  if (peak >= o.min_peak && out.second_ratio > o.max_second_ratio) {
    out.reason = "repeated";
    return out;
  }
  if (!(peak >= o.min_peak) || out.psr < o.min_psr) {
    out.reason = "flat";
    return out;
  }
  // Structure at the peak: the share of the frame's used pixels where both
  // fields have a gradient of at least ε (|z| = m²/(m + ε) ≥ ε/2).
  {
    const float t2 = static_cast<float>(0.25 * o.epsilon * o.epsilon);
    double both = 0.0;
    for (int r = 0; r < frame.rows; ++r) {
      const auto* f = zf.ptr<cv::Vec2f>(r);
      const auto* w = zw.ptr<cv::Vec2f>(r + best.y) + best.x;
      const float* u = used.ptr<float>(r);
      for (int c = 0; c < frame.cols; ++c)
        if (u[c] > 0.0f && f[c][0] * f[c][0] + f[c][1] * f[c][1] >= t2 && w[c][0] * w[c][0] + w[c][1] * w[c][1] >= t2)
          both += 1.0;
    }
    out.structure = both / used_px;
  }
  if (out.structure < o.min_structure) {
    out.reason = "unstructured";
    return out;
  }
  // The paraboloid through the 3 × 3 scores around the peak.
  const auto S = [&](int dr, int dc) { return s.at<double>(best.y + dr, best.x + dc); };
  const double s0 = S(0, 0);
  const Vec2 g(0.5 * (S(0, 1) - S(0, -1)), 0.5 * (S(1, 0) - S(-1, 0)));  // (column, row)
  Mat2 H;
  H(0, 0) = S(0, 1) - 2.0 * s0 + S(0, -1);
  H(1, 1) = S(1, 0) - 2.0 * s0 + S(-1, 0);
  H(0, 1) = H(1, 0) = 0.25 * (S(1, 1) - S(1, -1) - S(-1, 1) + S(-1, -1));
  const Mat2 negH = -H;
  if (!(negH(0, 0) > 0.0) || !(negH.determinant() > 0.0)) {
    out.reason = "flat";
    return out;
  }
  const Mat2 inv = negH.inverse();
  Vec2 d = inv * g;
  d = d.cwiseMax(-1.0).cwiseMin(1.0);
  out.offset_px = Vec2(best.x, best.y) + d;
  // The score's noise at the peak: what of the frame the window does not
  // explain, (1 − s²), over the frame's independent samples (its pixels over
  // the blur's area).
  const double cells = used_px / std::max(1.0, 4.0 * constants::kPi * o.blur_sigma_px * o.blur_sigma_px);
  out.cov_px2 = o.covariance_scale * (1.0 - peak * peak) / (peak * cells) * inv;
  out.found = true;
  return out;
}

}  // namespace magvis::vision
