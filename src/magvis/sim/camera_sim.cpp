#include "magvis/sim/camera_sim.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/sim/noise.hpp"

namespace magvis::sim {

namespace c = magvis::constants;

namespace {

constexpr int kWaveStep_px = 4;     // lattice of the per-frame water/forest texture [pixels]
constexpr float kWaveAmp = 5.0f;    // its amplitude on water [grey levels]
constexpr float kCanopyAmp = 6.0f;  // on forest
constexpr double kCloudTone = 220.0;
constexpr double kCloudAmp = 10.0;  // smooth variation of the cloud [grey levels]
constexpr double kCloudScale_m = 150.0;
constexpr int kMaxRegion_px = 4096;  // a frame samples at most this far across the reference

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// SplitMix64 stream: the per-frame random source (cheap, seeded by (seed, index)).
struct FrameRng {
  std::uint64_t state;
  std::uint64_t next() { return noise::mix(state += 0x9E3779B97F4A7C15ULL); }
};

}  // namespace

FrameRenderer::FrameRenderer(vision::Camera camera, std::shared_ptr<const ProceduralImagery> reference,
                             const CameraOptions& o, std::uint64_t seed)
    : cam_(std::move(camera)), ref_(std::move(reference)), o_(o), seed_(seed) {
  const vision::Intrinsics& k = cam_.intrinsics();
  const auto n = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  undist_x_.resize(n);
  undist_y_.resize(n);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Vec2 p = cam_.undistort(Vec2(u, v));
      const auto i = static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) + static_cast<std::size_t>(u);
      undist_x_[i] = static_cast<float>(p.x());
      undist_y_[i] = static_cast<float>(p.y());
    }
  std::mt19937_64 rng(noise::mix(seed_ ^ 0x6A09E667F3BCC909ULL));
  std::normal_distribution<float> n01(0.0f, 1.0f);
  gauss_.resize(65536);
  for (float& g : gauss_) g = n01(rng);
  if (o_.blur_px > 0.0) {
    const int r = std::max(1, static_cast<int>(std::ceil(3.0 * o_.blur_px)));
    blur_kernel_.resize(static_cast<std::size_t>(2 * r + 1));
    double sum = 0.0;
    for (int i = -r; i <= r; ++i) sum += std::exp(-0.5 * i * i / (o_.blur_px * o_.blur_px));
    for (int i = -r; i <= r; ++i)
      blur_kernel_[static_cast<std::size_t>(i + r)] = static_cast<float>(
          std::exp(-0.5 * i * i / (o_.blur_px * o_.blur_px)) / sum);
  }
}

