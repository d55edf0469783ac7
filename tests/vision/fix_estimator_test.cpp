// FixEstimator on synthetic frames (seed §2.2.3): accuracy and covariance
// consistency over random poses, and the rejection of wrong windows, repeated
// texture, over-wide priors, out-of-range altitude and featureless frames.
#include "magvis/vision/fix_estimator.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "vision_fixture.hpp"

namespace magvis::vision {
namespace {

using test::Site;

constexpr double kDeg = constants::kDegToRad;

struct Pose {
  geo::Lla lla;
  Mat3 C_n_b;
};

// A random pose above the central part of a reference of `size_px` (so the
// footprint and window stay on the image): 300-1000 m over the terrain, any
// heading, roll and pitch within ±3°.
Pose randomPose(std::mt19937& rng, const Site& s, int size_px, double margin_px) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double x = margin_px + (size_px - 2.0 * margin_px) * U(rng);
  const double y = margin_px + (size_px - 2.0 * margin_px) * U(rng);
  const double agl = 300.0 + 700.0 * U(rng);
  return Pose{s.above(x, y, agl), geo::eulerToDcm((6.0 * U(rng) - 3.0) * kDeg, (6.0 * U(rng) - 3.0) * kDeg,
                                                  (360.0 * U(rng) - 180.0) * kDeg)};
}

// The filter's belief: the truth offset by N(0, σ²) per axis and tilted by N(0, (1 mrad)²).
PosePrior priorAround(std::mt19937& rng, const Pose& truth, double sigma_m) {
  std::normal_distribution<double> N(0.0, 1.0);
  PosePrior p;
  p.lla = geo::nedToLla(Vec3(sigma_m * N(rng), sigma_m * N(rng), sigma_m * N(rng)), truth.lla);
  p.cov_ned_m2 = sigma_m * sigma_m * Mat3::Identity();
  p.C_n_b = geo::applyTilt(truth.C_n_b, Vec3(1e-3 * N(rng), 1e-3 * N(rng), 1e-3 * N(rng)));
  p.cov_tilt_rad2 = 1e-6 * Mat3::Identity();
  return p;
}

class FixEstimatorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { site_ = new Site(test::texturedMat(kSize, kSize, 11), test::siteGeoref()); }
  static void TearDownTestSuite() {
    delete site_;
    site_ = nullptr;
  }
  static constexpr int kSize = 4096;
  static Site* site_;
};
Site* FixEstimatorTest::site_ = nullptr;

TEST_F(FixEstimatorTest, AccurateAndConsistentOverRandomPoses) {
  // GIVEN 40 random poses 300-1000 m over the textured site and priors 5 m (1σ) off
  const FixEstimator est(site_->renderer->camera(), site_->store, FixOptions{});
  std::mt19937 rng(2024);
  const int n = 40;
  int accepted = 0;
  double se_h = 0.0, nees_sum = 0.0, ms = 0.0, max_h = 0.0;
  std::array<int, static_cast<int>(FixOutcome::kCount)> outcomes{};
  for (int i = 0; i < n; ++i) {
    const Pose truth = randomPose(rng, *site_, kSize, 1100.0);
    const GrayImage frame = site_->renderer->render(truth.lla, truth.C_n_b, static_cast<unsigned>(100 + i));
    const PosePrior prior = priorAround(rng, truth, 5.0);
    // WHEN each frame is turned into a fix
    const FixResult r = est.estimate(frame, Time::fromSeconds(10.0 + i), prior);
    ++outcomes[static_cast<std::size_t>(r.outcome)];
    ms += r.processing_s * 1e3;
    if (!r.accepted()) continue;
    ++accepted;
    const Vec3 e = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, truth.lla);
    se_h += e.head<2>().squaredNorm();
    max_h = std::max(max_h, e.head<2>().norm());
    nees_sum += e.dot(r.fix.cov_ned_m2.ldlt().solve(e));
    if (std::getenv("MAGVIS_VISION_VERBOSE"))
      std::printf("  agl %6.1f  err N %6.2f E %6.2f D %6.2f  sig N %5.2f E %5.2f D %5.2f  inl %d rms %.2f\n",
                  truth.lla.h_m - site_->georef.terrain_h_m, e.x(), e.y(), e.z(), std::sqrt(r.fix.cov_ned_m2(0, 0)),
                  std::sqrt(r.fix.cov_ned_m2(1, 1)), std::sqrt(r.fix.cov_ned_m2(2, 2)), r.inliers, r.rms_px);
    EXPECT_EQ(r.fix.t, Time::fromSeconds(10.0 + i));
    EXPECT_GT(r.fix.available, r.fix.t);
    EXPECT_EQ(r.fix.source, 2u);
    EXPECT_TRUE(r.fix.has_height);
  }
  const double rms_h = std::sqrt(se_h / std::max(accepted, 1));
  const double nees = nees_sum / std::max(accepted, 1);
  std::printf("accepted %d/%d, horizontal RMS %.3f m (max %.3f), mean NEES %.3f, mean %.1f ms/frame\n", accepted, n,
              rms_h, max_h, nees, ms / n);
  for (int k = 0; k < static_cast<int>(FixOutcome::kCount); ++k)
    if (outcomes[static_cast<std::size_t>(k)] > 0)
      std::printf("  %-16s %d\n", toString(static_cast<FixOutcome>(k)), outcomes[static_cast<std::size_t>(k)]);
  // THEN ≥ 90 % are accepted, within 3 m RMS horizontally, and the errors are
  // consistent with the covariances. NEES bound: for N ≈ 40 fixes the mean of
  // χ²(3) has σ ≈ 0.39, so a 3σ band would be [1.8, 4.2]; the band asserted is
  // [0.3, 9] because (i) the fix covariance adds georef_sigma_m = 0.5 m per
  // axis that the synthetic reference does not have (it lowers the NEES), and
  // (ii) keypoint errors are not independent Gaussians of one σ (ORB levels
  // differ), so only a covariance off by more than ~3× either way fails.
  EXPECT_GE(accepted, static_cast<int>(std::ceil(0.9 * n)));
  EXPECT_LE(rms_h, 3.0);
  EXPECT_GE(nees, 0.3);
  EXPECT_LE(nees, 9.0);
}

