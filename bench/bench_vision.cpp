// Vision fix throughput on a 640 × 480 frame with ORB (1000 features), the
// landmark tiles already built (the synthetic 4096 × 4096 px site of the
// tests, 1 m GSD, frame at 600 m over the terrain):
//   BM_FixEstimate    : FixEstimator::estimate, the whole per-frame pipeline
//   BM_OrbDetectOnly  : baseline, ORB detect + describe of the same frame
//   BM_AreaFix        : locateByCorrelation (vision/area_fix.hpp), the
//                       orthorectification and the orientation correlation
// Report the ratios estimate / ORB and area fix / ORB (the machines are
// shared and noisy).
#include <benchmark/benchmark.h>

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
