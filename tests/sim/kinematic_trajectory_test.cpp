#include "magvis/sim/kinematic_trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/sim/profiles.hpp"

namespace magvis::sim {

namespace c = magvis::constants;

// A stationary IMU senses only gravity and Earth rate.
TEST(ImuSynthesizer, StationarySensesGravityAndEarthRate) {
  const geo::Lla p{45.0 * c::kDegToRad, 0.0, 0.0};
  ImuSynthesizer s(stationaryProfile(p, 10.0), milliseconds(10));
  const ImuSample imu = s.next();
  const double g = geo::gravityNed(p.lat_rad, 0.0).z();
  EXPECT_NEAR(imu.dv_b.z() / 0.01, -g, 1e-12);
  EXPECT_NEAR(imu.dv_b.head<2>().norm(), 0.0, 1e-12);
  EXPECT_NEAR((imu.dtheta_b / 0.01 - geo::earthRateNed(p.lat_rad)).norm(), 0.0, 1e-18);
  EXPECT_EQ(s.truth().t, milliseconds(10));
}

// A 2 g coordinated turn at 100 m/s: bank 60°, turn rate g tan φ / V, and the
// accelerometers see 2 g along body down.
TEST(ImuSynthesizer, CoordinatedTurnLoadFactorAndRate) {
  FlightProfile f;
  f.start = {0.5, 0.1, 1000.0};
  f.initial_speed_mps = 100.0;
  f.initial_bank_rad = bankForLoadFactor(2.0);
  f.segments = {{60.0, 100.0, 0.0, bankForLoadFactor(2.0), 0.0}};
  EXPECT_NEAR(f.initial_bank_rad, 60.0 * c::kDegToRad, 1e-12);
  ImuSynthesizer s(f, milliseconds(10));
  for (int i = 0; i < 100; ++i) s.next();
  const double yaw0 = geo::dcmToEuler(s.truth().C_n_b()).z();
  const ImuSample imu = s.next();
  const double yaw1 = geo::dcmToEuler(s.truth().C_n_b()).z();
  const double rate = c::kStandardGravity * std::tan(f.initial_bank_rad) / 100.0;
  EXPECT_NEAR((yaw1 - yaw0) / 0.01, rate, 1e-9);
  EXPECT_NEAR(-imu.dv_b.z() / 0.01 / c::kStandardGravity, 2.0, 0.01);
  EXPECT_NEAR(imu.dv_b.y() / 0.01, 0.0, 0.05);  // coordinated: little side force
  EXPECT_NEAR(s.truth().v_eb_n.norm(), 100.0, 1e-9);
}

// Position is the integral of velocity: straight east flight over 100 s.
TEST(ImuSynthesizer, PositionIntegratesVelocity) {
  FlightProfile f;
  f.start = {0.3, 0.0, 500.0};
  f.heading_rad = c::kPi / 2;
  f.initial_speed_mps = 200.0;
  f.segments = {{100.0, 200.0, 0.0, 0.0, 0.0}};
  ImuSynthesizer s(f, milliseconds(100));
  while (!s.done()) s.next();
  EXPECT_NEAR(s.truth().t.seconds(), 100.0, 1e-12);
  const double dlon = s.truth().lla.lon_rad;
  EXPECT_NEAR(dlon * geo::metresPerRadianLon(0.3, 500.0), 20000.0, 0.5);
  EXPECT_NEAR(s.truth().lla.h_m, 500.0, 1e-9);
}

}  // namespace magvis::sim
