#pragma once
// Seeded samples of every wire type and a bit-exact comparison, shared by the
// net tests.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include "magvis/net/codec.hpp"

namespace magvis::net::test {

/// Same bits (so NaN == NaN with the same payload, and -0 != +0).
inline bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

inline ::testing::AssertionResult sameVec(const char* what, const double* a, const double* b, int n) {
  for (int i = 0; i < n; ++i)
    if (!sameBits(a[i], b[i]))
      return ::testing::AssertionFailure() << what << "[" << i << "]: " << a[i] << " vs " << b[i];
  return ::testing::AssertionSuccess();
}

/// Every field of two samples of the same type, bit for bit.
inline ::testing::AssertionResult sameSample(const WireSample& x, const WireSample& y) {
  if (x.index() != y.index()) return ::testing::AssertionFailure() << "type " << x.index() << " vs " << y.index();
  auto fail = [](const char* f) { return ::testing::AssertionFailure() << "field " << f << " differs"; };
  if (x.index() == 0) {
    const auto& a = std::get<ImuSample>(x);
    const auto& b = std::get<ImuSample>(y);
    if (a.t != b.t) return fail("t");
    if (a.dt != b.dt) return fail("dt");
    if (auto r = sameVec("dtheta_b", a.dtheta_b.data(), b.dtheta_b.data(), 3); !r) return r;
    return sameVec("dv_b", a.dv_b.data(), b.dv_b.data(), 3);
  }
  if (x.index() == 1) {
    const auto& a = std::get<ScalarMagSample>(x);
    const auto& b = std::get<ScalarMagSample>(y);
    if (a.t != b.t) return fail("t");
    if (a.sensor != b.sensor) return fail("sensor");
    return sameVec("value_nT", &a.value_nT, &b.value_nT, 1);
  }
  if (x.index() == 2) {
    const auto& a = std::get<VectorMagSample>(x);
    const auto& b = std::get<VectorMagSample>(y);
    if (a.t != b.t) return fail("t");
    if (a.sensor != b.sensor) return fail("sensor");
    return sameVec("B_b_nT", a.B_b_nT.data(), b.B_b_nT.data(), 3);
  }
  if (x.index() == 3) {
    const auto& a = std::get<BaroSample>(x);
    const auto& b = std::get<BaroSample>(y);
    if (a.t != b.t) return fail("t");
    return sameVec("alt_m", &a.alt_m, &b.alt_m, 1);
  }
  if (x.index() == 4) {
    const auto& a = std::get<PositionFix>(x);
    const auto& b = std::get<PositionFix>(y);
    if (a.t != b.t) return fail("t");
    if (a.available != b.available) return fail("available");
    if (a.has_height != b.has_height) return fail("has_height");
    if (a.source != b.source) return fail("source");
    const double pa[] = {a.lat_rad, a.lon_rad, a.h_m, a.processing_s};
    const double pb[] = {b.lat_rad, b.lon_rad, b.h_m, b.processing_s};
    if (auto r = sameVec("lat, lon, h, processing_s", pa, pb, 4); !r) return r;
    return sameVec("cov_ned_m2", a.cov_ned_m2.data(), b.cov_ned_m2.data(), 9);
  }
  if (x.index() == 5) {
    const auto& a = std::get<CameraFrameInfo>(x);
    const auto& b = std::get<CameraFrameInfo>(y);
    if (a.t != b.t) return fail("t");
    if (a.seq != b.seq) return fail("seq");
    if (a.camera != b.camera) return fail("camera");
    if (a.width != b.width) return fail("width");
    if (a.height != b.height) return fail("height");
    return sameVec("exposure_s", &a.exposure_s, &b.exposure_s, 1);
  }
  const auto& a = std::get<Solution>(x);
  const auto& b = std::get<Solution>(y);
  if (a.t != b.t) return fail("t");
  if (a.state.t != b.state.t) return fail("state.t");
  if (a.health != b.health) return fail("health");
  const double pa[] = {a.state.lla.lat_rad, a.state.lla.lon_rad, a.state.lla.h_m, a.mag_bias_nT};
  const double pb[] = {b.state.lla.lat_rad, b.state.lla.lon_rad, b.state.lla.h_m, b.mag_bias_nT};
  if (auto r = sameVec("lat, lon, h, mag_bias", pa, pb, 4); !r) return r;
  if (auto r = sameVec("v_eb_n", a.state.v_eb_n.data(), b.state.v_eb_n.data(), 3); !r) return r;
  if (auto r = sameVec("q_n_b", a.state.q_n_b.coeffs().data(), b.state.q_n_b.coeffs().data(), 4); !r) return r;
  if (auto r = sameVec("cov_nav", a.cov_nav.data(), b.cov_nav.data(), kNavErrorStates * kNavErrorStates); !r) return r;
  return sameVec("sigma", a.sigma.data(), b.sigma.data(), kFilterStates);
}

/// A sample of `type` whose every field is drawn from `rng` (full-range
/// integers, doubles of any exponent and sign, now and then NaN or ±inf).
inline WireSample randomSample(MessageType type, std::mt19937_64& rng) {
  std::uniform_int_distribution<std::int64_t> any64;
  std::uniform_int_distribution<std::uint32_t> any32;
  std::uniform_int_distribution<int> special(0, 19);
  auto num = [&]() {
    switch (special(rng)) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return -std::numeric_limits<double>::infinity();
      case 2: return std::numeric_limits<double>::denorm_min();
      default: {
        std::uniform_real_distribution<double> u(-1e3, 1e3);
        return u(rng);
      }
    }
  };
  auto vec3 = [&]() { return Vec3(num(), num(), num()); };
  const Time t = Time::fromNanoseconds(any64(rng));
  switch (type) {
    case MessageType::imu: return ImuSample{t, Time::fromNanoseconds(any64(rng)), vec3(), vec3()};
    case MessageType::scalar_mag: return ScalarMagSample{t, num(), any32(rng)};
    case MessageType::vector_mag: return VectorMagSample{t, vec3(), any32(rng)};
    case MessageType::baro: return BaroSample{t, num()};
    case MessageType::position_fix: {
      PositionFix f;
      f.t = t;
      f.available = Time::fromNanoseconds(any64(rng));
      f.lat_rad = num();
      f.lon_rad = num();
      f.h_m = num();
      for (int i = 0; i < 9; ++i) f.cov_ned_m2.data()[i] = num();
      f.has_height = (any32(rng) & 1) != 0;
      f.source = any32(rng);
      f.processing_s = num();
      return f;
    }
    case MessageType::camera_frame: {
      CameraFrameInfo c;
      c.t = t;
      c.seq = static_cast<std::uint64_t>(any64(rng));
      c.camera = any32(rng);
      c.width = static_cast<int>(any32(rng));
      c.height = static_cast<int>(any32(rng));
      c.exposure_s = num();
      return c;
    }
    case MessageType::solution: {
      Solution s;
      s.t = t;
      s.state.t = t;
      s.state.lla.lat_rad = num();
      s.state.lla.lon_rad = num();
      s.state.lla.h_m = num();
      s.state.v_eb_n = vec3();
      s.state.q_n_b = Quat(num(), num(), num(), num());
      for (int i = 0; i < kFilterStates; ++i) s.sigma[i] = num();
      for (int i = 0; i < kNavErrorStates; ++i)  // symmetric, as the wire carries its upper triangle
        for (int j = i; j < kNavErrorStates; ++j) s.cov_nav(i, j) = s.cov_nav(j, i) = num();
      s.health = any32(rng);
      s.mag_bias_nT = num();
      return s;
    }
  }
  return BaroSample{};
}

inline constexpr MessageType kAllTypes[] = {MessageType::imu,     MessageType::scalar_mag,   MessageType::vector_mag,
                                            MessageType::baro,    MessageType::position_fix, MessageType::camera_frame,
                                            MessageType::solution};

}  // namespace magvis::net::test
