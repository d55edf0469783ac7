// Tolles-Lawson benchmarks on a seeded calibration box (sim::CalibrationFlight),
// repeated to 100k samples for the batch cases.
//   BM_TlStreamingCentral / Backward : one sample through TlCompensator::push
//   BM_TlBatchPerSample              : baseline — tlAircraftField over the
//                                      record, reported per sample
//   BM_TlDesignMatrix100k            : A for 100k samples (18 terms)
//   BM_TlFit100k                     : the whole calibration fit on 100k samples
//                                      (A, zero-phase band-pass of 19 signals,
//                                      QR ridge solve, condition numbers)
//   BM_TlRidgeQr100k / BM_TlRidgeNormal100k : the solve alone, by QR of [A; √λI]
//                                      (ours) and by the normal equations with
//                                      LU (MagNav.jl's linreg), as a baseline
#include <benchmark/benchmark.h>

#include <Eigen/LU>

#include "magvis/mag/tolles_lawson.hpp"
#include "magvis/sim/calibration_flight.hpp"

namespace {

using namespace magvis;

struct Data {
  VecX x, y, z, s, t;
};

const Data& data(Eigen::Index n) {
  static Data d;
  if (d.s.size() == n) return d;
  const mag::MainField field = mag::MainField::dipoleFallback();
  const auto f = sim::simulateCalibrationFlight(sim::CalibrationBoxOptions{}, field, mag::TlModel{},
                                                sim::exampleTlCoefficients());
  const Eigen::Index m = f.t_s.size();
  d.x.resize(n), d.y.resize(n), d.z.resize(n), d.s.resize(n), d.t.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index k = i % m;  // repeats the box (time keeps increasing)
    d.x[i] = f.flux_x_nT[k];
    d.y[i] = f.flux_y_nT[k];
    d.z[i] = f.flux_z_nT[k];
    d.s[i] = f.scalar_nT[k];
    d.t[i] = 0.1 * static_cast<double>(i);
  }
  return d;
}

void streaming(benchmark::State& state, mag::TlDerivative scheme) {
  const Data& d = data(100000);
  mag::TlModel model;
  model.derivative = scheme;
  auto comp = mag::TlCompensator::create(model, sim::exampleTlCoefficients(), Time::fromSeconds(0.1), false).value();
  Eigen::Index i = 0;
  std::int64_t t_ns = 0;
  for (auto _ : state) {
    auto o = comp.push(Time::fromNanoseconds(t_ns), Vec3(d.x[i], d.y[i], d.z[i]), d.s[i]);
    benchmark::DoNotOptimize(o);
    t_ns += 100000000;
    if (++i == d.s.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_TlStreamingCentral(benchmark::State& state) { streaming(state, mag::TlDerivative::kCentral); }
void BM_TlStreamingBackward(benchmark::State& state) { streaming(state, mag::TlDerivative::kBackward); }

void BM_TlBatchPerSample(benchmark::State& state) {
  const Data& d = data(100000);
  const VecX coef = sim::exampleTlCoefficients();
  for (auto _ : state) {
    VecX a = mag::tlAircraftField(d.x, d.y, d.z, d.s, mag::TlModel{}, false, coef);
    benchmark::DoNotOptimize(a.data());
  }
  state.SetItemsProcessed(state.iterations() * d.s.size());
}

void BM_TlDesignMatrix100k(benchmark::State& state) {
  const Data& d = data(100000);
  for (auto _ : state) {
    MatX A = mag::tlDesignMatrix(d.x, d.y, d.z, VecX(), mag::TlModel{});
    benchmark::DoNotOptimize(A.data());
  }
  state.SetItemsProcessed(state.iterations() * d.s.size());
}

void BM_TlFit100k(benchmark::State& state) {
  const Data& d = data(100000);
  for (auto _ : state) {
    auto fit = mag::fitTollesLawson(d.x, d.y, d.z, d.s, mag::TlFitOptions{});
    benchmark::DoNotOptimize(fit);
  }
  state.SetItemsProcessed(state.iterations() * d.s.size());
}

const MatX& designMatrix() {
  static const MatX A = mag::tlDesignMatrix(data(100000).x, data(100000).y, data(100000).z, VecX(), mag::TlModel{});
  return A;
}

void BM_TlRidgeQr100k(benchmark::State& state) {
  const MatX& A = designMatrix();
  const VecX& y = data(100000).s;
  for (auto _ : state) {
    VecX c = mag::ridgeSolve(A, y, 1e-6);
    benchmark::DoNotOptimize(c.data());
  }
}

void BM_TlRidgeNormal100k(benchmark::State& state) {
  const MatX& A = designMatrix();
  const VecX& y = data(100000).s;
  for (auto _ : state) {
    const MatX N = A.transpose() * A + 1e-6 * MatX::Identity(A.cols(), A.cols());
    VecX c = N.partialPivLu().solve(A.transpose() * y);
    benchmark::DoNotOptimize(c.data());
  }
}

}  // namespace

BENCHMARK(BM_TlStreamingCentral);
BENCHMARK(BM_TlStreamingBackward);
BENCHMARK(BM_TlBatchPerSample)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TlDesignMatrix100k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TlFit100k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TlRidgeQr100k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TlRidgeNormal100k)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
