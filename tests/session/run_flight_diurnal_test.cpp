// `magvis run --diurnal base_station` on a simulated flight: the base
// station's record, subtracted from the scalar magnetometer, removes the
// temporal variation the filter's bias would otherwise have to follow.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "magvis/config/scenario_file.hpp"
#include "magvis/session/run_flight.hpp"
#include "magvis/session/run_scenario.hpp"
#include "magvis/session/simulate_tools.hpp"

namespace magvis::session {
namespace {

// The embedded default at 100 Hz, truth at 10 Hz, no camera.
sim::Scenario defaultAt100Hz() {
  auto sc = config::readScenario(std::string(MAGVIS_SOURCE_DIR) + "/scenarios/default.yaml");
  EXPECT_TRUE(sc) << sc.error().message;
  sim::Scenario s = *sc;
  s.trajectory.rate_Hz = 100.0;
  s.truth_rate_Hz = 10.0;
  s.camera.enabled = false;
  return s;
}

class RunDiurnal : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("magvis_diurnal_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // defaultAt100Hz(); the temporal variation a strong FOGM (6 nT, 600 s) and
  // the diurnal (10 nT); `base` the base station on. Written to `name`.
  std::string simulate(const std::string& name, bool base) {
    sim::Scenario s = defaultAt100Hz();
    s.scalar_mag.temporal_fogm_sigma_nT = 6.0;
    s.base_station.enabled = base;
    auto setup = setUpSimulation(s, name);
    EXPECT_TRUE(setup) << setup.error().message;
    SimulationFiles f;
    f.flight = path(name);
    auto r = simulateToFiles(*setup, f);
    EXPECT_TRUE(r) << r.error().message;
    return f.flight;
  }

  Result<RunResult> run(const std::string& flight, const std::string& diurnal) {
    FlightRunOptions o;
    o.flight = flight;
    o.calibrate_s = std::pair{284.1, 718.1};
    o.mag_from_s = 718.1;
    o.fixes_until_s = 718.1;
    o.diurnal = diurnal;
    return runFlight(o);
  }

  std::filesystem::path dir_;
};

// GIVEN an hour's flight whose magnetometer sees 6 nT of FOGM temporal
//       variation and 10 nT of diurnal, with a base station 36 km away
// WHEN it is run without and with --diurnal base_station
// THEN with the station the mag-only DRMS after the GNSS loss is at least
//      15 % lower (seed 1: 26.7 m → 11.5 m) and summary.json says what was
//      subtracted.
TEST_F(RunDiurnal, TheBaseStationRemovesTheTemporalVariation) {
  const std::string f = simulate("flight.h5", true);
  auto without = run(f, "");
  auto with = run(f, "base_station");
  ASSERT_TRUE(without) << without.error().message;
  ASSERT_TRUE(with) << with.error().message;
  const double a = without->lanes.front().eval.errors.drms(), b = with->lanes.front().eval.errors.drms();
  std::printf("mag-only DRMS after the loss: %.2f m without the base station, %.2f m with it\n", a, b);
  EXPECT_LT(b, 0.85 * a);
  bool said = false;
  for (const auto& [k, v] : with->labels)
    said = said || (k == "diurnal" && v.find("readings subtracted, datum") != std::string::npos);
  EXPECT_TRUE(said);
  for (const auto& [k, v] : without->labels) EXPECT_NE(k, "diurnal");
}

// A flight without a record, and a name other than base_station, are errors
// that say what --diurnal takes.
TEST_F(RunDiurnal, RefusesAFlightWithoutARecordOrAnotherName) {
  const std::string f = simulate("plain.h5", false);
  auto none = run(f, "base_station");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("has no /base_station record"), std::string::npos) << none.error().message;
  auto other = run(f, "diurnal");
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("takes base_station"), std::string::npos) << other.error().message;
}

// GIVEN the default scenario flown by runScenario (magvis demo: 100 Hz, no
//       camera, the simulator's stand-in fixes, 1500 s; 3 nT of FOGM temporal
//       variation and 10 nT of diurnal), with and without its base station
// WHEN the session navigates it, the base station interpolated to each
//      magnetometer reading (the flight one reading behind)
// THEN the mag-only DRMS after the GNSS loss is at least 10 % lower with the
//      station (13.50 m → 11.04 m), the χ² gate refuses under 0.5 % of the
//      magnetometer updates (4 of 7818; holding the latest reading instead
//      steps the correction each second: 106 of 7818 refused here, at 10.26 m),
//      and the result says how the station was used.
TEST(RunScenarioDiurnal, TheBaseStationIsInterpolatedToEachReading) {
  sim::Scenario s = defaultAt100Hz();
  s.duration_s = 1500.0;
  ScenarioRunOptions o;
  o.fixes = Fixes::kStandIn;
  double drms[2] = {0.0, 0.0};
  for (int base = 0; base < 2; ++base) {
    s.base_station.enabled = base == 1;
    auto r = runScenario(s, o);
    ASSERT_TRUE(r) << r.error().message;
    const LaneResult* mag = nullptr;
    for (const LaneResult& l : r->lanes)
      if (l.key == "mag_only") mag = &l;
    ASSERT_NE(mag, nullptr);
    drms[base] = mag->eval.errors.drms();
    const double n = static_cast<double>(mag->eval.nis.count());
    const double gated = n - static_cast<double>(mag->eval.nis_accepted.count());
    std::printf("base station %s: mag-only DRMS %.2f m, %.0f of %.0f updates gated, NIS %.3f (accepted %.3f)\n",
                base ? "on" : "off", drms[base], gated, n, mag->eval.nis.mean(), mag->eval.nis_accepted.mean());
    ASSERT_GT(n, 5000.0);
    if (base == 0) continue;
    EXPECT_LT(gated, 0.005 * n);
    bool said = false;
    for (const auto& [k, v] : r->labels) said = said || (k == "diurnal" && v.find("interpolated") != std::string::npos);
    EXPECT_TRUE(said);
  }
  EXPECT_LT(drms[1], 0.9 * drms[0]);
}

}  // namespace
}  // namespace magvis::session