RenderedFrame FrameRenderer::render(const ins::NavState& truth, std::uint64_t index) const {
  const vision::Intrinsics& k = cam_.intrinsics();
  const int W = k.width, H = k.height;
  const auto n = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  RenderedFrame f;
  f.image = vision::GrayImage(H, W, 0);

  // Pose of the camera (seed §2.2.1): centre = aircraft + C_n_b l_b_c, C_n_c = C_n_b C_b_c.
  const Mat3 C_n_b = truth.C_n_b();
  const Mat3 C_n_c = C_n_b * cam_.mounting().C_b_c;
  const geo::Lla cam = geo::nedToLla(C_n_b * cam_.mounting().l_b_c, truth.lla);
  const vision::GeoReference& gr = ref_->georef();
  const Vec2 p_nadir = gr.toPixel(cam.lat_rad, cam.lon_rad);
  const double h_ground = ref_->groundHeight(p_nadir.y(), p_nadir.x());
  f.agl_m = cam.h_m - h_ground;
  if (!(f.agl_m > 0.0)) {
    f.outside_fraction = 1.0;
    return f;
  }
  const bool relief = !gr.dem_h_m.empty();
  const bool buildings = ref_->options().relief.buildings && ref_->maxBuildingHeight() > 0.0;

  // Ground (local NED at the nadir, flat at h_ground) -> reference pixel: affine
  // from central differences over ±L (the Earth's curvature over a footprint is mm).
  const geo::Lla nadir{cam.lat_rad, cam.lon_rad, h_ground};
  const Vec2 p0 = gr.toPixel(nadir.lat_rad, nadir.lon_rad);
  const double L = 100.0;
  auto px = [&](double dn, double de) {
    const geo::Lla q = geo::nedToLla(Vec3(dn, de, 0.0), nadir);
    return gr.toPixel(q.lat_rad, q.lon_rad);
  };
  const Vec2 dN = (px(L, 0.0) - px(-L, 0.0)) / (2.0 * L), dE = (px(0.0, L) - px(0.0, -L)) / (2.0 * L);
  // Per pixel with ray r = C_n_c (x', y', 1): ground N = H r_N / r_D, E = H r_E / r_D
  // for ground H below the camera, so the reference pixel is p0 + H (a ratio
  // of linear forms in (x', y')): a homography for flat ground. Over relief H
  // is the camera's height over the ground where the ray meets it, found by
  // fixed-point iteration from the nadir's (the slopes are far below the
  // rays' cotangent, so two steps reach centimetres).
  Eigen::Matrix<double, 3, 3> Hm;
  Hm.row(0) = dN.x() * C_n_c.row(0) + dE.x() * C_n_c.row(1);
  Hm.row(1) = dN.y() * C_n_c.row(0) + dE.y() * C_n_c.row(1);
  Hm.row(2) = C_n_c.row(2);
  const double gsd = gr.gsd_m;
  const double max_off_px = 0.5 * kMaxRegion_px - 4.0;
  const double min_down = 1e-6;

  // Per-thread scratch (reused from frame to frame: no page faults on fresh buffers).
  thread_local std::vector<float> U, V, img, tmp;
  U.resize(n);
  V.resize(n);
  img.resize(n);
  tmp.resize(n);
  double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = undist_x_[i], y = undist_y_[i];
    const double d = Hm(2, 0) * x + Hm(2, 1) * y + Hm(2, 2);
    if (!(d > min_down)) {
      U[i] = -1e9f;
      continue;
    }
    const double du1 = (Hm(0, 0) * x + Hm(0, 1) * y + Hm(0, 2)) / d,
                 dv1 = (Hm(1, 0) * x + Hm(1, 1) * y + Hm(1, 2)) / d;  // reference pixels per metre below
    double H = f.agl_m;
    if (relief && std::abs(du1 * H) <= max_off_px && std::abs(dv1 * H) <= max_off_px)
      for (int it = 0; it < 2; ++it) H = cam.h_m - ref_->groundHeight(p0.y() + H * dv1, p0.x() + H * du1);
    double du = H * du1, dv = H * dv1;
    if (!(H > 0.0) || std::abs(du) > max_off_px || std::abs(dv) > max_off_px) {
      U[i] = -1e9f;
      continue;
    }
    // Buildings: the ray's first meeting with a wall or roof, stepping down
    // from the tallest building's height a metre at a time, then halving the
    // step four times; the pixel then sees the roof drawn at that footprint
    // (the imagery is a true orthophoto; a wall shows its roof's tone).
    if (buildings && ref_->builtUp(p0.y() + dv, p0.x() + du)) {
      const auto hit = [&](double z) {
        return ref_->buildingHeight(p0.y() + (H - z) * dv1, p0.x() + (H - z) * du1) >= z;
      };
      for (double z = std::ceil(ref_->maxBuildingHeight()); z >= 0.5; z -= 1.0) {
        if (!hit(z)) continue;
        // The meeting between z (inside) and z + 1 (outside), to 1/16 m.
        double lo = z, hi = z + 1.0;
        for (int b = 0; b < 4; ++b) (hit(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
        du = (H - lo) * du1;
        dv = (H - lo) * dv1;
        break;
      }
    }
    const double u = p0.x() + du, v = p0.y() + dv;
    U[i] = static_cast<float>(u);
    V[i] = static_cast<float>(v);
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
  }
  const vision::TileGrid g = ref_->grid();
  const int rc0 = std::max(0, static_cast<int>(std::floor(umin)) - 1);
  const int rr0 = std::max(0, static_cast<int>(std::floor(vmin)) - 1);
  const int rc1 = std::min(g.cols_px, static_cast<int>(std::ceil(umax)) + 2);
  const int rr1 = std::min(g.rows_px, static_cast<int>(std::ceil(vmax)) + 2);
  vision::GrayImage reg;
  if (rc1 > rc0 && rr1 > rr0) reg = ref_->region(rr0, rc0, rr1 - rr0, rc1 - rc0);

  // Per-frame random state: gain, water/forest texture, sensor noise.
  FrameRng rng{noise::mix(seed_ ^ noise::mix(index * 0xD1B54A32D192ED03ULL + 0x8CB92BA72F3D8DD7ULL))};
  const double gain = 1.0 + o_.gain_sigma * static_cast<double>(gauss_[rng.next() & 0xFFFF]);
  const int lw = W / kWaveStep_px + 2, lh = H / kWaveStep_px + 2;
  std::vector<float> waves(static_cast<std::size_t>(lw) * static_cast<std::size_t>(lh));
  for (float& w : waves) w = noise::signedUnit(rng.next());
  auto wave = [&](int u, int v) {
    const int iu = u / kWaveStep_px, iv = v / kWaveStep_px;
    const float tu = static_cast<float>(u - iu * kWaveStep_px) / kWaveStep_px,
                tv = static_cast<float>(v - iv * kWaveStep_px) / kWaveStep_px;
    const float* a = &waves[static_cast<std::size_t>(iv) * static_cast<std::size_t>(lw) + static_cast<std::size_t>(iu)];
    const float top = a[0] + (a[1] - a[0]) * tu, bot = a[lw] + (a[lw + 1] - a[lw]) * tu;
    return top + (bot - top) * tv;
  };
  const std::uint64_t cloud_seed = noise::mix(ref_->options().seed ^ 0xC10D5ULL);

  std::size_t n_out = 0, n_cloud = 0, n_water = 0, n_forest = 0, n_land = 0;
  const float fgain = static_cast<float>(gain);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
      const float ru = U[i], rv = V[i];
      if (!(ru >= 0.0f) || !(rv >= 0.0f) || ru > static_cast<float>(g.cols_px - 1) ||
          rv > static_cast<float>(g.rows_px - 1)) {
        ++n_out;
        img[i] = 0.0f;
        continue;
      }
      float val = 0.0f;
      TerrainClass cls = TerrainClass::kField;
      bool cloud = false;
      ref_->coverAt(rv, ru, cls, cloud);
      if (cloud) {
        ++n_cloud;
        val = static_cast<float>(kCloudTone + kCloudAmp * static_cast<double>(noise::fractal(
                                                              cloud_seed, ru * gsd, rv * gsd, kCloudScale_m, 2)));
      } else {
        const int x0 = std::min(static_cast<int>(ru), rc1 - 2) - rc0,
                  y0 = std::min(static_cast<int>(rv), rr1 - 2) - rr0;
        const float tx = ru - static_cast<float>(x0 + rc0), ty = rv - static_cast<float>(y0 + rr0);
        const std::uint8_t* p = &reg.px[static_cast<std::size_t>(y0) * static_cast<std::size_t>(reg.cols) +
                                        static_cast<std::size_t>(x0)];
        const float a = p[0], b = p[1], cc = p[reg.cols], d = p[reg.cols + 1];
        const float top = a + (b - a) * tx, bot = cc + (d - cc) * tx;
        val = top + (bot - top) * ty;
        if (cls == TerrainClass::kWater) {
          ++n_water;
          val += kWaveAmp * wave(u, v);
        } else if (cls == TerrainClass::kForest) {
          ++n_forest;
          val += kCanopyAmp * wave(u, v);
        } else {
          ++n_land;
        }
      }
      img[i] = fgain * val;
    }
  const double nn = static_cast<double>(n);
  f.outside_fraction = static_cast<double>(n_out) / nn;
  f.cloud_fraction = static_cast<double>(n_cloud) / nn;
  f.water_fraction = static_cast<double>(n_water) / nn;
  f.forest_fraction = static_cast<double>(n_forest) / nn;
  f.land_fraction = static_cast<double>(n_land) / nn;

  // Separable Gaussian blur (edges clamped).
  if (!blur_kernel_.empty()) {
    const int r = static_cast<int>(blur_kernel_.size() / 2);
    const float* kk = blur_kernel_.data() + r;
    for (int v = 0; v < H; ++v) {
      const float* row = &img[static_cast<std::size_t>(v) * static_cast<std::size_t>(W)];
      float* out = &tmp[static_cast<std::size_t>(v) * static_cast<std::size_t>(W)];
      for (int u = 0; u < W; ++u) {
        float s = 0.0f;
        if (u >= r && u < W - r) {
          for (int j = -r; j <= r; ++j) s += kk[j] * row[u + j];
        } else {
          for (int j = -r; j <= r; ++j) s += kk[j] * row[std::clamp(u + j, 0, W - 1)];
        }
        out[u] = s;
      }
    }
    for (int v = 0; v < H; ++v) {
      float* out = &img[static_cast<std::size_t>(v) * static_cast<std::size_t>(W)];
      std::fill(out, out + W, 0.0f);
      for (int j = -r; j <= r; ++j) {
        const float* row = &tmp[static_cast<std::size_t>(std::clamp(v + j, 0, H - 1)) * static_cast<std::size_t>(W)];
        const float w = kk[j];
        for (int u = 0; u < W; ++u) out[u] += w * row[u];
      }
    }
  }

  // Sensor noise, then quantisation to 8 bits.
  const float sigma = static_cast<float>(o_.noise_dn);
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < n; ++i) {
    float val = img[i];
    if (sigma > 0.0f) {
      if ((i & 3) == 0) bits = rng.next();
      val += sigma * gauss_[(bits >> (16 * (i & 3))) & 0xFFFF];
    }
    f.image.px[i] = static_cast<std::uint8_t>(std::clamp(val + 0.5f, 0.0f, 255.0f));
  }
  return f;
}

