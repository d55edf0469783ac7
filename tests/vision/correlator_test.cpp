// The orientation correlator (vision/correlator.hpp) on procedural ground
// whose frame is another epoch of the window: intensity inverted and through
// another response curve, its fine texture re-drawn, sensor noise.
#include "magvis/vision/correlator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

namespace magvis::vision {
namespace {

// Value noise: lattice values from a hash of (i, j, seed), smoothstep between.
double lattice(int i, int j, int seed) {
  std::uint64_t h = static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                    static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^
                    static_cast<std::uint64_t>(seed) * 0x165667B19E3779F9ull;
  h ^= h >> 33;
  h *= 0xFF51AFD7ED558CCDull;
  h ^= h >> 33;
  return static_cast<double>(h >> 11) / 9007199254740992.0;  // [0, 1)
}
double valueNoise(double x, double y, double cell, int seed) {
  const double u = x / cell, v = y / cell;
  const int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v));
  const double fu = u - i, fv = v - j;
  const double su = fu * fu * (3 - 2 * fu), sv = fv * fv * (3 - 2 * fv);
  const double a = lattice(i, j, seed), b = lattice(i + 1, j, seed), c = lattice(i, j + 1, seed),
               d = lattice(i + 1, j + 1, seed);
  return (a + su * (b - a)) + sv * ((c + su * (d - c)) - (a + su * (b - a)));
}
// Ground: parcels (a coarse tone, sharpened into fields with edges), a
// medium layer and a fine texture of its own seed (the season's).
double ground(double x, double y, int texture_seed) {
  const double parcel = valueNoise(x, y, 20.0, 1);
  const double field = 1.0 / (1.0 + std::exp(-12.0 * (parcel - 0.5)));
  return 0.6 * field + 0.25 * valueNoise(x, y, 7.0, 2) + 0.15 * valueNoise(x, y, 2.5, texture_seed);
}

GrayImage render(int rows, int cols, double x0, double y0, int texture_seed, bool other_epoch, double noise,
                 std::mt19937_64& rng) {
  std::normal_distribution<double> n01;
  GrayImage img(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      double g = ground(x0 + c, y0 + r, texture_seed);
      if (other_epoch) g = 1.0 - std::pow(g, 0.6);  // another response curve, and what was dark is bright
      const double v = 20.0 + 215.0 * g + noise * n01(rng);
      img.at(r, c) = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0l, 255l));
    }
  return img;
}

}  // namespace

// GIVEN a 256 × 256 reference window and a 128 × 128 frame of another epoch
//       (inverted, another response curve, another fine texture, noise of 8
//       grey levels) at a sub-pixel offset inside it
// THEN the correlator finds the offset to 0.2 px, with a peak-to-sidelobe
//      ratio above its gate.
TEST(Correlator, FindsAFrameOfAnotherEpochToAFractionOfAPixel) {
  std::mt19937_64 rng(1);
  const GrayImage window = render(256, 256, 0.0, 0.0, 3, false, 2.0, rng);
  for (const Vec2& off : {Vec2(37.3, 52.6), Vec2(101.75, 12.4), Vec2(64.0, 90.5)}) {
    const GrayImage frame = render(128, 128, off.x(), off.y(), 4, true, 8.0, rng);
    const CorrelationResult r = correlateOrientation(window, frame);
    std::printf("offset (%.2f, %.2f): found (%.3f, %.3f), peak %.3f, PSR %.1f, second %.2f, 1σ %.3f %.3f px\n", off.x(),
                off.y(), r.offset_px.x(), r.offset_px.y(), r.peak, r.psr, r.second_ratio, std::sqrt(r.cov_px2(0, 0)),
                std::sqrt(r.cov_px2(1, 1)));
    ASSERT_TRUE(r.found) << r.reason;
    EXPECT_NEAR(r.offset_px.x(), off.x(), 0.2);
    EXPECT_NEAR(r.offset_px.y(), off.y(), 0.2);
    EXPECT_GT(r.psr, CorrelationOptions{}.min_psr);
  }
}

