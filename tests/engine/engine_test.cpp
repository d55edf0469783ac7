#include "magvis/engine/engine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "magvis/config/scenario_file.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "magvis/sim/flight_simulator.hpp"
#include "support/recorded_flight.hpp"

namespace magvis::engine {

namespace {

// 300 s of the default plan at 100 Hz, every stream recorded in time order.
test::RecordedFlight record() { return test::recordFlight(MAGVIS_SOURCE_DIR, 300.0, 100.0); }

}  // namespace

// GIVEN a recorded flight with bad samples mixed in (NaN IMU, a repeated IMU
// time, a 0.5 s IMU gap, a NaN scalar, an unpaired scalar, a NaN fix)
// WHEN it is pushed through the engine
// THEN each bad sample is rejected with its reason, every sample is counted
// exactly once, a solution comes out per fused IMU sample and after the gap
// (flagged), and the run goes on.
TEST(Engine, EverySampleIsAccountedForAndBadOnesAreRejected) {
  const test::RecordedFlight r = record();
  EngineOptions o;
  o.imu_period_s = 0.01;
  o.navigator.imu = r.scenario.imu.errors;
  Engine e(r.start, o, r.world.maps, std::make_shared<mag::MainField>(r.world.main_field));
  ASSERT_TRUE(e.setCompensation(mag::TlModel{mag::TlTerms{}, 50000.0, mag::TlDerivative::kBackward},
                                r.world.tl_coefficients, Time::fromSeconds(0.1), false)
                  .ok());
  std::uint64_t solutions = 0, flagged = 0;
  e.onSolution([&](const Solution& x) {
    ++solutions;
    if (x.health & HealthFlag::kImuGap) ++flagged;
  });
  std::array<std::uint64_t, static_cast<std::size_t>(Sensor::kCount)> pushed{};
  int imu_seen = 0, scalar_seen = 0;
  bool extra_scalar_done = false;
  for (const Sample& s0 : r.samples) {
    Sample s = s0;
    if (auto* m = std::get_if<ImuSample>(&s)) {
      ++imu_seen;
      if (imu_seen == 1000) m->dv_b.x() = std::numeric_limits<double>::quiet_NaN();
      if (imu_seen > 15000 && imu_seen <= 15050) continue;  // the gap: 50 samples never arrive
    }
    if (auto* m = std::get_if<ScalarMagSample>(&s)) {
      ++scalar_seen;
      if (scalar_seen == 500) m->value_nT = std::numeric_limits<double>::infinity();
    }
    if (auto* f = std::get_if<PositionFix>(&s); f && f->t.seconds() > 100.0 && f->t.seconds() < 101.5)
      f->lat_rad = std::numeric_limits<double>::quiet_NaN();
    e.push(s);
    ++pushed[s.index()];
    if (imu_seen == 2000 && std::holds_alternative<ImuSample>(s)) {
      e.push(s);  // the same IMU sample again: a duplicate
      ++pushed[0];
    }
    if (!extra_scalar_done && scalar_seen == 800 && std::holds_alternative<VectorMagSample>(s)) {
      // A scalar sample with no vector partner, between two magnetometer epochs.
      ScalarMagSample lone;
      lone.t = std::get<VectorMagSample>(s).t + Time::fromSeconds(0.05);
      lone.value_nT = 50000.0;
      e.push(lone);
      ++pushed[1];
      extra_scalar_done = true;
    }
  }
  const Accounting a = e.accounting();
  for (std::size_t k = 0; k < pushed.size(); ++k)
    EXPECT_EQ(a.total(static_cast<Sensor>(k)), pushed[k]) << toString(static_cast<Sensor>(k));
  EXPECT_EQ(a.count(Sensor::kImu, Outcome::kNonFinite), 1u);
  EXPECT_EQ(a.count(Sensor::kImu, Outcome::kDuplicate), 1u);
  // The NaN sample left a one-period gap, the 50 missing samples a 0.5 s one.
  EXPECT_EQ(a.imu_gaps, 2u);
  EXPECT_NEAR(a.imu_gap_s, 0.51, 1e-9);
  EXPECT_EQ(flagged, 2u);
  EXPECT_EQ(a.count(Sensor::kScalarMag, Outcome::kNonFinite), 1u);
  // The lone scalar sample, and the two whose backward difference had no
  // previous sample (the first, and the first after the infinite one).
  EXPECT_EQ(a.count(Sensor::kScalarMag, Outcome::kNotCompensated), 3u);
  EXPECT_EQ(a.count(Sensor::kPositionFix, Outcome::kNonFinite), 1u);
  EXPECT_EQ(solutions, a.count(Sensor::kImu, Outcome::kFused));
  EXPECT_GT(a.count(Sensor::kScalarMag, Outcome::kFused), 2900u);
  // The run went on to the end with a sane solution.
  EXPECT_NEAR(e.navigator().state().t.seconds(), 300.0, 1e-9);
  EXPECT_LT(e.navigator().sigma().head<2>().norm(), 20.0);
}

}  // namespace magvis::engine

