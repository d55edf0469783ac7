// MagNav.jl 18-state dynamics against MagNav's own test vectors (pinson.h5).
#include "magvis/ins/magnav_compat.hpp"

#include <gtest/gtest.h>

#include <cstdio>

#include "magvis/core/assert.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/io/h5.hpp"
#include "support/test_data.hpp"

namespace magvis::ins::magnav {

namespace {

MatX toMatrix(const io::H5Array& a) {
  MatX M(static_cast<Eigen::Index>(a.dims[0]), static_cast<Eigen::Index>(a.dims[1]));
  for (std::size_t i = 0; i < a.dims[0]; ++i)
    for (std::size_t j = 0; j < a.dims[1]; ++j)
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = a.at({i, j});
  return M;
}

double relFrobenius(const MatX& A, const MatX& ref) { return (A - ref).norm() / ref.norm(); }

}  // namespace

TEST(MagnavCompatConformance, PinsonAndPhiMatchReference) {
  MAGVIS_TEST_DATA(pinson_path, "magnavjl/pinson.h5");
  MAGVIS_TEST_DATA(traj_path, "magnavjl/traj.h5");
  MAGVIS_TEST_DATA(params_path, "magnavjl/params.h5");
  auto ref = io::H5File::open(pinson_path);
  auto traj = io::H5File::open(traj_path);
  auto params = io::H5File::open(params_path);
  ASSERT_TRUE(ref && traj && params);

  auto get0 = [&](const char* name) {
    auto a = traj->read(std::string("traj/") + name);
    EXPECT_TRUE(a) << a.error().message;
    return a->data[0];
  };
  Point p;
  p.lat_rad = get0("lat") * constants::kDegToRad;
  p.v_n = Vec3(get0("vn"), get0("ve"), get0("vd"));
  p.f_n = Vec3(get0("fn"), get0("fe"), get0("fd"));
  auto Cnb = traj->read("traj/Cnb");
  ASSERT_TRUE(Cnb);
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) p.C_n_b(static_cast<int>(i), static_cast<int>(j)) = Cnb->at({i, j, 0});
  Taus taus;
  taus.acc_tau_s = *params->readScalar("params/acc_tau");
  taus.gyro_tau_s = *params->readScalar("params/gyro_tau");
  taus.baro_tau_s = *params->readScalar("params/baro_tau");
  taus.fogm_tau_s = *params->readScalar("params/meas_tau");
  const double dt = *params->readScalar("params/dt");

  const MatX P17 = toMatrix(*ref->read("pinson_data/P17"));
  const MatX P18 = toMatrix(*ref->read("pinson_data/P18"));
  const MatX Phi = toMatrix(*ref->read("pinson_data/Phi"));
  const MatX F17 = pinsonF(17, p, taus), F18 = pinsonF(18, p, taus);
  EXPECT_LT(relFrobenius(F17, P17), 1e-8);
  EXPECT_LT(relFrobenius(F18, P18), 1e-8);
  EXPECT_LT(relFrobenius(pinsonPhi(18, p, dt, taus), Phi), 1e-8);
  std::printf("relative Frobenius error: F17 %.3g, F18 %.3g, Phi %.3g\n", relFrobenius(F17, P17),
              relFrobenius(F18, P18), relFrobenius(pinsonPhi(18, p, dt, taus), Phi));

  // Element by element: the reference was made at a point that differs from
  // traj.h5 sample 1 by ~2e-5° of latitude and ~2e-4 m/s of v_E (recovered from
  // its F[1,4] = 1/(R cos L)), so elements agree to ~3e-7 relative, not to
  // round-off. The documented element is the corrected -v_E/R² where the
  // reference has -v_E²/R².
  const double R = kEarthRadius;
  for (int i = 0; i < 18; ++i)
    for (int j = 0; j < 18; ++j) {
      if (i == 6 && j == 2) continue;
      EXPECT_NEAR(F18(i, j), P18(i, j), 1e-6 * std::abs(P18(i, j)) + 1e-15) << i << "," << j;
    }
  const double ve = p.v_n.y();
  EXPECT_NEAR(P18(6, 2) / (-ve * ve / (R * R)), 1.0, 1e-5);
  EXPECT_DOUBLE_EQ(F18(6, 2), -p.v_n.y() / (R * R));
}

TEST(MagnavCompat, QdIsMagnavDiagonal) {
  const MatX Qd = magnavQd(18, 0.1);
  EXPECT_EQ(Qd.rows(), 18);
  EXPECT_DOUBLE_EQ(Qd(3, 3), 0.000238 * 0.000238 * 0.1);
  EXPECT_DOUBLE_EQ(Qd(17, 17), 2.0 * 9.0 / 600.0 * 0.1);
  EXPECT_DOUBLE_EQ(Qd(9, 9), 2.0 / 3600.0 * 0.1);
  EXPECT_DOUBLE_EQ((Qd - MatX(Qd.diagonal().asDiagonal())).norm(), 0.0);
  EXPECT_THROW(magnavQd(15, 0.1), AssertionError);
}

}  // namespace magvis::ins::magnav