// GIVEN a frame of another epoch whose corners lie outside its footprint
//       (a square turned by 30°, the rest black, as an orthorectified frame's)
// THEN with its validity mask the correlator finds it to 0.25 px, and the
//      mask raises the peak over the same frame read whole (whose black
//      corners' edges are in no reference).
TEST(Correlator, AMaskLeavesTheFramesEmptyCornersOut) {
  std::mt19937_64 rng(4);
  const GrayImage window = render(256, 256, 0.0, 0.0, 3, false, 2.0, rng);
  const Vec2 off(61.4, 44.7);
  GrayImage frame = render(128, 128, off.x(), off.y(), 4, true, 8.0, rng), valid(128, 128);
  const double ca = std::cos(M_PI / 6.0), sa = std::sin(M_PI / 6.0);
  for (int r = 0; r < 128; ++r)
    for (int c = 0; c < 128; ++c) {
      const double x = c - 63.5, y = r - 63.5, u = ca * x + sa * y, v = -sa * x + ca * y;
      const bool in = std::abs(u) < 46.0 && std::abs(v) < 46.0;
      valid.at(r, c) = in ? 1 : 0;
      if (!in) frame.at(r, c) = 0;
    }
  const CorrelationResult with = correlateOrientation(window, frame, {}, &valid);
  const CorrelationResult whole = correlateOrientation(window, frame);
  std::printf("masked: (%.3f, %.3f) peak %.3f PSR %.1f; whole: (%.3f, %.3f) peak %.3f\n", with.offset_px.x(),
              with.offset_px.y(), with.peak, with.psr, whole.offset_px.x(), whole.offset_px.y(), whole.peak);
  ASSERT_TRUE(with.found) << with.reason;
  EXPECT_LT((with.offset_px - off).norm(), 0.25);
  EXPECT_GT(with.peak, whole.peak + 0.1);
  GrayImage wrong(64, 64);
  EXPECT_EQ(correlateOrientation(window, frame, {}, &wrong).reason, "size");
}

// GIVEN the same frame of another epoch
// THEN the intensity's normalized cross-correlation (what a correlator on
//      grey levels computes) puts it far from its place: the representation,
//      not the search, makes the match.
TEST(Correlator, IntensityCorrelationLosesAFrameOfAnotherEpoch) {
  std::mt19937_64 rng(1);
  const GrayImage window = render(192, 192, 0.0, 0.0, 3, false, 2.0, rng);
  const Vec2 off(37.0, 52.0);
  const GrayImage frame = render(96, 96, off.x(), off.y(), 4, true, 8.0, rng);
  double fm = 0.0;
  for (auto p : frame.px) fm += p / static_cast<double>(frame.px.size());
  double best = -2.0;
  Vec2 at = Vec2::Zero();
  for (int dr = 0; dr + frame.rows <= window.rows; ++dr)
    for (int dc = 0; dc + frame.cols <= window.cols; ++dc) {
      double wm = 0.0;
      for (int r = 0; r < frame.rows; ++r)
        for (int c = 0; c < frame.cols; ++c) wm += window.at(dr + r, dc + c);
      wm /= static_cast<double>(frame.px.size());
      double sxy = 0.0, sxx = 0.0, syy = 0.0;
      for (int r = 0; r < frame.rows; ++r)
        for (int c = 0; c < frame.cols; ++c) {
          const double a = window.at(dr + r, dc + c) - wm, b = frame.at(r, c) - fm;
          sxy += a * b, sxx += a * a, syy += b * b;
        }
      const double ncc = sxy / std::sqrt(sxx * syy);
      if (ncc > best) best = ncc, at = Vec2(dc, dr);
    }
  const CorrelationResult r = correlateOrientation(window, frame);
  std::printf("intensity NCC: best %.3f at (%.0f, %.0f), %.1f px off; orientation: (%.2f, %.2f)\n", best, at.x(),
              at.y(), (at - off).norm(), r.offset_px.x(), r.offset_px.y());
  EXPECT_GT((at - off).norm(), 10.0);
  ASSERT_TRUE(r.found) << r.reason;
  EXPECT_LT((r.offset_px - off).norm(), 0.3);
}