namespace magvis::engine {

namespace {
// An external INS in level flight at 100 m/s north-east, every 0.1 s.
InsSolutionSample externalAt(double t_s, double north_offset_m) {
  InsSolutionSample s;
  s.t = Time::fromSeconds(t_s);
  const double lat0 = 39.1 * constants::kDegToRad, lon0 = -95.3 * constants::kDegToRad, h = 300.0;
  s.v_eb_n = Vec3(70.7, 70.7, 0.0);
  s.lat_rad = lat0 + (70.7 * t_s + north_offset_m) / geo::metresPerRadianLat(lat0, h);
  s.lon_rad = lon0 + 70.7 * t_s / geo::metresPerRadianLon(lat0, h);
  s.h_m = h;
  s.q_n_b = Quat(geo::eulerToDcm(0.0, 0.0, constants::kPi / 4.0));
  s.f_ib_n = -geo::gravityNed(lat0, h);
  return s;
}
}  // namespace

// GIVEN the engine open loop on an external INS that is 30 m north of the truth
// WHEN only the INS comes in, THEN the solution is that INS exactly and IMU
// samples are rejected as disabled; WHEN a 3 m position fix of the truth comes
// in, THEN the solution moves to within 5 m of the truth and stays corrected on
// the following INS samples (the correction is kept, never fed back).
TEST(Engine, OpenLoopFollowsTheExternalInsAndKeepsItsCorrections) {
  EngineOptions o;
  o.imu_period_s = 0.1;
  o.navigator.loop = Loop::kOpen;
  o.navigator.init_pos_sigma_m = 50.0;
  auto map = mag::synthesizeMap(mag::SyntheticMapOptions{});
  ASSERT_TRUE(map.ok());
  auto stack = mag::MapStack::build(*map, {map->grid().alt_m, map->grid().alt_m + 100.0});
  ASSERT_TRUE(stack.ok());
  const InsSolutionSample first = externalAt(0.0, 30.0);
  ins::NavState start;
  start.t = first.t;
  start.lla = {first.lat_rad, first.lon_rad, first.h_m};
  start.v_eb_n = first.v_eb_n;
  start.q_n_b = first.q_n_b;
  Engine e(start, o, std::make_shared<const mag::MapStack>(std::move(*stack)),
           std::make_shared<mag::MainField>(mag::MainField::dipoleFallback()));
  std::uint64_t solutions = 0;
  e.onSolution([&](const Solution&) { ++solutions; });
  for (int k = 0; k <= 10; ++k) e.push(externalAt(0.1 * k, 30.0));
  const InsSolutionSample at1 = externalAt(1.0, 30.0);
  EXPECT_EQ(e.navigator().state().lla.lat_rad, at1.lat_rad);
  EXPECT_EQ(e.navigator().state().lla.lon_rad, at1.lon_rad);
  ImuSample imu;
  imu.t = Time::fromSeconds(1.05);
  imu.dt = Time::fromSeconds(0.01);
  e.push(imu);
  EXPECT_EQ(e.accounting().count(Sensor::kImu, Outcome::kDisabled), 1u);

  const InsSolutionSample truth = externalAt(1.0, 0.0);
  PositionFix f;
  f.t = truth.t;
  f.lat_rad = truth.lat_rad;
  f.lon_rad = truth.lon_rad;
  f.h_m = truth.h_m;
  f.cov_ned_m2 = Mat3::Identity() * 9.0;
  e.push(f);
  EXPECT_EQ(e.accounting().count(Sensor::kPositionFix, Outcome::kFused), 1u);
  const double m_lat = geo::metresPerRadianLat(truth.lat_rad, truth.h_m);
  EXPECT_LT(std::abs(e.navigator().state().lla.lat_rad - truth.lat_rad) * m_lat, 5.0);
  for (int k = 11; k <= 20; ++k) e.push(externalAt(0.1 * k, 30.0));
  const InsSolutionSample truth2 = externalAt(2.0, 0.0);
  EXPECT_LT(std::abs(e.navigator().state().lla.lat_rad - truth2.lat_rad) * m_lat, 5.0);
  EXPECT_GT(e.navigator().P()(0, 0), 0.0);
  EXPECT_EQ(solutions, 21u);
  EXPECT_EQ(e.accounting().count(Sensor::kInsSolution, Outcome::kFused), 21u);
}

}  // namespace magvis::engine
