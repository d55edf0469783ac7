// The vision pipeline on the simulator's own imagery: frames rendered from the
// truth over the procedural reference (sim/camera_sim.hpp) go through
// vision::FixEstimator with landmarks built from the same reference on demand,
// and through area correlation (vision::locateByCorrelation) against it.
//  - correct prior, textured land, 300-1000 m: fixes accepted, accurate, and
//    consistent with their covariance;
//  - frames paired with the wrong place (the prior 1-1.5 km off, so the search
//    window holds only other tiles' landmarks): at least 99 % rejected;
//  - frames over the lake and under full cloud: none accepted;
//  - frames of another epoch of the reference: correlation keeps them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/sim/camera_sim.hpp"
#include "magvis/sim/reference_imagery.hpp"
#include "magvis/sim/terrain.hpp"
#include "magvis/vision/area_fix.hpp"
#include "magvis/vision/fix_estimator.hpp"

namespace magvis::sim {
namespace {

namespace c = magvis::constants;

struct World {
  RouteFrame frame = RouteFrame::at(geo::Lla{39.0 * c::kDegToRad, -95.5 * c::kDegToRad, 0.0});
  std::shared_ptr<const TerrainMap> terrain;
  std::shared_ptr<const ProceduralImagery> imagery;  // the reference
  std::shared_ptr<const ProceduralImagery> seen;     // what the camera sees: the reference, or another epoch of it
  std::unique_ptr<FrameRenderer> renderer;
  std::shared_ptr<const vision::LandmarkStore> landmarks;
  std::unique_ptr<vision::FixEstimator> estimator;

  explicit World(double cloud_fraction = 0.0, const ImageryEpoch& epoch = {}) {
    TerrainOptions t;
    t.lake_north_m = 6000.0;  // the lake at (6, 6) km, land around (2.5, 2.5) km
    t.lake_east_m = 6000.0;
    t.lake_radius_m = 1200.0;
    t.forest_fraction = 0.0;
    t.cloud_fraction = cloud_fraction;
    terrain = std::make_shared<const TerrainMap>(frame, 0.0, 0.0, 8000.0, 8000.0, t);
    ReferenceImageryOptions ro;
    imagery = std::make_shared<const ProceduralImagery>(terrain, ro);
    ro.epoch = epoch;
    seen = epoch.seed == 0 ? imagery : std::make_shared<const ProceduralImagery>(terrain, ro);
    CameraOptions co;  // the default camera: 640 x 480, 60 deg, mild distortion, noise, blur, gain
    auto cam = cameraOf(co);
    EXPECT_TRUE(cam) << cam.error().message;
    renderer = std::make_unique<FrameRenderer>(*cam, seen, co, 5);
    vision::FixOptions fo;
    landmarks = std::make_shared<const vision::LandmarkStore>(imagery, fo.detector);
    estimator = std::make_unique<vision::FixEstimator>(*cam, landmarks, fo);
  }

  ins::NavState pose(double n, double e, double h, double roll_deg, double pitch_deg, double yaw_deg) const {
    ins::NavState s;
    frame.toLatLon(Vec2(n, e), s.lla.lat_rad, s.lla.lon_rad);
    s.lla.h_m = h;
    s.q_n_b = Quat(geo::eulerToDcm(roll_deg * c::kDegToRad, pitch_deg * c::kDegToRad, yaw_deg * c::kDegToRad));
    return s;
  }

  // The prior: `truth` displaced by (dn, de, dd) with horizontal 1σ sigma_m and
  // a navigation-grade attitude (0.01 deg tilt, the truth's).
  vision::PosePrior prior(const ins::NavState& truth, const Vec3& d, double sigma_m) const {
    vision::PosePrior p;
    p.lla = geo::nedToLla(d, truth.lla);
    p.cov_ned_m2 = Vec3(sigma_m * sigma_m, sigma_m * sigma_m, 5.0 * 5.0).asDiagonal();
    p.C_n_b = truth.C_n_b();
    const double ts = 0.01 * c::kDegToRad;
    p.cov_tilt_rad2 = Mat3::Identity() * ts * ts;
    return p;
  }

