// The terms of two epochs of the procedural imagery (sim/reference_imagery.hpp,
// sim/camera_sim.hpp; docs/vision.md, "Two epochs"): shadows fall away from
// the sun, change covers its share of the land, the sensor's blur and
// compression keep the pixels a function of their position, the mosaic's
// georeferencing error shifts the land by its block's offset, and the camera
// renders the 3-D surface (hills and buildings) where its model projects it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/sim/camera_sim.hpp"
#include "magvis/sim/reference_imagery.hpp"
#include "magvis/vision/correlator.hpp"

namespace magvis::sim {
namespace {

namespace c = magvis::constants;

RouteFrame frame() { return RouteFrame::at(geo::Lla{39.0 * c::kDegToRad, -95.5 * c::kDegToRad, 300.0}); }

std::shared_ptr<const TerrainMap> terrain() {
  TerrainOptions o;
  o.lake_north_m = 4000.0;
  o.lake_east_m = 4000.0;
  o.lake_radius_m = 1500.0;
  o.forest_fraction = 0.2;
  o.cloud_fraction = 0.0;
  return std::make_shared<const TerrainMap>(frame(), 0.0, 0.0, 8000.0, 8000.0, o);
}

ins::NavState pose(double north_m, double east_m, double h_m, double roll_deg, double pitch_deg, double yaw_deg) {
  ins::NavState s;
  frame().toLatLon(Vec2(north_m, east_m), s.lla.lat_rad, s.lla.lon_rad);
  s.lla.h_m = h_m;
  s.q_n_b = Quat(geo::eulerToDcm(roll_deg * c::kDegToRad, pitch_deg * c::kDegToRad, yaw_deg * c::kDegToRad));
  return s;
}

CameraOptions quietCamera() {
  CameraOptions o;
  o.noise_dn = 0.0;
  o.blur_px = 0.0;
  o.gain_sigma = 0.0;
  return o;
}

// Pixels (row, col) of a town's buildings on their edge facing direction (dx, dy) [m per m].
struct EdgeSample {
  int row, col;
};

TEST(ImageryEpoch, ShadowsFallAwayFromTheSun) {
  // GIVEN the same land under a sun in the south-east and one in the north-west
  const auto t = terrain();
  for (const double az : {135.0, 315.0}) {
    ReferenceImageryOptions o;
    o.epoch.sun_azimuth_deg = az;
    o.epoch.sun_elevation_deg = 45.0;  // shadows as long as the buildings are tall
    const ProceduralImagery im(t, o);
    // The shadow's direction in image axes (x east, y south), away from the sun.
    const double a = az * c::kDegToRad;
    const Vec2 away(-std::sin(a), std::cos(a));
    // WHEN the ground just beyond a building's edge is looked at, on the side away from the sun and on the sun's side
    int n = 0, dark_away = 0, dark_sun = 0;
    for (int row = 0; row < im.grid().rows_px && n < 400; row += 3)
      for (int col = 0; col < im.grid().cols_px && n < 400; col += 3) {
        if (im.classAt(row, col) != TerrainClass::kTown || im.buildingHeight(row, col) <= 0.0) continue;
        // the building's last pixel along `away`, and its first one against it
        Vec2 p(col, row), q(col, row);
        while (im.buildingHeight(p.y() + away.y(), p.x() + away.x()) > 0.0) p += away;
        while (im.buildingHeight(q.y() - away.y(), q.x() - away.x()) > 0.0) q -= away;
        const Vec2 out_away = p + 2.0 * away, out_sun = q - 2.0 * away;
        if (im.buildingHeight(out_away.y(), out_away.x()) > 0.0 || im.buildingHeight(out_sun.y(), out_sun.x()) > 0.0)
          continue;
        ++n;
        dark_away += im.pixel(static_cast<int>(std::lround(out_away.y())),
                              static_cast<int>(std::lround(out_away.x()))) <= 40;
        dark_sun += im.pixel(static_cast<int>(std::lround(out_sun.y())), static_cast<int>(std::lround(out_sun.x()))) <=
                    40;
      }
    std::printf("sun at %.0f deg: %d building edges; shadow beyond %d away from the sun, %d on its side\n", az, n,
                dark_away, dark_sun);
    // THEN the shadow lies beyond the building away from the sun (unless the
    // lot's edge or a street is there first), and not on its side
    ASSERT_GE(n, 100);
    EXPECT_GE(dark_away, n * 6 / 10);
    EXPECT_LE(dark_sun, n / 10);
  }
}

TEST(ImageryEpoch, ChangeCoversItsShareOfTheLand) {
  // GIVEN one epoch without change and one with 5 % of the 120 m patches changed
  const auto t = terrain();
  ReferenceImageryOptions o;
  o.gsd_m = 4.0;  // coarse: the whole area quickly
  const ProceduralImagery before(t, o);
  o.epoch.change_seed = 9;
  o.epoch.change_fraction = 0.05;
  const ProceduralImagery after(t, o);
  // WHEN the two are compared over the land that can change (fields, forest)
  const vision::GrayImage a = before.region(0, 0, before.grid().rows_px, before.grid().cols_px);
  const vision::GrayImage b = after.region(0, 0, after.grid().rows_px, after.grid().cols_px);
  std::size_t land = 0, changed = 0;
  for (int r = 0; r < a.rows; ++r)
    for (int col = 0; col < a.cols; ++col) {
      const TerrainClass k = before.classAt(r, col);
      if (k != TerrainClass::kField && k != TerrainClass::kForest) continue;
      ++land;
      changed += std::abs(static_cast<int>(a.at(r, col)) - static_cast<int>(b.at(r, col))) > 12;
    }
  const double share = static_cast<double>(changed) / static_cast<double>(land);
  std::printf("changed: %.2f %% of %zu pixels of fields and forest\n", 100.0 * share, land);
  // THEN about 5 % of it is another land (a field redrawn by chance may look alike: the share is at most 5 %)
  EXPECT_GE(share, 0.03);
  EXPECT_LE(share, 0.06);
}

TEST(ImageryEpoch, BlurAndCompressionKeepPixelsAFunctionOfPosition) {
  // GIVEN a reference through another sensor: response curve, blur and JPEG
  const auto t = terrain();
  ReferenceImageryOptions o;
  o.tile_px = 256;
  o.epoch.gamma = 0.6;
  o.epoch.blur_px = 0.8;
  o.epoch.jpeg_quality = 40;
  const ProceduralImagery im(t, o), again(t, o);
  ReferenceImageryOptions plain;
  plain.tile_px = 256;
  const ProceduralImagery raw(t, plain);
  // WHEN a region across tile corners is read, pixel by pixel and in another instance
  const int r0 = 250, c0 = 760, rows = 20, cols = 30;
  const vision::GrayImage reg = im.region(r0, c0, rows, cols);
  int same = 0;
  for (int r = 0; r < rows; ++r)
    for (int col = 0; col < cols; ++col) same += reg.at(r, col) == im.pixel(r0 + r, c0 + col);
  // THEN every way gives the same pixels, and they are not the reference's own
  EXPECT_EQ(same, rows * cols);
  EXPECT_EQ(again.region(r0, c0, rows, cols).px, reg.px);
  const vision::GrayImage base = raw.region(r0, c0, rows, cols);
  double d2 = 0.0;
  for (std::size_t i = 0; i < reg.px.size(); ++i) d2 += std::pow(reg.px[i] - static_cast<double>(base.px[i]), 2);
  EXPECT_GT(std::sqrt(d2 / static_cast<double>(reg.px.size())), 5.0);
}

TEST(ImageryEpoch, TheMosaicsBlocksAreShiftedByTheirOffset) {
  // GIVEN a reference mosaic of 1024 m blocks, each off by N(0, (3 m)²) per axis
  const auto t = terrain();
  ReferenceImageryOptions o;
  const ProceduralImagery truth(t, o);
  o.epoch.georef_sigma_m = 3.0;
  o.epoch.georef_block_m = 1024.0;
  o.epoch.georef_seed = 3;
  const ProceduralImagery mosaic(t, o);
  // WHEN a patch inside each of several blocks is found in the truth by correlation
  int blocks = 0, far = 0;
  double worst = 0.0;
  for (const auto& [bi, bj] : {std::pair<int, int>{1, 1}, {1, 5}, {5, 1}, {6, 6}, {2, 6}}) {
    const int row = bi * 1024 + 400, col = bj * 1024 + 400;
    if (truth.classAt(row, col) != TerrainClass::kField) continue;
    const vision::GrayImage patch = mosaic.region(row, col, 160, 160);
    const vision::GrayImage window = truth.region(row - 20, col - 20, 200, 200);
    const vision::CorrelationResult r = vision::correlateOrientation(window, patch);
    if (!r.found) continue;
    ++blocks;
    // The patch at (col, row) shows the truth at (col, row) + shift.
    const Vec2 found = r.offset_px - Vec2(20.0, 20.0), shift = mosaic.mosaicShift(row, col);
    std::printf("block (%d, %d): shift %.2f, %.2f m; found %.2f, %.2f m\n", bi, bj, shift.x(), shift.y(), found.x(),
                found.y());
    worst = std::max(worst, (found - shift).norm());
    far += shift.norm() > 1.5;
  }
  // THEN the land is where the block's offset puts it, to the correlator's
  // own sub-pixel error (a paraboloid on 1 m samples: up to 0.6 px measured),
  // for offsets of up to several metres
  ASSERT_GE(blocks, 3);
  EXPECT_GE(far, 2);
  EXPECT_LE(worst, 0.7);
}

TEST(ImageryEpoch, TheCameraSeesTheHillsWhereItsModelProjectsThem) {
  // GIVEN hills of ±100 m and a marker on the lake's shore... on a hillside
  const auto t = terrain();
  const CameraOptions co = quietCamera();
  auto cam = cameraOf(co);
  ASSERT_TRUE(cam);
  const ins::NavState s = pose(4000.0, 4000.0, 450.0, 5.0, -4.0, 30.0);  // over the lake: a plain background
  const Mat3 C_n_b = s.C_n_b();
  const geo::Lla pc = geo::nedToLla(C_n_b * cam->mounting().l_b_c, s.lla);
  ReferenceImageryOptions ro;
  ro.relief.amplitude_m = 100.0;
  ro.relief.scale_m = 1500.0;
  ro.relief.seed = 4;
  int checked = 0;
  for (const Vec2& ne : {Vec2(60.0, 90.0), Vec2(-70.0, -40.0), Vec2(20.0, -110.0)}) {
    const ProceduralImagery probe(t, ro);
    geo::Lla g = geo::nedToLla(Vec3(ne.x(), ne.y(), 0.0), geo::Lla{pc.lat_rad, pc.lon_rad, 0.0});
    const Vec2 gp = probe.georef().toPixel(g.lat_rad, g.lon_rad);
    g.h_m = probe.groundHeight(gp.y(), gp.x());
    ReferenceImageryOptions with = ro;
    GroundMarker m;
    m.lat_deg = g.lat_rad * c::kRadToDeg;
    m.lon_deg = g.lon_rad * c::kRadToDeg;
    m.radius_m = 2.5;
    with.markers.push_back(m);
    const auto ref = std::make_shared<const ProceduralImagery>(t, with);
    const FrameRenderer r(*cam, ref, co, 3);
    // WHEN it is rendered, and projected by the camera model at its height (and at a flat ground's)
    const RenderedFrame f = r.render(s, 0);
    const Mat3 C_c_n = (C_n_b * cam->mounting().C_b_c).transpose();
    Vec2 uv, uv_flat;
    ASSERT_TRUE(cam->project(C_c_n * geo::llaToNed(g, pc), uv));
    geo::Lla flat = g;
    flat.h_m = 0.0;
    ASSERT_TRUE(cam->project(C_c_n * geo::llaToNed(flat, pc), uv_flat));
    double sw = 0, su = 0, sv = 0;
    const int u0 = static_cast<int>(std::lround(uv.x())), v0 = static_cast<int>(std::lround(uv.y()));
    for (int v = std::max(0, v0 - 10); v <= std::min(479, v0 + 10); ++v)
      for (int u = std::max(0, u0 - 10); u <= std::min(639, u0 + 10); ++u) {
        const double w = std::max(0.0, f.image.at(v, u) - 60.0);
        sw += w;
        su += w * u;
        sv += w * v;
      }
    ASSERT_GT(sw, 500.0);
    const Vec2 centroid(su / sw, sv / sw);
    std::printf("marker at %.1f m: projected (%.2f, %.2f), seen (%.2f, %.2f); flat ground would put it %.1f px away\n",
                g.h_m, uv.x(), uv.y(), centroid.x(), centroid.y(), (uv_flat - uv).norm());
    // THEN it is seen where its 3-D point projects, not where flat ground would put it
    EXPECT_LT((centroid - uv).norm(), 0.5);
    EXPECT_GT((uv_flat - uv).norm(), 2.0);
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST(ImageryEpoch, BuildingsStandUpInTheFrame) {
  // GIVEN a town seen 35 deg off the nadir, with its buildings standing and lying flat
  const auto t = terrain();
  ReferenceImageryOptions ro;
  ro.building_height_m = 10.0;
  const auto flat = std::make_shared<const ProceduralImagery>(t, ro);
  ro.relief.buildings = true;
  const auto standing = std::make_shared<const ProceduralImagery>(t, ro);
  // A town pixel, and the pose 300 m over a point 200 m west of it, rolled to look at it.
  int trow = -1, tcol = -1;
  for (int row = 500; row < 7500 && trow < 0; row += 50)
    for (int col = 500; col < 7500; col += 50)
      if (flat->classAt(row, col) == TerrainClass::kTown &&
          flat->classAt(row + 100, col + 100) == TerrainClass::kTown &&
          flat->classAt(row - 100, col - 100) == TerrainClass::kTown) {
        trow = row;
        tcol = col;
        break;
      }
  ASSERT_GE(trow, 0) << "no town in the terrain";
  double lat = 0.0, lon = 0.0;
  flat->georef().toLatLon(tcol, trow, lat, lon);
  const Vec2 ne = frame().toNe(lat, lon);
  // (a positive roll turns the camera's axis to the west of a northbound aircraft)
  const ins::NavState s = pose(ne.x(), ne.y() + 210.0, 300.0, 35.0, 0.0, 0.0);
  const CameraOptions co = quietCamera();
  auto cam = cameraOf(co);
  ASSERT_TRUE(cam);
  const RenderedFrame a = FrameRenderer(*cam, flat, co, 3).render(s, 0);
  const RenderedFrame b = FrameRenderer(*cam, standing, co, 3).render(s, 0);
  // WHEN each pixel's ray is marched through the buildings in steps of 5 cm
  const Mat3 C_n_b = s.C_n_b();
  const geo::Lla pc = geo::nedToLla(C_n_b * cam->mounting().l_b_c, s.lla);
  const Mat3 C_n_c = C_n_b * cam->mounting().C_b_c;
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> U(0, 639), V(0, 479);
  int n = 0, agree = 0, moved = 0;
  for (int tries = 0; n < 800 && tries < 20000; ++tries) {
    const int u = U(rng), v = V(rng);
    const Vec3 ray = C_n_c * cam->ray(Vec2(u, v));
    const double t_ground = pc.h_m / ray.z();
    double t_hit = t_ground;
    for (double z = standing->maxBuildingHeight(); z > 0.0; z -= 0.05) {
      const geo::Lla q = geo::nedToLla(ray * ((pc.h_m - z) / ray.z()), pc);
      const Vec2 p = standing->georef().toPixel(q.lat_rad, q.lon_rad);
      if (standing->buildingHeight(p.y(), p.x()) >= z) {
        t_hit = (pc.h_m - z) / ray.z();
        break;
      }
    }
    const geo::Lla q = geo::nedToLla(ray * t_hit, pc);
    const Vec2 p = standing->georef().toPixel(q.lat_rad, q.lon_rad);
    if (standing->classAt(p.y(), p.x()) != TerrainClass::kTown) continue;
    ++n;
    // The imagery at the meeting point, bilinear as the renderer samples it.
    const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
    const double tx = p.x() - x, ty = p.y() - y;
    const double want = (standing->pixel(y, x) * (1 - tx) + standing->pixel(y, x + 1) * tx) * (1 - ty) +
                        (standing->pixel(y + 1, x) * (1 - tx) + standing->pixel(y + 1, x + 1) * tx) * ty;
    agree += std::abs(b.image.at(v, u) - want) <= 4.0;
    moved += a.image.at(v, u) != b.image.at(v, u);
  }
  std::printf("buildings: %d town pixels; %d see what the marched ray meets; %d differ from flat ground\n", n, agree,
              moved);
  // THEN the frame shows what the ray meets first (roofs displaced, walls hiding
  // the ground behind; to 4 grey levels, the pixels where the two meetings
  // straddle an edge aside), and differs from flat ground
  ASSERT_GE(n, 400);
  EXPECT_GE(agree, n * 9 / 10);
  EXPECT_GE(moved, n / 10);
}

}  // namespace
}  // namespace magvis::sim
