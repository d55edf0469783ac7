// FixEstimator on synthetic frames (seed §2.2.3): accuracy and covariance
// consistency over random poses, and the rejection of wrong windows, repeated
// texture, over-wide priors, out-of-range altitude and featureless frames.
#include "magvis/vision/fix_estimator.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <tuple>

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

// The feature PnP alone (the tests below are of it; the combined matcher's at the end).
FixOptions pnpOnly() {
  FixOptions o;
  o.matcher = Matcher::kFeatures;
  return o;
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
  const FixEstimator est(site_->renderer->camera(), site_->store, pnpOnly());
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
  const FixEstimator est(site_->renderer->camera(), site_->store, pnpOnly());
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
  const FixEstimator est(site_->renderer->camera(), site_->store, pnpOnly());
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
  const FixEstimator est(site_->renderer->camera(), site_->store, pnpOnly());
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
  const FixEstimator est(site_->renderer->camera(), site_->store, pnpOnly());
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
  const FixEstimator est(site_->renderer->camera(), site_->store, pnpOnly());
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
  const FixEstimator est(site_->renderer->camera(), site_->store, pnpOnly());
  for (const auto& [rows, cols] : {std::pair{1, 1}, std::pair{kMinFramePx - 1, 640}}) {
    const FixResult r = est.estimate(GrayImage(rows, cols, 128), Time::zero(), priorAround(rng, truth, 5.0));
    EXPECT_EQ(r.outcome, FixOutcome::kFewFeatures) << rows << " x " << cols;
    EXPECT_EQ(r.features, 0);
  }
}

TEST_F(FixEstimatorTest, CombinedTakesTheCorrelationAndKeepsEachMatchersOutcome) {
  // GIVEN the random poses of the first test, and the three matchers
  FixOptions combined;  // the default
  FixOptions corr;
  corr.matcher = Matcher::kCorrelation;
  const FixEstimator est_c(site_->renderer->camera(), site_->store, combined);
  const FixEstimator est_a(site_->renderer->camera(), site_->store, corr);
  EXPECT_EQ(combined.matcher, Matcher::kCombined);
  std::mt19937 rng(2024);
  const int n = 40;
  int by_corr = 0, by_pnp = 0, agree = 0;
  double se_h = 0.0, nees2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const Pose truth = randomPose(rng, *site_, kSize, 1100.0);
    const GrayImage frame = site_->renderer->render(truth.lla, truth.C_n_b, static_cast<unsigned>(100 + i));
    const PosePrior prior = priorAround(rng, truth, 5.0);
    // WHEN each frame is located by both
    const FixResult r = est_c.estimate(frame, Time::fromSeconds(10.0 + i), prior);
    const FixResult a = est_a.estimate(frame, Time::fromSeconds(10.0 + i), prior);
    // THEN the combined result is the correlator's whenever it accepts (and
    // the PnP then does not run), else the PnP's; each outcome is kept
    EXPECT_EQ(a.pnp_outcome, FixOutcome::kNotTried);
    EXPECT_EQ(r.corr_outcome, a.corr_outcome);
    if (r.corr_outcome == FixOutcome::kAccepted) {
      EXPECT_EQ(r.method, FixMethod::kCorrelation);
      EXPECT_EQ(r.pnp_outcome, FixOutcome::kNotTried);
      EXPECT_FALSE(r.fix.has_height);
      EXPECT_EQ(r.fix.lat_rad, a.fix.lat_rad);
      ++by_corr;
    } else {
      EXPECT_NE(r.pnp_outcome, FixOutcome::kNotTried);
      EXPECT_EQ(r.outcome, r.pnp_outcome == FixOutcome::kAccepted ? FixOutcome::kAccepted : r.corr_outcome);
      if (r.accepted()) {
        EXPECT_EQ(r.method, FixMethod::kPnp);
        ++by_pnp;
      }
    }
    if (!r.accepted()) continue;
    ++agree;
    EXPECT_EQ(r.fix.t, Time::fromSeconds(10.0 + i));
    EXPECT_EQ(r.fix.source, 2u);
    const Vec2 e = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, truth.lla).head<2>();
    se_h += e.squaredNorm();
    nees2 += e.dot(r.fix.cov_ned_m2.topLeftCorner<2, 2>().ldlt().solve(e));
  }
  const double rms = std::sqrt(se_h / std::max(1, 2 * agree)), nees = nees2 / std::max(1, agree);
  std::printf("combined: %d of %d located (%d by correlation, %d by PnP), %.3f m per axis, NEES(2) %.2f\n", agree, n,
              by_corr, by_pnp, rms, nees);
  // AND together they locate ≥ 90 % within 1 m per axis; the NEES(2) in [0.05, 6]
  // (the fixes carry georef_sigma_m = 0.5 m that this reference does not have)
  EXPECT_GE(agree, static_cast<int>(std::ceil(0.9 * n)));
  EXPECT_GE(by_corr, n / 2);
  EXPECT_LE(rms, 1.0);
  EXPECT_GE(nees, 0.05);
  EXPECT_LE(nees, 6.0);
}

