// Re-acquisition of position fixes (NavigatorOptions::fix_reacquire_count)
// and aids inside an IMU gap (Outcome::kImuGap).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "magvis/engine/engine.hpp"
#include "magvis/geo/wgs84.hpp"
#include "support/recorded_flight.hpp"

namespace magvis::engine {
namespace {

const test::RecordedFlight& flight() {
  static const test::RecordedFlight f = test::recordFlight(MAGVIS_SOURCE_DIR, 120.0, 100.0);
  return f;
}

struct Ran {
  Accounting acc;
  ins::NavState end;
};

Ran run(const std::vector<Sample>& samples, EngineOptions o, bool use_mag) {
  auto e = test::makeEngine(flight(), o);
  e->setAids(use_mag, true, true);
  for (const Sample& s : samples) e->push(s);
  e->flush();
  return {e->accounting(), e->navigator().state()};
}

// North and east offset [m] of b from a.
Vec2 offsetNe(const ins::NavState& a, const ins::NavState& b) {
  return {(b.lla.lat_rad - a.lla.lat_rad) * geo::metresPerRadianLat(a.lla.lat_rad, a.lla.h_m),
          (b.lla.lon_rad - a.lla.lon_rad) * geo::metresPerRadianLon(a.lla.lat_rad, a.lla.h_m)};
}

// The recorded stream with every fix stamped at or after `from_s` (and
// before `to_s`) moved by offset(k) metres north and east (k: its index).
template <typename Offset>
std::vector<Sample> movedFixes(double from_s, double to_s, Offset offset, int* moved) {
  std::vector<Sample> out = flight().samples;
  *moved = 0;
  for (Sample& s : out) {
    auto* f = std::get_if<PositionFix>(&s);
    if (!f || f->t.seconds() < from_s || f->t.seconds() >= to_s) continue;
    const Vec2 d = offset((*moved)++);
    f->lat_rad += d[0] / geo::metresPerRadianLat(f->lat_rad, f->h_m);
    f->lon_rad += d[1] / geo::metresPerRadianLon(f->lat_rad, f->h_m);
  }
  return out;
}

}  // namespace

// GIVEN fixes that from 60 s on all sit 400 m north of where the filter is
// (as after a filter has drifted away from its fixes and its covariance has
// shrunk: each is refused by the χ² gate)
// WHEN five in a row agree with each other (a smooth track)
// THEN the fifth is fused by a re-acquisition, counted, and the filter
// follows the fixes from there; with fix_reacquire_count 0 every one is
// refused, as before re-acquisition existed.
TEST(Reacquire, FixesThatAgreeWithEachOtherAreReacquiredAfterFiveGated) {
  EngineOptions o;
  const Ran ref = run(flight().samples, o, false);
  EXPECT_EQ(ref.acc.fix_reacquisitions, 0u);
  EXPECT_EQ(ref.acc.count(Sensor::kPositionFix, Outcome::kGate), 0u);
  int moved = 0;
  const auto samples = movedFixes(
      60.0, 1e9, [](int) { return Vec2(400.0, 0.0); }, &moved);
  ASSERT_GT(moved, 40);

  const Ran r = run(samples, o, false);
  EXPECT_EQ(r.acc.fix_reacquisitions, 1u);
  EXPECT_EQ(r.acc.count(Sensor::kPositionFix, Outcome::kGate), 4u);
  const Vec2 d = offsetNe(ref.end, r.end);
  EXPECT_NEAR(d[0], 400.0, 5.0);
  EXPECT_NEAR(d[1], 0.0, 5.0);

  o.navigator.fix_reacquire_count = 0;
  const Ran off = run(samples, o, false);
  EXPECT_EQ(off.acc.fix_reacquisitions, 0u);
  EXPECT_EQ(off.acc.count(Sensor::kPositionFix, Outcome::kGate), static_cast<std::uint64_t>(moved));
  EXPECT_LT(offsetNe(ref.end, off.end).norm(), 5.0);
}

// GIVEN 20 s of fixes each 300-600 m away in its own direction (a faulty
// source: every one refused by the gate, none agreeing with the others)
// THEN none is re-acquired, the filter stays where it was, and the good fixes
// after them are fused.
TEST(Reacquire, ScatteredGatedFixesAreNotReacquired) {
  EngineOptions o;
  const Ran ref = run(flight().samples, o, false);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> radius(300.0, 600.0), angle(0.0, 2.0 * M_PI);
  int moved = 0;
  const auto samples = movedFixes(
      60.0, 80.0,
      [&](int) {
        const double r = radius(rng), a = angle(rng);
        return Vec2(r * std::cos(a), r * std::sin(a));
      },
      &moved);
  ASSERT_GE(moved, 15);
  const Ran r = run(samples, o, false);
  EXPECT_EQ(r.acc.fix_reacquisitions, 0u);
  EXPECT_EQ(r.acc.count(Sensor::kPositionFix, Outcome::kGate), static_cast<std::uint64_t>(moved));
  EXPECT_LT(offsetNe(ref.end, r.end).norm(), 5.0);
}

// GIVEN an IMU outage from 60 s to 62 s (no IMU sample stamped in between)
// THEN every magnetometer, barometer and fix sample stamped inside it (over
// 1.5 IMU periods after the last IMU sample) is declined as imu_gap, not
// fused at a state predicted over seconds on held rates; the aids after it
// are fused. Before this outcome existed they were fused there, with a
// Jacobian carried back over up to 2 s and a covariance without the held
// rates' error.
TEST(Reacquire, AidsInsideAnImuOutageAreDeclined) {
  std::vector<Sample> samples;
  std::uint64_t inside = 0;
  for (const Sample& s : flight().samples) {
    const double t = std::visit([](const auto& x) { return x.t.seconds(); }, s);
    if (std::holds_alternative<ImuSample>(s) && t > 60.0005 && t < 62.0005) continue;
    const bool aid = std::holds_alternative<ScalarMagSample>(s) || std::holds_alternative<BaroSample>(s) ||
                     std::holds_alternative<PositionFix>(s);
    if (aid && t > 60.0 + 0.0155 && t < 62.0095) ++inside;
    samples.push_back(s);
  }
  ASSERT_GT(inside, 30u);
  EngineOptions o;
  const Ran r = run(samples, o, true);
  const std::uint64_t declined = r.acc.count(Sensor::kScalarMag, Outcome::kImuGap) +
                                 r.acc.count(Sensor::kBaro, Outcome::kImuGap) +
                                 r.acc.count(Sensor::kPositionFix, Outcome::kImuGap);
  EXPECT_EQ(declined, inside);
  EXPECT_EQ(r.acc.imu_gaps, 1u);
  EXPECT_GT(r.acc.count(Sensor::kScalarMag, Outcome::kFused), 1000u);
  const Ran ref = run(flight().samples, o, true);
  EXPECT_LT(offsetNe(ref.end, r.end).norm(), 10.0);
}

// GIVEN IMU samples from 60 s to 61 s that arrive 0.5 s late, after the aids
// stamped with them (inside the delayed-fusion horizon)
// THEN the aids, declined while no IMU sample had reached their time, are
// fused when the IMU samples come and replay the history: nothing ends as
// imu_gap and the final solutions equal those of the in-order stream.
TEST(Reacquire, AidsAheadOfLateImuSamplesAreFusedWhenTheyCome) {
  std::vector<Sample> samples, held;
  for (const Sample& s : flight().samples) {
    const double t = std::visit([](const auto& x) { return x.t.seconds(); }, s);
    if (std::holds_alternative<ImuSample>(s) && t > 60.0 && t <= 61.0) {
      held.push_back(s);
      continue;
    }
    if (!held.empty() && t > 61.5) {
      samples.insert(samples.end(), held.begin(), held.end());
      held.clear();
    }
    samples.push_back(s);
  }
  EngineOptions o;
  const Ran r = run(samples, o, true);
  const Ran ref = run(flight().samples, o, true);
  for (Sensor s : {Sensor::kScalarMag, Sensor::kBaro, Sensor::kPositionFix}) {
    EXPECT_EQ(r.acc.count(s, Outcome::kImuGap), 0u) << toString(s);
    EXPECT_EQ(r.acc.count(s, Outcome::kFused), ref.acc.count(s, Outcome::kFused)) << toString(s);
  }
  EXPECT_EQ(r.acc.imu_gaps, 0u);
  EXPECT_GT(r.acc.replays, 0u);
  EXPECT_LT(offsetNe(ref.end, r.end).norm(), 1e-6);
}

}  // namespace magvis::engine
