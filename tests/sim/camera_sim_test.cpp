#include "magvis/sim/camera_sim.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/geo/wgs84.hpp"

namespace magvis::sim {

namespace {

namespace c = magvis::constants;

RouteFrame frame() { return RouteFrame::at(geo::Lla{39.0 * c::kDegToRad, -95.5 * c::kDegToRad, 300.0}); }

std::shared_ptr<const TerrainMap> terrain(double cloud_fraction) {
  TerrainOptions o;
  o.lake_north_m = 4000.0;
  o.lake_east_m = 4000.0;
  o.lake_radius_m = 1500.0;
  o.cloud_fraction = cloud_fraction;
  return std::make_shared<const TerrainMap>(frame(), 0.0, 0.0, 8000.0, 8000.0, o);
}

CameraOptions quietCamera() {
  CameraOptions o;
  o.noise_dn = 0.0;
  o.blur_px = 0.0;
  o.gain_sigma = 0.0;
  o.distortion = {-0.08, 0.02, 0.001, -0.0015, 0.0};
  o.lever_arm_m = {1.5, 0.4, 0.8};
  o.mount_roll_deg = 2.0;
  o.mount_pitch_deg = -3.0;
  o.mount_yaw_deg = 5.0;
  return o;
}

ins::NavState pose(double north_m, double east_m, double h_m, double roll_deg, double pitch_deg, double yaw_deg) {
  ins::NavState s;
  frame().toLatLon(Vec2(north_m, east_m), s.lla.lat_rad, s.lla.lon_rad);
  s.lla.h_m = h_m;
  s.q_n_b = Quat(geo::eulerToDcm(roll_deg * c::kDegToRad, pitch_deg * c::kDegToRad, yaw_deg * c::kDegToRad));
  return s;
}

// The ground point seen through pixel uv: camera centre and ray from the
// camera model, intersected with the flat terrain in the NED frame at the camera.
geo::Lla groundAt(const vision::Camera& cam, const ins::NavState& s, const Vec2& uv, double h_ground) {
  const Mat3 C_n_b = s.C_n_b();
  const geo::Lla pc = geo::nedToLla(C_n_b * cam.mounting().l_b_c, s.lla);
  const Vec3 r_n = C_n_b * cam.mounting().C_b_c * cam.ray(uv);
  const double t = (pc.h_m - h_ground) / r_n.z();
  return geo::nedToLla(t * r_n, pc);
}

double bilinear(const ProceduralImagery& im, const Vec2& p) {
  const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
  const double tx = p.x() - x, ty = p.y() - y;
  return (im.pixel(y, x) * (1 - tx) + im.pixel(y, x + 1) * tx) * (1 - ty) +
         (im.pixel(y + 1, x) * (1 - tx) + im.pixel(y + 1, x + 1) * tx) * ty;
}

void dump(const vision::GrayImage& im, const char* name) {
  const char* dir = std::getenv("MAGVIS_DUMP_DIR");
  if (dir == nullptr) return;
  std::ofstream f(std::string(dir) + "/" + name, std::ios::binary);
  f << "P5\n" << im.cols << " " << im.rows << "\n255\n";
  f.write(reinterpret_cast<const char*>(im.px.data()), static_cast<std::streamsize>(im.px.size()));
}

}  // namespace

TEST(CameraSim, RenderedPixelsAreTheReferenceAtTheRaysGroundPoint) {
  const auto ref = std::make_shared<const ProceduralImagery>(terrain(0.0), ReferenceImageryOptions{});
  const CameraOptions o = quietCamera();
  auto cam = cameraOf(o);
  ASSERT_TRUE(cam) << cam.error().message;
  const FrameRenderer r(*cam, ref, o, 3);
  const ins::NavState s = pose(2000.0, 6000.0, 320.0, 6.0, 4.0, 38.0);
  const RenderedFrame f = r.render(s, 0);
  dump(f.image, "land.pgm");
  EXPECT_NEAR(f.agl_m, 320.0, 1.5);
  EXPECT_GT(f.land_fraction, 0.3);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uu(0.0, 639.0), vv(0.0, 479.0);
  std::vector<double> err;
  while (err.size() < 600) {
    const int u = static_cast<int>(uu(rng)), v = static_cast<int>(vv(rng));
    const geo::Lla g = groundAt(r.camera(), s, Vec2(u, v), 0.0);
    const Vec2 p = ref->georef().toPixel(g.lat_rad, g.lon_rad);
    const TerrainClass k = ref->classAt(p.y(), p.x());
    if (k == TerrainClass::kWater || k == TerrainClass::kForest) continue;  // these get a per-frame texture
    err.push_back(std::abs(f.image.at(v, u) - bilinear(*ref, p)));
  }
  std::sort(err.begin(), err.end());
  const double p95 = err[err.size() * 95 / 100], mx = err.back();
  double mean = 0;
  for (double e : err) mean += e;
  mean /= static_cast<double>(err.size());
  std::printf("rendered - reference at the ground point: mean %.3f, 95 %% %.3f, max %.3f DN\n", mean, p95, mx);
  EXPECT_LT(mean, 0.8);
  EXPECT_LT(p95, 2.0);
}

TEST(CameraSim, GroundMarkerAppearsWhereTheCameraModelProjectsIt) {
  const auto t = terrain(0.0);
  const CameraOptions o = quietCamera();
  auto cam = cameraOf(o);
  ASSERT_TRUE(cam);
  // Over the lake (uniform background); the marker near the image corner, where distortion is largest.
  const ins::NavState s = pose(4000.0, 4000.0, 300.0, -4.0, 3.0, 120.0);
  for (const Vec2& seen : {Vec2(560.3, 410.8), Vec2(80.6, 60.2), Vec2(330.0, 250.0)}) {
    geo::Lla g = groundAt(*cam, s, seen, 0.0);
    ReferenceImageryOptions ro;
    GroundMarker m;
    m.lat_deg = g.lat_rad * c::kRadToDeg;
    m.lon_deg = g.lon_rad * c::kRadToDeg;
    m.radius_m = 2.5;
    m.tone = 255.0;
    ro.markers.push_back(m);
    const auto ref = std::make_shared<const ProceduralImagery>(t, ro);
    const FrameRenderer r(*cam, ref, o, 3);
    const RenderedFrame f = r.render(s, 0);
    // Where Camera::project puts the marker centre.
    const Mat3 C_n_b = s.C_n_b();
    const geo::Lla pc = geo::nedToLla(C_n_b * cam->mounting().l_b_c, s.lla);
    g.h_m = 0.0;
    const Vec3 X_c = (C_n_b * cam->mounting().C_b_c).transpose() * geo::llaToNed(g, pc);
    Vec2 uv;
    ASSERT_TRUE(cam->project(X_c, uv));
    // Its centroid in the frame: weights above the water's grey level.
    double sw = 0, su = 0, sv = 0;
    const int u0 = static_cast<int>(std::lround(uv.x())), v0 = static_cast<int>(std::lround(uv.y()));
    for (int v = std::max(0, v0 - 12); v <= std::min(479, v0 + 12); ++v)
      for (int u = std::max(0, u0 - 12); u <= std::min(639, u0 + 12); ++u) {
        const double w = std::max(0.0, f.image.at(v, u) - 60.0);
        sw += w;
        su += w * u;
        sv += w * v;
      }
    ASSERT_GT(sw, 1000.0);
    const Vec2 centroid(su / sw, sv / sw);
    std::printf("marker: projected (%.3f, %.3f), seen at (%.3f, %.3f), error %.3f px\n", uv.x(), uv.y(), centroid.x(),
                centroid.y(), (centroid - uv).norm());
    EXPECT_LT((centroid - uv).norm(), 0.5);
    EXPECT_LT((uv - seen).norm(), 0.01);  // project inverts ray (up to the mm of curvature of the ground point)
  }
}

TEST(CameraSim, FractionsSumToOneAndFollowThePose) {
  const auto ref = std::make_shared<const ProceduralImagery>(terrain(0.05), ReferenceImageryOptions{});
  CameraOptions o;
  auto cam = cameraOf(o);
  ASSERT_TRUE(cam);
  const FrameRenderer r(*cam, ref, o, 9);
  auto sum = [](const RenderedFrame& f) {
    return f.land_fraction + f.forest_fraction + f.water_fraction + f.cloud_fraction + f.outside_fraction;
  };
  const RenderedFrame lake = r.render(pose(4000.0, 4000.0, 300.0, 0.0, 0.0, 0.0), 1);
  dump(lake.image, "lake.pgm");
  EXPECT_NEAR(sum(lake), 1.0, 1e-12);
  EXPECT_GT(lake.water_fraction + lake.cloud_fraction, 0.99);
  EXPECT_GT(lake.water_fraction, 0.5);
  // Over the north-west corner of the imagery: three quarters of the frame see nothing.
  const RenderedFrame corner = r.render(pose(8000.0, 0.0, 300.0, 0.0, 0.0, 0.0), 1);
  EXPECT_NEAR(sum(corner), 1.0, 1e-12);
  EXPECT_NEAR(corner.outside_fraction, 0.75, 0.05);
  // Pitched up 70°: the top of the frame is above the horizon.
  const RenderedFrame sky = r.render(pose(2000.0, 2000.0, 300.0, 0.0, 70.0, 0.0), 1);
  EXPECT_NEAR(sum(sky), 1.0, 1e-12);
  EXPECT_GT(sky.outside_fraction, 0.2);
  // Under cloud: find a raster cell deep inside a cloud.
  const TerrainMap& t = ref->terrain();
  for (int i = 2; i < t.rows() - 2; ++i)
    for (int j = 2; j < t.cols() - 2; ++j) {
      bool all = true;
      for (int di = -2; di <= 2; ++di)
        for (int dj = -2; dj <= 2; ++dj)
          all = all && t.clouds()[static_cast<std::size_t>((i + di) * t.cols() + j + dj)] != 0;
      if (!all) continue;
      const RenderedFrame cl = r.render(pose((i + 0.5) * 50.0, (j + 0.5) * 50.0, 150.0, 0.0, 0.0, 0.0), 2);
      dump(cl.image, "cloud.pgm");
      EXPECT_NEAR(sum(cl), 1.0, 1e-12);
      EXPECT_GT(cl.cloud_fraction, 0.4);
      double m = 0;
      for (auto v : cl.image.px) m += v;
      m /= static_cast<double>(cl.image.px.size());
      EXPECT_GT(m, 150.0);
      return;
    }
  ADD_FAILURE() << "no cloud in the test terrain";
}

TEST(CameraSim, DeterministicByIndex) {
  const auto ref = std::make_shared<const ProceduralImagery>(terrain(0.05), ReferenceImageryOptions{});
  CameraOptions o;
  auto cam = cameraOf(o);
  ASSERT_TRUE(cam);
  const FrameRenderer a(*cam, ref, o, 9), b(*cam, ref, o, 9);
  const ins::NavState s = pose(2500.0, 6500.0, 300.0, 2.0, 1.0, 80.0);
  const RenderedFrame f5 = a.render(s, 5);
  dump(f5.image, "noisy.pgm");
  EXPECT_EQ(f5.image.px, a.render(s, 5).image.px);
  EXPECT_EQ(f5.image.px, b.render(s, 5).image.px);
  const RenderedFrame f6 = a.render(s, 6);
  int differ = 0;
  for (std::size_t i = 0; i < f5.image.px.size(); ++i) differ += f5.image.px[i] != f6.image.px[i] ? 1 : 0;
  EXPECT_GT(differ, static_cast<int>(f5.image.px.size() / 2));
  // The geometry does not change: the frames differ by gain and noise only.
  double num = 0, d5 = 0, d6 = 0, m5 = 0, m6 = 0;
  for (std::size_t i = 0; i < f5.image.px.size(); ++i) {
    m5 += f5.image.px[i];
    m6 += f6.image.px[i];
  }
  m5 /= static_cast<double>(f5.image.px.size());
  m6 /= static_cast<double>(f6.image.px.size());
  for (std::size_t i = 0; i < f5.image.px.size(); ++i) {
    const double x = f5.image.px[i] - m5, y = f6.image.px[i] - m6;
    num += x * y;
    d5 += x * x;
    d6 += y * y;
  }
  EXPECT_GT(num / std::sqrt(d5 * d6), 0.95);
}

TEST(CameraSim, RenderTime) {
  // Reported, not asserted (shared machines).
  const auto ref = std::make_shared<const ProceduralImagery>(terrain(0.05), ReferenceImageryOptions{});
  CameraOptions o;
  auto cam = cameraOf(o);
  ASSERT_TRUE(cam);
  const FrameRenderer r(*cam, ref, o, 9);
  const ins::NavState s = pose(2500.0, 6500.0, 300.0, 2.0, 1.0, 80.0);
  (void)r.render(s, 0);  // tiles into the cache
  const auto t0 = std::chrono::steady_clock::now();
  const int n = 20;
  for (int i = 0; i < n; ++i) (void)r.render(s, static_cast<std::uint64_t>(i));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("render: %.2f ms per 640x480 frame (tiles cached)\n", ms / n);
}

TEST(CameraSim, CameraOfValidates) {
  CameraOptions o;
  auto ok = cameraOf(o);
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->intrinsics().width, 640);
  EXPECT_NEAR(ok->intrinsics().hfov_rad(), 60.0 * c::kDegToRad, 1e-12);
  EXPECT_DOUBLE_EQ(ok->intrinsics().dist[0], -0.05);
  EXPECT_DOUBLE_EQ(ok->mounting().l_b_c.x(), 1.0);
  auto bad = [](auto change, const char* needle) {
    CameraOptions b;
    change(b);
    auto r = cameraOf(b);
    ASSERT_FALSE(r) << needle;
    EXPECT_NE(r.error().message.find(needle), std::string::npos) << r.error().message;
  };
  bad([](CameraOptions& b) { b.width = 0; }, "camera.width = 0");
  bad([](CameraOptions& b) { b.height = -2; }, "camera.height = -2");
  bad([](CameraOptions& b) { b.hfov_deg = 175.0; }, "camera.hfov_deg = 175");
  bad([](CameraOptions& b) { b.hfov_deg = 0.5; }, "camera.hfov_deg = 0.5");
  bad([](CameraOptions& b) { b.distortion = {0.1, 0.0, 0.0, 0.0}; }, "camera.distortion has 4 values");
  bad([](CameraOptions& b) { b.lever_arm_m = {1.0, 2.0}; }, "camera.lever_arm_m has 2 values");
  bad([](CameraOptions& b) { b.blur_px = -1.0; }, "camera.blur_px = -1");
  bad([](CameraOptions& b) { b.calibration_file = "/nonexistent/cam.yaml"; }, "/nonexistent/cam.yaml");
}

}  // namespace magvis::sim
