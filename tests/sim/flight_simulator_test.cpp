#include "magvis/sim/flight_simulator.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/ins/nav_error.hpp"
#include "magvis/io/scenario_file.hpp"

namespace magvis::sim {

namespace c = magvis::constants;

namespace {

std::string scenarioPath() { return std::string(MAGVIS_SOURCE_DIR) + "/scenarios/default.yaml"; }

Scenario defaultScenario() {
  auto s = io::readScenario(scenarioPath());
  EXPECT_TRUE(s.ok()) << (s ? "" : s.error().message);
  return *s;
}

struct World {
  Scenario scenario;
  mag::Map map;
  SimulationWorld world;
};

World makeWorld(Scenario s) {
  auto m = mag::synthesizeMap(s.map.synthetic);
  EXPECT_TRUE(m.ok());
  auto w = buildWorld(s, *m, mag::MainField::dipoleFallback(), "synthetic");
  EXPECT_TRUE(w.ok()) << (w ? "" : w.error().message);
  return World{s, *m, *w};
}

// Collects everything (small scenarios only).
struct Recorder : SimulationSink {
  std::vector<ImuSample> imus;
  std::vector<TruthSample> truths;
  std::vector<ins::NavState> ins;
  std::vector<ScalarMagSample> scalars;
  std::vector<ScalarMagTerms> terms;
  std::vector<VectorMagSample> vectors;
  std::vector<Vec3> earth_b, aircraft_b;
  std::vector<BaroSample> baros;
  std::vector<double> baro_bias;
  std::vector<PositionFix> fixes;
  std::vector<TruthSample> fix_truth;
  std::vector<std::pair<Time, FixOutageReason>> outages;
  TruthSample last_truth;
  void imu(const ImuSample& m) override { imus.push_back(m); }
  void truth(const TruthSample& t, const Vec3&, const ins::NavState& i, std::size_t) override {
    truths.push_back(t);
    ins.push_back(i);
    last_truth = t;
  }
  void scalarMag(const ScalarMagSample& s, const ScalarMagTerms& t) override {
    scalars.push_back(s);
    terms.push_back(t);
  }
  void vectorMag(const VectorMagSample& s, const Vec3& e, const Vec3& a) override {
    vectors.push_back(s);
    earth_b.push_back(e);
    aircraft_b.push_back(a);
  }
  void baro(const BaroSample& b, double, double bias) override {
    baros.push_back(b);
    baro_bias.push_back(bias);
  }
  void fix(const PositionFix& f) override { fixes.push_back(f); }
  void fixOutage(Time t, FixOutageReason r) override { outages.emplace_back(t, r); }
};

}  // namespace

// The default scenario with a perfect IMU: our own strapdown mechanization
// run on the synthesized increments reproduces the truth to < 1 m after the
// whole flight (about an hour).
TEST(FlightSimulator, DefaultScenarioIsKinematicallyConsistent) {
  Scenario s = defaultScenario();
  s.imu.errors = ins::perfect();
  s.position_fix.enabled = false;
  const World w = makeWorld(s);
  struct Last : SimulationSink {
    TruthSample truth_;
    ins::NavState ins_;
    double worst = 0.0;
    void truth(const TruthSample& t, const Vec3&, const ins::NavState& i, std::size_t) override {
      truth_ = t;
      ins_ = i;
      ins::NavState tr;
      tr.t = t.t;
      tr.lla = {t.lat_rad, t.lon_rad, t.h_m};
      tr.v_eb_n = t.v_eb_n;
      tr.q_n_b = t.q_n_b;
      const auto e = ins::navError(tr, i);
      worst = std::max(worst, e.dp_n.norm());
    }
  } sink;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = simulate(w.scenario, w.world, sink);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.ok()) << r.error().message;
  std::printf("default scenario: %.0f s of flight (%llu IMU samples) in %.1f s; worst INS error %.3f m\n",
              r->duration_s, static_cast<unsigned long long>(r->imu), wall, sink.worst);
  EXPECT_GT(r->duration_s, 3000.0);
  EXPECT_LT(r->duration_s, 4500.0);
  EXPECT_LT(sink.worst, 1.0);
}

}  // namespace magvis::sim
