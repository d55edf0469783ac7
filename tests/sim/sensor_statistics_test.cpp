#include "magvis/sim/flight_simulator.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "magvis/io/scenario_file.hpp"

namespace magvis::sim {
namespace {
TEST(SensorStatistics, Probe) {
  auto s0 = io::readScenario(std::string(MAGVIS_SOURCE_DIR) + "/scenarios/default.yaml");
  ASSERT_TRUE(s0.ok());
  for (double rate : {10.0, 20.0}) {
    Scenario s = *s0;
    s.trajectory.rate_Hz = rate;
    s.trajectory.start_heading_deg = 0;
    PlanItem rt;
    rt.type = PlanItemType::kRacetrack;
    rt.to.north_m = 6000; rt.to.east_m = 6000;
    rt.length_m = 6000; rt.width_m = 2000; rt.laps = 1000; rt.alt_m = 300; rt.speed_m_s = 60;
    s.trajectory.items = {rt};
    s.duration_s = 3600;
    auto m = mag::synthesizeMap(s.map.synthetic);
    ASSERT_TRUE(m.ok());
    auto w = buildWorld(s, *m, mag::MainField::dipoleFallback(), "synthetic");
    ASSERT_TRUE(w.ok()) << w.error().message;
    SimulationSink sink;
    const auto t0 = std::chrono::steady_clock::now();
    auto r = simulate(s, *w, sink);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(r.ok()) << r.error().message;
    std::printf("rate %g: %.0f s, %llu imu, %.3f s wall, fixes %llu water %llu forest %llu cloud %llu\n", rate, r->duration_s,
                (unsigned long long)r->imu, wall, (unsigned long long)r->fixes, (unsigned long long)r->outage_water,
                (unsigned long long)r->outage_forest, (unsigned long long)r->outage_cloud);
  }
}
}  // namespace
}  // namespace magvis::sim
