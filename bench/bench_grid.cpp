// `magvis map grid` (mag/gridding.hpp) against GMT on the same survey: a
// 30 km × 30 km survey (north-south lines 400 m apart, east-west ties 4 km,
// a sample every 7 m: 260,000 samples) over a 25 m synthetic field, gridded
// to 100 m (301 × 301 nodes). Baselines in the same run:
//   BM_GmtSurface       GMT blockmean + surface -T0 on the same points (two
//                       processes; manual time = both calls, files excluded)
//   BM_MagvisGridOnly   magvis's minimum-curvature solve without levelling
//                       and without the holdout that calibrates the 1σ
//   BM_MagvisGridSurvey what `magvis map grid` does: levelling, the solve,
//                       the distances, the 1σ (a second solve without every
//                       other line)
// Compare BM_MagvisGridSurvey / BM_GmtSurface (the ratio the target
// is stated in); GMT does no levelling and no uncertainty.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <unistd.h>

#include "magvis/mag/gridding.hpp"
#include "support/gmt.hpp"
#include "support/survey.hpp"

namespace {

using namespace magvis;

const test::Survey& bigSurvey() {
  static const test::Survey s = [] {
    const mag::Map truth = test::surveyTruth(30000.0, 25.0, 2);
    test::SurveyPlan p;
    p.extent_m = 30000.0;
    p.noise_nT = 0.1;
    p.line_offset_nT = 3.0;
    return test::flySurvey(truth, p, 5);
  }();
  return s;
}

void BM_MagvisGridSurvey(benchmark::State& state) {
  const auto& s = bigSurvey();
  mag::GridOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(mag::gridSurvey(s.data, o));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.data.size()));
}
BENCHMARK(BM_MagvisGridSurvey)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_MagvisGridOnly(benchmark::State& state) {
  const auto& s = bigSurvey();
  mag::GridOptions o;
  o.level = false;
  o.calibrate_sigma = false;
  for (auto _ : state) benchmark::DoNotOptimize(mag::gridSurvey(s.data, o));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.data.size()));
}
BENCHMARK(BM_MagvisGridOnly)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_GmtSurface(benchmark::State& state) {
  if (!test::gmtAvailable()) {
    state.SkipWithError("gmt not installed (scripts/setup.sh installs it)");
    return;
  }
  const auto& s = bigSurvey();
  mag::GridOptions o;
  o.level = false;
  o.calibrate_sigma = false;
  auto r = mag::gridSurvey(s.data, o);  // for the same node geometry
  const mag::MapGrid& g = r->map.grid();
  std::vector<double> x, y;
  for (std::size_t k = 0; k < s.data.size(); ++k) {
    x.push_back((s.data.lon_rad[k] - g.lon0_rad) / g.dlon_rad * o.cell_m);
    y.push_back((s.data.lat_rad[k] - g.lat0_rad) / g.dlat_rad * o.cell_m);
  }
  const auto dir = std::filesystem::temp_directory_path() / ("magvis_bench_grid_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (auto _ : state) {
    double secs = 0.0;
    if (test::gmtSurface(x, y, s.data.value_nT, g.ny, g.nx, o.cell_m, dir.string(), &secs).empty()) {
      state.SkipWithError("gmt surface failed");
      break;
    }
    state.SetIterationTime(secs);
  }
  std::filesystem::remove_all(dir);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.data.size()));
}
BENCHMARK(BM_GmtSurface)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
