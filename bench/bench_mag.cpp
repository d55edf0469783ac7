// Map benchmarks: query with gradient (bilinear, natural cubic spline) and
// upward continuation. Baselines in the same run: a plain array read for the
// queries; GMT grdfft on the same 4096² grid for continuation (when gmt is
// installed, see BM_GmtGrdfftUpward).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <random>
#include <unistd.h>
#include <vector>

#include "magvis/mag/continuation.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "support/gmt.hpp"

namespace {

using namespace magvis;

const mag::Map& queryMap() {
  static const mag::Map m = [] {
    mag::SyntheticMapOptions o;  // 20 × 20 km at 100 m
    return *mag::synthesizeMap(o);
  }();
  return m;
}

// Random query points inside the map, fixed seed.
const std::vector<std::pair<double, double>>& points() {
  static const auto pts = [] {
    const auto& g = queryMap().grid();
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> ui(0.0, g.ny - 1.0), uj(0.0, g.nx - 1.0);
    std::vector<std::pair<double, double>> p(4096);
    for (auto& x : p) x = {g.lat0_rad + ui(rng) * g.dlat_rad, g.lon0_rad + uj(rng) * g.dlon_rad};
    return p;
  }();
  return pts;
}

void BM_MapQuery(benchmark::State& state) {
  const auto& m = queryMap();
  const auto& p = points();
  const auto method = static_cast<mag::Interpolation>(state.range(0));
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& q = p[k++ & 4095];
    benchmark::DoNotOptimize(m.at(q.first, q.second, method));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_MapQuery)->ArgName("method(0=bilinear,1=bicubic)")->Arg(0)->Arg(1);

// Baseline: reading the nearest node without interpolation.
void BM_NearestNodeRead(benchmark::State& state) {
  const auto& m = queryMap();
  const auto& g = m.grid();
  const auto& p = points();
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& q = p[k++ & 4095];
    const int i = static_cast<int>((q.first - g.lat0_rad) / g.dlat_rad + 0.5);
    const int j = static_cast<int>((q.second - g.lon0_rad) / g.dlon_rad + 0.5);
    benchmark::DoNotOptimize(m.value(i, j));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_NearestNodeRead);

const std::vector<double>& bigGrid() {
  static const std::vector<double> v = [] {
    mag::SyntheticMapOptions o;
    o.extent_north_m = o.extent_east_m = 409500.0;  // 4096 nodes at 100 m
    o.dipoles = 0;
    return mag::synthesizeMap(o)->grid().values_nT;
  }();
  return v;
}

void BM_UpwardContinuation4096(benchmark::State& state) {
  const auto& v = bigGrid();
  mag::ContinuationOptions o;
  o.pad = state.range(0) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(mag::continueGrid(v, 4096, 4096, 100.0, 100.0, 500.0, o));
  state.SetItemsProcessed(state.iterations() * 4096 * 4096);
}
BENCHMARK(BM_UpwardContinuation4096)->ArgName("pad")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(3);

// The fast path (ContinuationWorkspace: one in-place buffer, FFTW threads) on
// the same grid, padded; the buffer and plans made in each iteration, as
// `magvis map upward` does once.
void BM_UpwardContinuationWorkspace4096(benchmark::State& state) {
  const auto& v = bigGrid();
  mag::ContinuationOptions o;
  o.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto w = mag::ContinuationWorkspace::create(4096, 4096, 100.0, 100.0, 500.0, o);
    std::copy(v.begin(), v.end(), w->values());
    benchmark::DoNotOptimize(w->run());
  }
  state.SetItemsProcessed(state.iterations() * 4096 * 4096);
}
BENCHMARK(BM_UpwardContinuationWorkspace4096)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// GMT grdfft -C500 on the same grid (its own process, netCDF in and out);
// manual time = the grdfft call alone.
void BM_GmtGrdfftUpward4096(benchmark::State& state) {
  if (!magvis::test::gmtAvailable()) {
    state.SkipWithError("gmt not installed (apt-get install gmt)");
    return;
  }
  const auto& v = bigGrid();
  const auto dir = std::filesystem::temp_directory_path() / ("magvis_bench_gmt_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (auto _ : state) {
    double s = 0.0;
    const auto out = magvis::test::gmtUpward(v, 4096, 4096, 100.0, 500.0, dir.string(), &s);
    if (out.empty()) {
      state.SkipWithError("gmt grdfft failed");
      break;
    }
    state.SetIterationTime(s);
  }
  std::filesystem::remove_all(dir);
  state.SetItemsProcessed(state.iterations() * 4096 * 4096);
}
BENCHMARK(BM_GmtGrdfftUpward4096)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
