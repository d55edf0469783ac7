#include "magvis/geo/attitude.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "magvis/io/h5.hpp"
#include "support/test_data.hpp"

namespace magvis::geo {

TEST(Attitude, EulerRoundTripAndAxes) {
  const Vec3 e(0.3, -0.4, 2.5);
  const Mat3 C = eulerToDcm(e.x(), e.y(), e.z());
  EXPECT_NEAR((C * C.transpose() - Mat3::Identity()).norm(), 0.0, 1e-15);
  EXPECT_NEAR(C.determinant(), 1.0, 1e-15);
  EXPECT_NEAR((dcmToEuler(C) - e).norm(), 0.0, 1e-14);
  // Pure yaw of 90°: body forward points east.
  const Vec3 fwd = eulerToDcm(0, 0, M_PI / 2) * Vec3::UnitX();
  EXPECT_NEAR((fwd - Vec3::UnitY()).norm(), 0.0, 1e-15);
  // Pure pitch up 10°: forward has a negative down component.
  EXPECT_LT((eulerToDcm(0, 0.1745, 0) * Vec3::UnitX()).z(), 0.0);
  // Pure roll right 30°: the right wing points down.
  EXPECT_GT((eulerToDcm(0.5236, 0, 0) * Vec3::UnitY()).z(), 0.0);
}

TEST(Attitude, RotationVectorAndQuaternionAgree) {
  for (const Vec3& phi : {Vec3(1e-10, -2e-10, 3e-10), Vec3(0.1, 0.2, -0.3), Vec3(2.0, -1.0, 0.5)}) {
    const Mat3 C = rotationVectorToDcm(phi);
    const Mat3 Cq = rotationVectorToQuat(phi).toRotationMatrix();
    const Mat3 Caa = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
    EXPECT_NEAR((C - Cq).norm(), 0.0, 1e-15);
    EXPECT_NEAR((C - Caa).norm(), 0.0, 1e-15);
    if (phi.norm() > 1e-6) {
      EXPECT_NEAR((dcmToRotationVector(C) - phi).norm(), 0.0, 1e-13);
    }
  }
}

TEST(Attitude, TiltApplyRemoveAndMeasure) {
  const Mat3 C = eulerToDcm(0.1, 0.2, 0.3);
  const Vec3 psi(1e-3, -2e-3, 4e-3);
  const Mat3 Chat = applyTilt(C, psi);
  // Small-angle form Ĉ ≈ (I - [ψ×]) C, to second order.
  EXPECT_NEAR((Chat - (Mat3::Identity() - skew(psi)) * C).norm(), 0.0, 2e-5);
  EXPECT_NEAR((removeTilt(Chat, psi) - C).norm(), 0.0, 1e-15);
  EXPECT_NEAR((tiltBetween(Chat, C) - psi).norm(), 0.0, 1e-15);
}

TEST(Attitude, OrthonormalizeRestoresRotation) {
  Mat3 C = eulerToDcm(0.4, 0.1, -1.0);
  const Mat3 C0 = C;
  C(0, 1) += 1e-6;
  C(2, 2) -= 2e-6;
  const Mat3 R = orthonormalize(C);
  EXPECT_NEAR((R * R.transpose() - Mat3::Identity()).norm(), 0.0, 1e-14);
  EXPECT_NEAR((R - C0).norm(), 0.0, 3e-6);
}

// MagNav.jl test_dcm.mat: euler2dcm (:body2nav) and correct_Cnb, to 1e-12.
TEST(AttitudeConformance, MagnavDcm) {
  MAGVIS_TEST_DATA(path, "magnavjl/dcm.h5");
  auto f = io::H5File::open(path);
  ASSERT_TRUE(f) << f.error().message;
  auto roll = f->read("dcm_data/roll"), pitch = f->read("dcm_data/pitch"), yaw = f->read("dcm_data/yaw");
  auto Cnb = f->read("dcm_data/Cnb"), Cest = f->read("dcm_data/Cnb_estimate");
  auto tilt = f->read("dcm_data/tilt_err");
  ASSERT_TRUE(roll && pitch && yaw && Cnb && Cest && tilt);
  const std::size_t n = roll->size();
  ASSERT_EQ(Cnb->dims, (std::vector<std::size_t>{3, 3, n}));
  for (std::size_t k = 0; k < n; ++k) {
    const Mat3 C = eulerToDcm(roll->data[k], pitch->data[k], yaw->data[k]);
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t j = 0; j < 3; ++j)
        EXPECT_NEAR(C(static_cast<int>(i), static_cast<int>(j)), Cnb->at({i, j, k}), 1e-12)
            << "sample " << k << " element " << i << "," << j;
  }
  const std::size_t m = Cest->dims[2];
  ASSERT_EQ(tilt->dims, (std::vector<std::size_t>{3, m}));
  for (std::size_t k = 0; k < m; ++k) {
    Mat3 C;
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t j = 0; j < 3; ++j) C(static_cast<int>(i), static_cast<int>(j)) = Cnb->at({i, j, k});
    const Vec3 psi(tilt->at({0, k}), tilt->at({1, k}), tilt->at({2, k}));
    Mat3 ref;
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t j = 0; j < 3; ++j) ref(static_cast<int>(i), static_cast<int>(j)) = Cest->at({i, j, k});
    // MagNav's own formula reproduces the reference to round-off ...
    EXPECT_LT((magnavCorrectCnb(C, psi) - ref).cwiseAbs().maxCoeff(), 1e-12) << "sample " << k;
    // ... and magvis's exact rotation agrees with it to first order: the
    // difference is the quadratic term, |ψ|² at most, and only ours is orthonormal.
    const Mat3 Chat = applyTilt(C, psi);
    EXPECT_LT((Chat - ref).cwiseAbs().maxCoeff(), psi.squaredNorm()) << "sample " << k;
    EXPECT_NEAR((Chat * Chat.transpose() - Mat3::Identity()).norm(), 0.0, 1e-15);
    EXPECT_GT((ref * ref.transpose() - Mat3::Identity()).norm(), 0.1 * psi.squaredNorm());
  }
}

}  // namespace magvis::geo