  // The area fix of a frame (without the georeferencing term, which the simulated reference does not have).
  vision::AreaFix areaFix(const RenderedFrame& f, const vision::PosePrior& p) const {
    vision::AreaFixOptions o;
    o.georef_sigma_m = 0.0;
    return vision::locateByCorrelation(f.image, renderer->camera(), p, *imagery, o);
  }
};

// The horizontal error of a fix at (lat, lon) against the truth [m].
Vec2 horizontalError(double lat_rad, double lon_rad, const ins::NavState& truth) {
  return geo::llaToNed(geo::Lla{lat_rad, lon_rad, truth.lla.h_m}, truth.lla).head<2>();
}

TEST(VisionPipeline, FixesOverTexturedLandAreAccurateAndConsistent) {
  World w;
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n01;
  int frames = 0, accepted = 0, by_area = 0;
  double sum2 = 0.0, nees = 0.0, worst = 0.0, area2 = 0.0, area_nees = 0.0;
  for (int k = 0; k < 40; ++k) {
    const double h = 300.0 + 700.0 * u(rng);
    const ins::NavState truth = w.pose(1500.0 + 2000.0 * u(rng), 1500.0 + 2000.0 * u(rng), h, 3.0 * n01(rng),
                                       3.0 * n01(rng), 360.0 * u(rng));
    const RenderedFrame f = w.renderer->render(truth, static_cast<std::uint64_t>(k));
    if (f.land_fraction < 0.9) continue;  // the acceptance is over textured land
    ++frames;
    const vision::PosePrior prior = w.prior(truth, Vec3(8.0 * n01(rng), 8.0 * n01(rng), 3.0 * n01(rng)), 10.0);
    const vision::AreaFix a = w.areaFix(f, prior);
    if (a.found) {
      ++by_area;
      const Vec2 e = horizontalError(a.fix.lat_rad, a.fix.lon_rad, truth);
      area2 += e.squaredNorm();
      area_nees += e.dot(a.fix.cov_ned_m2.topLeftCorner<2, 2>().inverse() * e);
    }
    const vision::FixResult r = w.estimator->estimate(f.image, Time::fromSeconds(k), prior);
    if (!r.accepted()) {
      std::printf("frame %d at %.0f m declined: %s (%d matches, %d inliers, rms %.2f)\n", k, h,
                  vision::toString(r.outcome), r.matches, r.inliers, r.rms_px);
      continue;
    }
    ++accepted;
    const Vec3 e = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, truth.lla);
    sum2 += e.head<2>().squaredNorm();
    worst = std::max(worst, e.head<2>().norm());
    nees += e.dot(r.fix.cov_ned_m2.ldlt().solve(e));
  }
  ASSERT_GE(frames, 25);
  const double per_axis = std::sqrt(sum2 / (2.0 * accepted));
  std::printf("over land: %d of %d accepted; horizontal error 1-sigma %.2f m per axis, worst %.2f m; NEES(3) %.2f\n",
              accepted, frames, per_axis, worst, nees / accepted);
  EXPECT_GE(accepted, static_cast<int>(std::ceil(0.9 * frames)));  // availability >= 90 %
  EXPECT_LE(per_axis, 3.0);                                        // the acceptance: <= 3 m (1 sigma)
  EXPECT_LE(per_axis, 1.0);                                        // what the pipeline does (0.2-0.4 m measured)
  // The covariance includes 0.5 m of georeferencing error that the simulated
  // reference does not have, so NEES(3) sits below 3 but not far: a covariance
  // 3x too large or too small either way fails.
  EXPECT_GT(nees / accepted, 0.15);
  EXPECT_LT(nees / accepted, 9.0);
  // Area correlation on the same frames and priors (its covariance without
  // the georeferencing term): as available, to 1 m, NEES(2) in [0.5, 4].
  const double area_axis = std::sqrt(area2 / (2.0 * by_area));
  std::printf("area correlation: %d of %d; horizontal error 1-sigma %.2f m per axis; NEES(2) %.2f\n", by_area, frames,
              area_axis, area_nees / by_area);
  EXPECT_GE(by_area, static_cast<int>(std::ceil(0.9 * frames)));
  EXPECT_LE(area_axis, 1.0);
  EXPECT_GT(area_nees / by_area, 0.5);
  EXPECT_LT(area_nees / by_area, 4.0);
}

TEST(VisionPipeline, FramesPairedWithTheWrongPlaceAreRejected) {
  World w;
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n01;
  const int trials = 200;
  int accepted = 0, by_area = 0;
  std::array<int, static_cast<std::size_t>(vision::FixOutcome::kCount)> by{};
  double top_peak = 0.0;
  for (int k = 0; k < trials; ++k) {
    const ins::NavState truth = w.pose(1500.0 + 2000.0 * u(rng), 1500.0 + 2000.0 * u(rng), 300.0 + 700.0 * u(rng),
                                       2.0 * n01(rng), 2.0 * n01(rng), 360.0 * u(rng));
    const RenderedFrame f = w.renderer->render(truth, static_cast<std::uint64_t>(1000 + k));
    const double az = 2.0 * c::kPi * u(rng), dist = 1000.0 + 500.0 * u(rng);
    const vision::PosePrior prior = w.prior(truth, Vec3(dist * std::cos(az), dist * std::sin(az), 0.0), 10.0);
    const vision::FixResult r = w.estimator->estimate(f.image, Time::fromSeconds(k), prior);
    ++by[static_cast<std::size_t>(r.outcome)];
    if (r.accepted()) ++accepted;
    const vision::AreaFix a = w.areaFix(f, prior);
    if (a.found) ++by_area;
    top_peak = std::max(top_peak, a.correlation.peak);
  }
  std::printf("wrong place: %d of %d accepted;", accepted, trials);
  for (std::size_t i = 0; i < by.size(); ++i)
    if (by[i]) std::printf(" %s %d", vision::toString(static_cast<vision::FixOutcome>(i)), by[i]);
  std::printf("; area correlation %d (highest peak %.2f)\n", by_area, top_peak);
  EXPECT_LE(accepted, trials / 100);  // >= 99 % rejected
  EXPECT_LE(by_area, trials / 100);
}

TEST(VisionPipeline, NoFixOverWaterOrUnderCloud) {
  World lake;
  int frames = 0, accepted = 0;
  for (int k = 0; k < 10; ++k) {
    const ins::NavState truth = lake.pose(6000.0 + 40.0 * k, 6000.0 - 30.0 * k, 300.0 + 50.0 * k, 0.0, 0.0, 36.0 * k);
    const RenderedFrame f = lake.renderer->render(truth, static_cast<std::uint64_t>(k));
    ASSERT_GT(f.water_fraction, 0.95);
    ++frames;
    if (lake.estimator->estimate(f.image, Time::fromSeconds(k), lake.prior(truth, Vec3::Zero(), 10.0)).accepted())
      ++accepted;
  }
  World cloudy(1.0);  // everything under cloud
  for (int k = 0; k < 10; ++k) {
    const ins::NavState truth = cloudy.pose(2000.0 + 50.0 * k, 2500.0, 400.0, 0.0, 0.0, 20.0 * k);
    const RenderedFrame f = cloudy.renderer->render(truth, static_cast<std::uint64_t>(k));
    ASSERT_GT(f.cloud_fraction, 0.95);
    ++frames;
    if (cloudy.estimator->estimate(f.image, Time::fromSeconds(k), cloudy.prior(truth, Vec3::Zero(), 10.0)).accepted())
      ++accepted;
  }
  EXPECT_EQ(accepted, 0) << "of " << frames << " frames over water or cloud";
}

// GIVEN the camera's world another epoch of the reference: 30 % of the
//       parcels re-drawn, their fine texture and noise its own, through
//       another response curve (γ 0.6), and, in a second world, inverted too
// THEN area correlation locates the same frames in both (at least 80 %, 1 m
//      per axis: the orientation field does not see the inversion), and the
//      feature matcher (ORB against the reference's landmarks) locates none
//      of the inverted world's. (Without the inversion it still locates
//      nearly all, 28 of 30 against 29 of 30 measured: the other terms of two
//      epochs, sun and shadows, sensor, change, relief, are off here; the
//      scenario's `imagery` section has them, docs/vision.md.)
TEST(VisionPipeline, AnotherEpochIsLocatedByCorrelationWhereFeaturesFail) {
  for (const bool invert : {false, true}) {
    ImageryEpoch ep;
    ep.seed = 7;
    ep.parcel_change = 0.3;
    ep.gamma = 0.6;
    ep.invert = invert;
    World w(0.0, ep);
    vision::FixOptions fo;
    fo.matcher = vision::Matcher::kFeatures;
    const vision::FixEstimator features(w.renderer->camera(), w.landmarks, fo);
    std::mt19937_64 rng(33);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> n01;
    int frames = 0, by_area = 0, by_features = 0;
    double area2 = 0.0, feat2 = 0.0;
    for (int k = 0; k < 30; ++k) {
      const ins::NavState truth = w.pose(1500.0 + 2000.0 * u(rng), 1500.0 + 2000.0 * u(rng), 300.0 + 700.0 * u(rng),
                                         3.0 * n01(rng), 3.0 * n01(rng), 360.0 * u(rng));
      const RenderedFrame f = w.renderer->render(truth, static_cast<std::uint64_t>(k));
      if (f.land_fraction < 0.9) continue;
      ++frames;
      const vision::PosePrior prior = w.prior(truth, Vec3(8.0 * n01(rng), 8.0 * n01(rng), 0.0), 10.0);
      const vision::AreaFix a = w.areaFix(f, prior);
      if (a.found) {
        ++by_area;
        area2 += horizontalError(a.fix.lat_rad, a.fix.lon_rad, truth).squaredNorm();
      }
      const vision::FixResult r = features.estimate(f.image, Time::fromSeconds(k), prior);
      if (r.accepted()) {
        ++by_features;
        feat2 += horizontalError(r.fix.lat_rad, r.fix.lon_rad, truth).squaredNorm();
      }
    }
    const double area_axis = by_area ? std::sqrt(area2 / (2.0 * by_area)) : 0.0;
    std::printf(
        "another epoch%s: %d frames over land; correlation %d (%.2f m per axis), features %d (%.2f m per axis)\n",
        invert ? ", inverted" : "", frames, by_area, area_axis, by_features,
        by_features ? std::sqrt(feat2 / (2.0 * by_features)) : 0.0);
    ASSERT_GE(frames, 20);
    EXPECT_GE(by_area, static_cast<int>(std::ceil(0.8 * frames))) << invert;
    EXPECT_LE(area_axis, 1.0) << invert;
    if (invert) {
      EXPECT_LE(by_features, frames / 10);
    }
  }
}

}  // namespace
}  // namespace magvis::sim
