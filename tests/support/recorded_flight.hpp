#pragma once
// A simulated flight of the default scenario recorded as the engine's sample
// stream, in time order, for engine tests.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "magvis/config/scenario_file.hpp"
#include "magvis/engine/engine.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/sim/flight_simulator.hpp"

namespace magvis::test {

struct RecordedFlight {
  std::vector<engine::Sample> samples;
  ins::NavState start;
  sim::SimulationWorld world;
  sim::Scenario scenario;
};

/// `duration_s` of the default plan with the IMU at `imu_rate_Hz`, every
/// stream recorded in the order the simulator emits it.
inline RecordedFlight recordFlight(const std::string& source_dir, double duration_s, double imu_rate_Hz) {
  auto sc = config::readScenario(source_dir + "/scenarios/default.yaml");
  EXPECT_TRUE(sc.ok());
  sim::Scenario s = *sc;
  s.duration_s = duration_s;
  s.trajectory.rate_Hz = imu_rate_Hz;
  s.truth_rate_Hz = 10.0;
  s.camera.enabled = false;
  auto map = mag::synthesizeMap(s.map.synthetic);
  auto w = sim::buildWorld(s, *map, mag::MainField::dipoleFallback(), "synthetic");
  struct Sink : sim::SimulationSink {
    std::vector<engine::Sample>* out;
    void imu(const ImuSample& m) override { out->emplace_back(m); }
    void scalarMag(const ScalarMagSample& m, const sim::ScalarMagTerms&) override { out->emplace_back(m); }
    void vectorMag(const VectorMagSample& m, const Vec3&, const Vec3&) override { out->emplace_back(m); }
    void baro(const BaroSample& b, double, double) override { out->emplace_back(b); }
    void fix(const PositionFix& f) override { out->emplace_back(f); }
  } sink;
  RecordedFlight r{{}, sim::FlightSynthesizer(w->route, s.trajectory).truth(), *w, s};
  sink.out = &r.samples;
  EXPECT_TRUE(sim::simulate(s, *w, sink).ok());
  return r;
}

/// An engine on a flight recorded at 100 Hz: its start, world, IMU error
/// model and true Tolles-Lawson coefficients, with `o` otherwise.
inline std::unique_ptr<engine::Engine> makeEngine(const RecordedFlight& f, engine::EngineOptions o) {
  o.imu_period_s = 0.01;
  o.navigator.imu = f.scenario.imu.errors;
  auto e = std::make_unique<engine::Engine>(f.start, o, f.world.maps,
                                            std::make_shared<mag::MainField>(f.world.main_field));
  EXPECT_TRUE(e->setCompensation(mag::TlModel{mag::TlTerms{}, 50000.0, mag::TlDerivative::kBackward},
                                 f.world.tl_coefficients, Time::fromSeconds(0.1), false)
                  .ok());
  return e;
}

}  // namespace magvis::test
