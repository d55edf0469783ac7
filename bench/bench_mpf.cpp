// The marginalized particle filter's cost per magnetometer reading: one
// 0.1 s step (the 18-state Pinson Φ and Q_d at 0.1 s, predict, a scalar map
// update with the magnetometer bias and the map's error as linear states)
// for 2000 particles on 1 and 2 threads, against the ESKF's step on the same
// model in the same run. `x_realtime`: the flight's 0.1 s per step over the
// step's wall time (the real-time factor at a 10 Hz magnetometer).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/filter/eskf.hpp"
#include "magvis/filter/mpf.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/ins/pinson.hpp"

namespace {

using namespace magvis;

constexpr double kDt = 0.1;  // a 10 Hz magnetometer

struct Model {
  filter::StateMat Phi, Qd, P0;
  std::vector<double> grid;  // a 50 m grid of a smooth field over 40 km
  static constexpr int kN = 801;
  Model() {
    ins::PinsonPoint p;
    p.lat_rad = 0.7;
    p.h_m = 300.0;
    p.v_eb_n = Vec3(60.0, 5.0, 0.0);
    p.f_ib_n = Vec3(0.0, 0.0, -9.81);
    p.C_n_b = geo::eulerToDcm(0.0, 0.0, 0.1);
    const auto d = ins::pinsonDiscrete(p, ins::pinsonNoise(ins::tactical()), kDt);
    Phi.setIdentity();
    Qd.setZero();
    Phi.topLeftCorner<15, 15>() = d.Phi;
    Qd.topLeftCorner<15, 15>() = d.Qd;
    Phi(15, 15) = std::exp(-kDt / 600.0);
    Qd(15, 15) = 25.0 * (1.0 - Phi(15, 15) * Phi(15, 15));
    Qd(16, 16) = 1e-4;
    Phi(17, 17) = std::exp(-60.0 * kDt / 2000.0);
    Qd(17, 17) = 4.0 * (1.0 - Phi(17, 17) * Phi(17, 17));
    P0.setZero();
    P0.diagonal() << 4e6, 4e6, 100.0, 1.0, 1.0, 0.01, 1e-6, 1e-6, 1e-4, 1e-6, 1e-6, 1e-6, 1e-10, 1e-10, 1e-10, 25.0,
        4.0, 4.0;
    grid.resize(static_cast<std::size_t>(kN) * kN);
    for (int i = 0; i < kN; ++i)
      for (int j = 0; j < kN; ++j)
        grid[static_cast<std::size_t>(i) * kN + j] = 100.0 * std::sin(i * 0.031) * std::cos(j * 0.027) +
                                                     40.0 * std::sin(0.11 * (i + j));
  }
  double at(const Vec2& ne) const {
    const double u = std::fmin(std::fmax(ne.x() / 50.0 + 400.0, 0.0), kN - 1.001);
    const double v = std::fmin(std::fmax(ne.y() / 50.0 + 400.0, 0.0), kN - 1.001);
    const int i = static_cast<int>(u), j = static_cast<int>(v);
    const double fu = u - i, fv = v - j;
    const double* g = &grid[static_cast<std::size_t>(i) * kN + j];
    return (1 - fu) * ((1 - fv) * g[0] + fv * g[1]) + fu * ((1 - fv) * g[kN] + fv * g[kN + 1]);
  }
};

const Model& model() {
  static const Model m;
  return m;
}

void BM_MpfStep(benchmark::State& state) {
  const Model& m = model();
  filter::MpfOptions o;
  o.particles = static_cast<int>(state.range(0));
  o.threads = static_cast<int>(state.range(1));
  auto f = filter::MarginalizedParticleFilter::create(VecX::Zero(18), MatX(m.P0), 0, 1, o);
  if (!f) {
    state.SkipWithError(f.error().message.c_str());
    return;
  }
  const MatX Phi = m.Phi, Qd = m.Qd;
  MatX H = MatX::Zero(1, 18);
  H(0, 15) = H(0, 17) = 1.0;
  const MatX R = MatX::Identity(1, 1);
  Vec2 truth(0.0, 0.0);
  const Vec2 err(1500.0, -1200.0);
  int resampled = 0;
  for (auto _ : state) {
    truth += Vec2(6.0, 0.5);
    if (truth.x() > 15000.0) truth.x() = -15000.0;
    f->predict(Phi, Qd);
    VecX y(1);
    y << m.at(truth);
    const Vec2 nav = truth - err;
    auto u = f->update(
        y,
        [&](const Vec2& xn, VecX& g) {
          g = VecX::Constant(1, m.at(nav + xn));
          return true;
        },
        H, R);
    if (u && u->resampled) ++resampled;
  }
  state.counters["x_realtime"] = benchmark::Counter(static_cast<double>(state.iterations()) * kDt,
                                                    benchmark::Counter::kIsRate);
  state.counters["resampled_share"] = static_cast<double>(resampled) /
                                      static_cast<double>(std::max<benchmark::IterationCount>(state.iterations(), 1));
}
BENCHMARK(BM_MpfStep)->ArgNames({"particles", "threads"})->Args({2000, 1})->Args({2000, 2})->UseRealTime();

// The baseline: the ESKF's step on the same model (predict, a scalar update).
void BM_EskfStep(benchmark::State& state) {
  const Model& m = model();
  filter::Eskf k(m.P0);
  Mat<1, filter::st::kDim> H = Mat<1, filter::st::kDim>::Zero();
  H(0, 15) = H(0, 17) = 1.0;
  H(0, 0) = 0.1;  // a map gradient of 0.1 nT/m
  const Mat<1, 1> R = Mat<1, 1>::Identity();
  for (auto _ : state) {
    k.predict(m.Phi, m.Qd);
    benchmark::DoNotOptimize(k.update<1>(Vec<1>::Constant(0.1), H, R, 0.0));
    k.resetErrors();
  }
  state.counters["x_realtime"] = benchmark::Counter(static_cast<double>(state.iterations()) * kDt,
                                                    benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EskfStep)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