Result<vision::Camera> cameraOf(const CameraOptions& o) {
  vision::Intrinsics k;
  if (!o.calibration_file.empty()) {
    auto r = vision::readCalibration(o.calibration_file);
    if (!r) return Error{"camera.calibration_file: " + r.error().message};
    k = *r;
  } else {
    if (o.width <= 0) return Error{"camera.width = " + std::to_string(o.width) + ": must be > 0 [pixels]"};
    if (o.height <= 0) return Error{"camera.height = " + std::to_string(o.height) + ": must be > 0 [pixels]"};
    if (!(o.hfov_deg > 1.0 && o.hfov_deg < 170.0))
      return Error{"camera.hfov_deg = " + fmt(o.hfov_deg) + ": must be in (1, 170) [deg]"};
    if (o.distortion.size() != 5)
      return Error{"camera.distortion has " + std::to_string(o.distortion.size()) +
                   " values: it needs 5 (k1 k2 p1 p2 k3)"};
    for (std::size_t i = 0; i < 5; ++i)
      if (!std::isfinite(o.distortion[i]))
        return Error{"camera.distortion[" + std::to_string(i) + "] = " + fmt(o.distortion[i]) + ": must be finite"};
    k = vision::pinhole(o.width, o.height, o.hfov_deg);
    for (std::size_t i = 0; i < 5; ++i) k.dist[i] = o.distortion[i];
  }
  if (o.lever_arm_m.size() != 3)
    return Error{"camera.lever_arm_m has " + std::to_string(o.lever_arm_m.size()) +
                 " values: it needs 3 (x y z, body axes) [m]"};
  for (const auto& [name, v] : {std::pair<const char*, double>{"mount_roll_deg", o.mount_roll_deg},
                                {"mount_pitch_deg", o.mount_pitch_deg},
                                {"mount_yaw_deg", o.mount_yaw_deg},
                                {"lever_arm_m[0]", o.lever_arm_m[0]},
                                {"lever_arm_m[1]", o.lever_arm_m[1]},
                                {"lever_arm_m[2]", o.lever_arm_m[2]}})
    if (!std::isfinite(v)) return Error{std::string("camera.") + name + " = " + fmt(v) + ": must be finite"};
  for (const auto& [name, v] :
       {std::pair<const char*, double>{"noise_dn", o.noise_dn}, {"blur_px", o.blur_px}, {"gain_sigma", o.gain_sigma}})
    if (!(v >= 0.0)) return Error{std::string("camera.") + name + " = " + fmt(v) + ": must be >= 0"};
  const vision::Mounting m = vision::downwardMount(Vec3(o.lever_arm_m[0], o.lever_arm_m[1], o.lever_arm_m[2]),
                                                   o.mount_roll_deg, o.mount_pitch_deg, o.mount_yaw_deg);
  return vision::Camera(k, m);
}

}  // namespace magvis::sim
