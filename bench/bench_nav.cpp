// Navigator throughput on the default scenario (1 h, IMU 100 Hz, magnetometer
// 10 Hz, barometer 10 Hz, position fixes 1 Hz), recorded in memory first so
// only navigation is timed. Real-time factor = flight time / processing time.
//   BM_NavigatorMagAndFixes : strapdown + filter with every aid
//   BM_NavigatorMagOnly     : without fixes
//   BM_StrapdownOnly        : baseline, the same IMU stream through the INS alone
#include <benchmark/benchmark.h>

#include <variant>
#include <vector>

#include "magvis/engine/navigator.hpp"
#include "magvis/io/scenario_file.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/sim/flight_simulator.hpp"

namespace {

using namespace magvis;

struct Recorded {
  using Item = std::variant<ImuSample, ScalarMagSample, BaroSample, PositionFix>;
  std::vector<Item> items;
  std::vector<double> aircraft;  // per scalar sample, for ideal compensation
  ins::NavState start;
  std::shared_ptr<const mag::MapStack> maps;
  std::shared_ptr<const mag::MainField> field;
  double duration_s = 0.0;
  sim::Scenario scenario;
};

const Recorded& recorded() {
  static const Recorded r = [] {
    Recorded out;
    auto sc = io::readScenario(std::string(MAGVIS_SOURCE_DIR) + "/scenarios/default.yaml");
    sim::Scenario s = *sc;
    s.trajectory.rate_Hz = 100.0;
    s.truth_rate_Hz = 10.0;
    auto map = mag::synthesizeMap(s.map.synthetic);
    auto w = sim::buildWorld(s, *map, mag::MainField::dipoleFallback(), "synthetic");
    struct Sink : sim::SimulationSink {
      Recorded* r;
      void imu(const ImuSample& m) override { r->items.emplace_back(m); }
      void scalarMag(const ScalarMagSample& m, const sim::ScalarMagTerms& t) override {
        ScalarMagSample c = m;
        c.value_nT -= t.aircraft_nT;
        r->items.emplace_back(c);
      }
      void baro(const BaroSample& b, double, double) override { r->items.emplace_back(b); }
      void fix(const PositionFix& f) override { r->items.emplace_back(f); }
    } sink;
    sink.r = &out;
    out.start = sim::FlightSynthesizer(w->route, s.trajectory).truth();
    auto sum = sim::simulate(s, *w, sink);
    out.duration_s = sum->duration_s;
    out.maps = w->maps;
    out.field = std::make_shared<mag::MainField>(w->main_field);
    out.scenario = s;
    return out;
  }();
  return r;
}

void navigate(benchmark::State& state, bool fixes) {
  const Recorded& r = recorded();
  engine::NavigatorOptions o;
  o.imu = r.scenario.imu.errors;
  for (auto _ : state) {
    engine::Navigator nav(r.start, o, r.maps, r.field);
    for (const auto& it : r.items) {
      if (const auto* m = std::get_if<ImuSample>(&it))
        nav.imu(*m);
      else if (const auto* s = std::get_if<ScalarMagSample>(&it))
        benchmark::DoNotOptimize(nav.scalarMag(s->value_nT));
      else if (const auto* b = std::get_if<BaroSample>(&it))
        benchmark::DoNotOptimize(nav.baro(*b));
      else if (fixes)
        benchmark::DoNotOptimize(nav.fix(std::get<PositionFix>(it)));
    }
    benchmark::DoNotOptimize(nav.state());
  }
  state.counters["realtime_factor"] =
      benchmark::Counter(r.duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_NavigatorMagAndFixes(benchmark::State& state) { navigate(state, true); }
void BM_NavigatorMagOnly(benchmark::State& state) { navigate(state, false); }

void BM_StrapdownOnly(benchmark::State& state) {
  const Recorded& r = recorded();
  for (auto _ : state) {
    ins::Strapdown ins(r.start);
    for (const auto& it : r.items)
      if (const auto* m = std::get_if<ImuSample>(&it)) ins.step(*m);
    benchmark::DoNotOptimize(ins.state());
  }
  state.counters["realtime_factor"] =
      benchmark::Counter(r.duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_NavigatorMagAndFixes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NavigatorMagOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StrapdownOnly)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