TEST_F(FixEstimatorTest, RejectsAWindowAtTheWrongPlace) {
  // GIVEN frames taken at A and priors at B, 1-1.5 km away (the window holds only B's landmarks)
  const FixEstimator est(site_->renderer->camera(), site_->store, FixOptions{});
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int n = 100;
  int accepted = 0;
  std::array<int, static_cast<int>(FixOutcome::kCount)> outcomes{};
  for (int i = 0; i < n; ++i) {
    const Pose a = randomPose(rng, *site_, kSize, 1100.0);
    Pose b = a;
    // B: 1-1.5 km from A in a random direction, kept on the image.
    Vec2 pa = site_->georef.toPixel(a.lla.lat_rad, a.lla.lon_rad), pb;
    do {
      const double ang = 2.0 * constants::kPi * U(rng), dist = 1000.0 + 500.0 * U(rng);
      pb = pa + dist * Vec2(std::cos(ang), std::sin(ang));
    } while (pb.x() < 900.0 || pb.y() < 900.0 || pb.x() > kSize - 900.0 || pb.y() > kSize - 900.0);
    b.lla = site_->above(pb.x(), pb.y(), a.lla.h_m - site_->georef.terrain_h_m);
    const GrayImage frame = site_->renderer->render(a.lla, a.C_n_b, static_cast<unsigned>(500 + i));
    const PosePrior prior = priorAround(rng, b, 5.0);
    // WHEN
    const FixResult r = est.estimate(frame, Time::fromSeconds(i), prior);
    ++outcomes[static_cast<std::size_t>(r.outcome)];
    if (r.accepted()) ++accepted;
  }
  std::printf("wrong window: accepted %d/%d\n", accepted, n);
  for (int k = 0; k < static_cast<int>(FixOutcome::kCount); ++k)
    if (outcomes[static_cast<std::size_t>(k)] > 0)
      std::printf("  %-16s %d\n", toString(static_cast<FixOutcome>(k)), outcomes[static_cast<std::size_t>(k)]);
  // THEN ≥ 99 % are rejected
  EXPECT_LE(accepted, n / 100);
}

TEST_F(FixEstimatorTest, DeclinesAPriorTooWideWithoutSearching) {
  std::mt19937 rng(5);
  const Pose truth = randomPose(rng, *site_, kSize, 1100.0);
  const GrayImage frame = site_->renderer->render(truth.lla, truth.C_n_b, 1);
  const FixEstimator est(site_->renderer->camera(), site_->store, FixOptions{});
  PosePrior prior = priorAround(rng, truth, 5.0);
  prior.cov_ned_m2 = 5000.0 * 5000.0 * Mat3::Identity();
  const FixResult r = est.estimate(frame, Time::zero(), prior);
  EXPECT_EQ(r.outcome, FixOutcome::kPriorTooWide);
  EXPECT_EQ(r.tiles, 0);
  EXPECT_EQ(r.features, 0);
}

TEST_F(FixEstimatorTest, DeclinesOutsideTheAltitudeRange) {
  std::mt19937 rng(6);
  Pose truth = randomPose(rng, *site_, kSize, 1100.0);
  const FixEstimator est(site_->renderer->camera(), site_->store, FixOptions{});
  const GrayImage frame = site_->renderer->render(truth.lla, truth.C_n_b, 2);
  for (double agl : {20.0, 2500.0}) {
    PosePrior prior = priorAround(rng, truth, 5.0);
    prior.lla.h_m = site_->georef.terrain_h_m + agl;
    EXPECT_EQ(est.estimate(frame, Time::zero(), prior).outcome, FixOutcome::kAltitudeRange) << agl;
  }
}