// GIVEN frames of another epoch at random sub-pixel offsets, with sensor
//       noise of 12, 25 and 40 grey levels (κ was measured at 25)
// THEN the offset's covariance is honest at each: NEES(2) over 60 frames in
//      [1.5, 2.5] (the χ² 95 % interval of a mean of 60 is 1.5 … 2.6). The
//      peak gate is lowered to 0.15 here: at 40 grey levels the peaks fall
//      below its default, and this test is of the covariance.
TEST(Correlator, TheOffsetCovarianceIsConsistent) {
  CorrelationOptions o;
  o.min_peak = 0.15;
  for (const double noise : {12.0, 25.0, 40.0}) {
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> u(20.0, 100.0);
    const GrayImage window = render(224, 224, 0.0, 0.0, 3, false, 2.0, rng);
    double nees = 0.0, sd = 0.0;
    int n = 0;
    for (int k = 0; k < 60; ++k) {
      const Vec2 off(u(rng), u(rng));
      const GrayImage frame = render(96, 96, off.x(), off.y(), 4, true, noise, rng);
      const CorrelationResult r = correlateOrientation(window, frame, o);
      if (!r.found) continue;
      const Vec2 e = r.offset_px - off;
      nees += e.dot(r.cov_px2.inverse() * e);
      sd += std::sqrt(r.cov_px2.trace() / 2.0);
      ++n;
    }
    std::printf("noise %.0f: %d of 60 found, 1σ %.3f px, NEES(2) %.2f\n", noise, n, sd / n, nees / n);
    EXPECT_GE(n, 57);
    EXPECT_GT(nees / n, 1.5) << noise;
    EXPECT_LT(nees / n, 2.5) << noise;
  }
}

// GIVEN a field of stripes (a crop's rows) or ground without texture
// THEN the correlator declines: repeated texture by its second peak,
//      featureless ground by its peak-to-sidelobe ratio.
TEST(Correlator, DeclinesRepeatedTextureAndFlatGround) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01;
  GrayImage stripes(200, 200), flat(200, 200);
  for (int r = 0; r < 200; ++r)
    for (int c = 0; c < 200; ++c) {
      stripes.at(r, c) = static_cast<std::uint8_t>(
          std::lround(128.0 + 80.0 * std::sin(2.0 * M_PI * c / 12.0) + 4.0 * n01(rng)));
      flat.at(r, c) = static_cast<std::uint8_t>(std::lround(128.0 + 4.0 * n01(rng)));
    }
  auto crop = [](const GrayImage& g, int r0, int c0, int n) {
    GrayImage out(n, n);
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) out.at(r, c) = g.at(r0 + r, c0 + c);
    return out;
  };
  const CorrelationResult rs = correlateOrientation(stripes, crop(stripes, 40, 53, 96));
  EXPECT_FALSE(rs.found);
  EXPECT_EQ(rs.reason, "repeated");
  EXPECT_GT(rs.second_ratio, 0.8);
  // Flat: the frame is other noise over the same grey.
  GrayImage other(96, 96);
  for (auto& p : other.px) p = static_cast<std::uint8_t>(std::lround(128.0 + 4.0 * n01(rng)));
  const CorrelationResult rf = correlateOrientation(flat, other);
  EXPECT_FALSE(rf.found);
  EXPECT_TRUE(rf.reason == "flat" || rf.reason == "repeated" || rf.reason == "edge") << rf.reason;
  EXPECT_LT(rf.psr, CorrelationOptions{}.min_psr);
  // A frame larger than the window is a size error.
  EXPECT_EQ(correlateOrientation(other, flat).reason, "size");
}

}  // namespace magvis::vision