TEST_F(FixEstimatorTest, ADatabaseWithoutItsPixelsLeavesTheCorrelatorOut) {
  // GIVEN the site's landmarks as a database without the reference pixels
  std::vector<LandmarkTile> tiles;
  const TileGrid g = site_->store->grid();
  for (int tr = 0; tr < g.tileRows(); ++tr)
    for (int tc = 0; tc < g.tileCols(); ++tc) tiles.push_back(*site_->store->tile(tr, tc));
  const auto db = std::make_shared<const LandmarkStore>(g, site_->store->georef(), site_->store->detector(), tiles);
  ASSERT_EQ(db->imagery(), nullptr);
  FixOptions corr;
  corr.matcher = Matcher::kCorrelation;
  const FixEstimator est_corr(site_->renderer->camera(), db, corr);
  const FixEstimator est_comb(site_->renderer->camera(), db, FixOptions{});
  std::mt19937 rng(5);
  const Pose truth = randomPose(rng, *site_, kSize, 1100.0);
  const GrayImage frame = site_->renderer->render(truth.lla, truth.C_n_b, 7u);
  const PosePrior prior = priorAround(rng, truth, 5.0);
  // WHEN a frame is located
  const FixResult a = est_corr.estimate(frame, Time::zero(), prior);
  const FixResult b = est_comb.estimate(frame, Time::zero(), prior);
  // THEN the correlator alone says why it cannot, and combined the PnP locates it
  EXPECT_EQ(a.outcome, FixOutcome::kNoReference);
  EXPECT_EQ(b.corr_outcome, FixOutcome::kNoReference);
  EXPECT_EQ(b.pnp_outcome, FixOutcome::kAccepted);
  EXPECT_EQ(b.method, FixMethod::kPnp);
  EXPECT_TRUE(b.accepted());
}

class FixEstimatorRepeatedTexture : public ::testing::TestWithParam<std::tuple<int, Matcher>> {};

TEST_P(FixEstimatorRepeatedTexture, NoConfidentWrongFixes) {
  // GIVEN a reference made of one small tile repeated with period P m (smaller
  // than any search window; 40 m is also smaller than the matching radius
  // around each feature, ~45 m) and frames over it with priors 5 m off, for
  // each matcher
  constexpr int kSize = 2048;
  const int period = std::get<0>(GetParam());
  const Site site(test::repeatedMat(kSize, kSize, period, 3), test::siteGeoref());
  FixOptions fo;
  fo.matcher = std::get<1>(GetParam());
  const FixEstimator est(site.renderer->camera(), site.store, fo);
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
    const Vec2 e = geo::llaToNed(geo::Lla{r.fix.lat_rad, r.fix.lon_rad, r.fix.h_m}, truth.lla).head<2>();
    if (e.dot(r.fix.cov_ned_m2.topLeftCorner<2, 2>().ldlt().solve(e)) > 25.0) ++wrong;  // beyond 5σ
  }
  std::printf("repeated texture, period %d m, %s: accepted %d/%d, of them beyond 5 sigma %d\n", period,
              toString(fo.matcher), accepted, n, wrong);
  // THEN ≥ 99 % of the frames do not give a fix wrong by more than 5σ
  EXPECT_LE(wrong, n / 100);
}
INSTANTIATE_TEST_SUITE_P(Periods, FixEstimatorRepeatedTexture,
                         ::testing::Combine(::testing::Values(128, 40),
                                            ::testing::Values(Matcher::kFeatures, Matcher::kCorrelation,
                                                              Matcher::kCombined)),
                         [](const ::testing::TestParamInfo<std::tuple<int, Matcher>>& i) {
                           return std::to_string(std::get<0>(i.param)) + "m_" + toString(std::get<1>(i.param));
                         });

}  // namespace
}  // namespace magvis::vision