TEST_F(FixEstimatorTest, GatesAttitudeAndAltitudeAgainstThePrior) {
  // GIVEN a frame at 600 m and priors that claim the wrong roll or height
  // with a small stated uncertainty
  std::mt19937 rng(8);
  Pose truth = randomPose(rng, *site_, kSize, 1100.0);
  truth.lla.h_m = site_->georef.terrain_h_m + 600.0;
  const FixEstimator est(site_->renderer->camera(), site_->store, FixOptions{});
  const GrayImage frame = site_->renderer->render(truth.lla, truth.C_n_b, 3);
  PosePrior good = priorAround(rng, truth, 2.0);
  ASSERT_EQ(est.estimate(frame, Time::zero(), good).outcome, FixOutcome::kAccepted);
  // WHEN the prior's attitude is 2° off in roll (gate 4·1 mrad + 1°)
  PosePrior tilted = good;
  tilted.C_n_b = truth.C_n_b * geo::eulerToDcm(2.0 * kDeg, 0.0, 0.0);
  const FixResult ra = est.estimate(frame, Time::zero(), tilted);
  // THEN the fix is refused for its attitude
  EXPECT_EQ(ra.outcome, FixOutcome::kAttitude) << toString(ra.outcome);
  EXPECT_NEAR(ra.tilt_deg, 2.0, 0.3);
  // WHEN the prior is 80 m too high (gate 4·√(4 + σ²) + 20 m ≈ 28 m)
  PosePrior high = good;
  high.lla.h_m += 80.0;
  const FixResult rh = est.estimate(frame, Time::zero(), high);
  // THEN the fix is refused for its altitude
  EXPECT_EQ(rh.outcome, FixOutcome::kAltitude) << toString(rh.outcome);
  EXPECT_NEAR(rh.dh_m, -80.0, 5.0);
}

TEST_F(FixEstimatorTest, UniformFrameHasTooFewFeatures) {
  std::mt19937 rng(7);
  const Pose truth = randomPose(rng, *site_, kSize, 1100.0);
  const FixEstimator est(site_->renderer->camera(), site_->store, FixOptions{});
  const GrayImage frame(480, 640, 128);
  const FixResult r = est.estimate(frame, Time::zero(), priorAround(rng, truth, 5.0));
  EXPECT_EQ(r.outcome, FixOutcome::kFewFeatures);
  EXPECT_GT(r.window_landmarks, 0);
}

// GIVEN frames of 1 x 1 and 63 x 640 pixels (ORB's pyramid of such a frame has
// empty levels: cv::resize threw) THEN each is declined as too few features.
TEST_F(FixEstimatorTest, FramesBelowTheMinimumAreDeclinedNotThrown) {
  std::mt19937 rng(7);
  const Pose truth = randomPose(rng, *site_, kSize, 1100.0);
  const FixEstimator est(site_->renderer->camera(), site_->store, FixOptions{});
  for (const auto& [rows, cols] : {std::pair{1, 1}, std::pair{kMinFramePx - 1, 640}}) {
    const FixResult r = est.estimate(GrayImage(rows, cols, 128), Time::zero(), priorAround(rng, truth, 5.0));
    EXPECT_EQ(r.outcome, FixOutcome::kFewFeatures) << rows << " x " << cols;
    EXPECT_EQ(r.features, 0);
  }
}

class FixEstimatorRepeatedTexture : public ::testing::TestWithParam<int> {};

TEST_P(FixEstimatorRepeatedTexture, NoConfidentWrongFixes) {
  // GIVEN a reference made of one small tile repeated with period P m (smaller
  // than any search window; 40 m is also smaller than the matching radius
  // around each feature, ~45 m) and frames over it with priors 5 m off
  constexpr int kSize = 2048;
  const int period = GetParam();
  const Site site(test::repeatedMat(kSize, kSize, period, 3), test::siteGeoref());
  const FixEstimator est(site.renderer->camera(), site.store, FixOptions{});
  std::mt19937 rng(99);
  const int n = 100;
  int accepted = 0, wrong = 0;
  for (int i = 0; i < n; ++i) {
    const Pose truth = randomPose(rng, site, kSize, 800.0);
    const GrayImage frame = site.renderer->render(truth.lla, truth.C_n_b, static_cast<unsigned>(900 + i));
    // WHEN
    const FixResult r = est.estimate(frame, Time::zero(), priorAround(rng, truth, 5.0));
    if (!r.accepted()) continue;
    ++accepted;
    const Vec3 e = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, truth.lla);
    if (e.dot(r.fix.cov_ned_m2.ldlt().solve(e)) > 25.0) ++wrong;  // beyond 5σ
  }
  std::printf("repeated texture, period %d m: accepted %d/%d, of them beyond 5 sigma %d\n", period, accepted, n, wrong);
  // THEN ≥ 99 % of the frames do not give a fix wrong by more than 5σ
  EXPECT_LE(wrong, n / 100);
}
INSTANTIATE_TEST_SUITE_P(Periods, FixEstimatorRepeatedTexture, ::testing::Values(128, 40));

}  // namespace
}  // namespace magvis::vision
