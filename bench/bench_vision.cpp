// Vision fix throughput on a 640 × 480 frame with ORB (1000 features), the
// landmark tiles already built (the synthetic 4096 × 4096 px site of the
// tests, 1 m GSD, frame at 600 m over the terrain):
//   BM_FixEstimate    : FixEstimator::estimate, the whole per-frame pipeline
//                       (the default matcher: correlation, then PnP if refused)
//   BM_FixEstimatePnp : the same with the feature PnP alone
//   BM_OrbDetectOnly  : baseline, ORB detect + describe of the same frame
//   BM_AreaFix        : locateByCorrelation (vision/area_fix.hpp), the
//                       orthorectification and the orientation correlation
//   BM_FramePercentiles: the default estimator over 60 frames at random
//                       poses (300-1000 m, ±3° tilt, any heading), each
//                       timed: counters p50_ms, p99_ms (the budget:
//                       15 and 30 ms on one core), and the ORB baseline's
//                       median over the same frames (orb_p50_ms)
// Report the ratios estimate / ORB and area fix / ORB (the machines are
// shared and noisy).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include <opencv2/features2d.hpp>

#include "magvis/vision/area_fix.hpp"
#include "magvis/vision/fix_estimator.hpp"
#include "vision/vision_fixture.hpp"

namespace {

using namespace magvis;
using namespace magvis::vision;

struct Setup {
  test::Site site{test::texturedMat(4096, 4096, 11), test::siteGeoref()};
  geo::Lla truth = site.above(2048.0, 2048.0, 600.0);
  Mat3 C_n_b = geo::eulerToDcm(0.02, -0.01, 0.7);
  GrayImage frame = site.renderer->render(truth, C_n_b, 3);
  PosePrior prior;
  FixEstimator est{site.renderer->camera(), site.store, FixOptions{}};
  Setup() {
    prior.lla = geo::nedToLla(Vec3(3.0, -4.0, 2.0), truth);
    prior.cov_ned_m2 = 25.0 * Mat3::Identity();
    prior.C_n_b = C_n_b;
    (void)est.estimate(frame, Time::zero(), prior);  // builds the tiles under the window
  }
};

Setup& setup() {
  static Setup s;
  return s;
}

void BM_FixEstimate(benchmark::State& state) {
  Setup& s = setup();
  FixResult r;
  for (auto _ : state) {
    r = s.est.estimate(s.frame, Time::zero(), s.prior);
    benchmark::DoNotOptimize(r);
  }
  state.counters["accepted"] = r.accepted() ? 1.0 : 0.0;
  state.counters["inliers"] = r.inliers;
  state.counters["window_lm"] = r.window_landmarks;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FixEstimate)->Unit(benchmark::kMillisecond);

void BM_FixEstimatePnp(benchmark::State& state) {
  Setup& s = setup();
  FixOptions o;
  o.matcher = Matcher::kFeatures;
  const FixEstimator est(s.site.renderer->camera(), s.site.store, o);
  FixResult r;
  for (auto _ : state) {
    r = est.estimate(s.frame, Time::zero(), s.prior);
    benchmark::DoNotOptimize(r);
  }
  state.counters["accepted"] = r.accepted() ? 1.0 : 0.0;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FixEstimatePnp)->Unit(benchmark::kMillisecond);

void BM_FramePercentiles(benchmark::State& state) {
  Setup& s = setup();
  struct Shot {
    GrayImage frame;
    PosePrior prior;
  };
  static std::vector<Shot> shots;
  if (shots.empty()) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    std::normal_distribution<double> N(0.0, 1.0);
    for (int i = 0; i < 60; ++i) {
      const geo::Lla t = s.site.above(1300.0 + 1500.0 * U(rng), 1300.0 + 1500.0 * U(rng), 300.0 + 700.0 * U(rng));
      const Mat3 C = geo::eulerToDcm(0.05 * (U(rng) - 0.5), 0.05 * (U(rng) - 0.5), 6.28 * U(rng));
      Shot sh{s.site.renderer->render(t, C, static_cast<unsigned>(10 + i)), PosePrior{}};
      sh.prior.lla = geo::nedToLla(Vec3(5.0 * N(rng), 5.0 * N(rng), 2.0 * N(rng)), t);
      sh.prior.cov_ned_m2 = 25.0 * Mat3::Identity();
      sh.prior.C_n_b = C;
      (void)s.est.estimate(sh.frame, Time::zero(), sh.prior);  // landmark tiles built once
      shots.push_back(std::move(sh));
    }
  }
  const DetectorOptions o;
  auto orb = cv::ORB::create(o.max_features, o.orb_scale, o.orb_levels, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31,
                             o.orb_fast_threshold);
  std::vector<double> ms, orb_ms;
  int accepted = 0;
  for (auto _ : state) {
    for (const Shot& sh : shots) {
      const auto t0 = std::chrono::steady_clock::now();
      const FixResult r = s.est.estimate(sh.frame, Time::zero(), sh.prior);
      const auto t1 = std::chrono::steady_clock::now();
      ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      accepted += r.accepted();
      const cv::Mat img(sh.frame.rows, sh.frame.cols, CV_8UC1, const_cast<std::uint8_t*>(sh.frame.px.data()));
      std::vector<cv::KeyPoint> kps;
      cv::Mat desc;
      const auto t2 = std::chrono::steady_clock::now();
      orb->detectAndCompute(img, cv::noArray(), kps, desc);
      orb_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t2).count());
    }
  }
  const auto pct = [](std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p / 100.0 * static_cast<double>(v.size() - 1) + 0.5))];
  };
  state.counters["p50_ms"] = pct(ms, 50);
  state.counters["p99_ms"] = pct(ms, 99);
  state.counters["orb_p50_ms"] = pct(orb_ms, 50);
  state.counters["accepted_share"] = static_cast<double>(accepted) / static_cast<double>(ms.size());
}
BENCHMARK(BM_FramePercentiles)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_OrbDetectOnly(benchmark::State& state) {
  Setup& s = setup();
  const DetectorOptions o;
  auto orb = cv::ORB::create(o.max_features, o.orb_scale, o.orb_levels, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31,
                             o.orb_fast_threshold);
  const cv::Mat img(s.frame.rows, s.frame.cols, CV_8UC1, s.frame.px.data());
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  for (auto _ : state) {
    orb->detectAndCompute(img, cv::noArray(), kps, desc);
    benchmark::DoNotOptimize(desc.data);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_OrbDetectOnly)->Unit(benchmark::kMillisecond);

void BM_AreaFix(benchmark::State& state) {
  Setup& s = setup();
  AreaFix r;
  for (auto _ : state) {
    r = locateByCorrelation(s.frame, s.site.renderer->camera(), s.prior, *s.site.imagery);
    benchmark::DoNotOptimize(r);
  }
  state.counters["found"] = r.found ? 1.0 : 0.0;
  state.counters["step_px"] = r.step_px;
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AreaFix)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
