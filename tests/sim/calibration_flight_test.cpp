#include "magvis/sim/calibration_flight.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "magvis/core/constants.hpp"

namespace magvis::sim {

namespace {
double stdev(const VecX& x) {
  return std::sqrt((x.array() - x.mean()).square().sum() / static_cast<double>(x.size() - 1));
}
}  // namespace

TEST(CalibrationFlight, BoxGeometryAttitudeAndSensorNoise) {
  const mag::MainField field = mag::MainField::dipoleFallback();
  CalibrationBoxOptions o;
  const auto f = simulateCalibrationFlight(o, field, mag::TlModel{}, exampleTlCoefficients());
  // 4 legs of (2·10 + 3·3·6) s and 3 turns of 60 s.
  EXPECT_DOUBLE_EQ(calibrationBoxDuration(o), 4 * 74.0 + 180.0);
  ASSERT_EQ(f.size(), 4761u);
  using constants::kRadToDeg;
  EXPECT_NEAR(f.pitch_rad.cwiseAbs().maxCoeff() * kRadToDeg, 5.0, 0.01);
  // Roll: ±10° manoeuvres on the first leg; the turns peak at 3°/s, a bank of
  // atan(100 m/s · 3°/s / g) = 28.1°.
  EXPECT_NEAR(f.roll_rad.head(740).cwiseAbs().maxCoeff() * kRadToDeg, 10.0, 0.01);
  const double bank = std::atan(100.0 * 3.0 * constants::kDegToRad / constants::kStandardGravity) * kRadToDeg;
  EXPECT_NEAR(f.roll_rad.cwiseAbs().maxCoeff() * kRadToDeg, bank, 0.01);
  // The box closes on four headings: the last leg flies west (270°).
  EXPECT_NEAR(std::remainder(f.yaw_rad[f.t_s.size() - 1] * kRadToDeg - 270.0, 360.0), 0.0, 1e-9);
  // Fluxgate and scalar noise have the configured σ (±10 %).
  EXPECT_NEAR(stdev(f.flux_x_nT - f.true_x_nT), o.flux_noise_nT, 0.1 * o.flux_noise_nT);
  EXPECT_NEAR(stdev(f.flux_z_nT - f.true_z_nT), o.flux_noise_nT, 0.1 * o.flux_noise_nT);
  const VecX scalar_noise = f.scalar_nT - f.main_nT - f.anomaly_nT - f.aircraft_nT;
  EXPECT_NEAR(stdev(scalar_noise), o.scalar_noise_nT, 0.1 * o.scalar_noise_nT);
  // The true body field has the main-field magnitude.
  for (Eigen::Index i = 0; i < f.t_s.size(); i += 97)
    EXPECT_NEAR(Vec3(f.true_x_nT[i], f.true_y_nT[i], f.true_z_nT[i]).norm(), f.main_nT[i], 1e-6);
  // Several hundred nT of aircraft field.
  EXPECT_GT(f.aircraft_nT.cwiseAbs().maxCoeff(), 200.0);
  EXPECT_LT(f.aircraft_nT.cwiseAbs().maxCoeff(), 1000.0);
}

TEST(CalibrationFlight, SameSeedSameDataOtherSeedOtherNoise) {
  const mag::MainField field = mag::MainField::dipoleFallback();
  CalibrationBoxOptions o;
  const auto a = simulateCalibrationFlight(o, field, mag::TlModel{}, exampleTlCoefficients());
  const auto b = simulateCalibrationFlight(o, field, mag::TlModel{}, exampleTlCoefficients());
  EXPECT_EQ(a.scalar_nT, b.scalar_nT);
  EXPECT_EQ(a.flux_y_nT, b.flux_y_nT);
  o.seed = 2;
  const auto c = simulateCalibrationFlight(o, field, mag::TlModel{}, exampleTlCoefficients());
  EXPECT_GT((a.scalar_nT - c.scalar_nT).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_EQ(a.aircraft_nT, c.aircraft_nT);
}

}  // namespace magvis::sim
