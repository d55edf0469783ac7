// Delayed measurements (engine/engine.hpp): late samples within the horizon
// give the in-order solutions bit for bit; older ones, duplicates and a full
// history are counted; nothing is allocated per sample.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "magvis/engine/engine.hpp"
#include "support/alloc_hook_malloc.hpp"
#include "support/recorded_flight.hpp"

namespace magvis::engine {
namespace {

const test::RecordedFlight& flight() {
  static const test::RecordedFlight f = test::recordFlight(MAGVIS_SOURCE_DIR, 120.0, 100.0);
  return f;
}

struct Outcomes {
  std::vector<Solution> finals;
  std::vector<Solution> live;
  Accounting acc;
  ins::NavState end_state;
  filter::StateMat end_P;
};

Outcomes run(const std::vector<Sample>& arrivals, EngineOptions o = {}) {
  Outcomes r;
  auto e = test::makeEngine(flight(), o);
  e->onFinal([&](const Solution& s) { r.finals.push_back(s); });
  e->onSolution([&](const Solution& s) { r.live.push_back(s); });
  for (const Sample& s : arrivals) e->push(s);
  e->flush();
  r.acc = e->accounting();
  r.end_state = e->navigator().state();
  r.end_P = e->navigator().P();
  return r;
}

Time timeOf(const Sample& s) {
  return std::visit([](const auto& x) { return x.t; }, s);
}

// The recorded stream with each aid arriving late: fixes at their available
// time plus up to `fix_extra_s`, magnetometer and barometer samples up to
// `aid_delay_s` late (seeded), the IMU on time.
std::vector<Sample> shuffled(double fix_extra_s, double aid_delay_s, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::pair<Time, Sample>> a;
  for (const Sample& s : flight().samples) {
    Time at = timeOf(s);
    if (const auto* f = std::get_if<PositionFix>(&s))
      at = f->available + Time::fromSeconds(fix_extra_s * u(rng));
    else if (!std::holds_alternative<ImuSample>(s))
      at = at + Time::fromSeconds(aid_delay_s * u(rng));
    a.emplace_back(at, s);
  }
  std::stable_sort(a.begin(), a.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<Sample> out;
  for (auto& [t, s] : a) out.push_back(s);
  return out;
}

bool sameBits(const Solution& a, const Solution& b) {
  return a.t == b.t && std::memcmp(&a.state.lla, &b.state.lla, sizeof a.state.lla) == 0 &&
         std::memcmp(a.state.v_eb_n.data(), b.state.v_eb_n.data(), sizeof(double) * 3) == 0 &&
         std::memcmp(a.state.q_n_b.coeffs().data(), b.state.q_n_b.coeffs().data(), sizeof(double) * 4) == 0 &&
         std::memcmp(a.sigma.data(), b.sigma.data(), sizeof(double) * filter::st::kDim) == 0 && a.health == b.health &&
         std::memcmp(&a.mag_bias_nT, &b.mag_bias_nT, sizeof(double)) == 0;
}

}  // namespace

// GIVEN 120 s of the default flight (100 Hz IMU, 10 Hz magnetometer with
// compensation, 1 Hz fixes with 0.3 s latency, barometer)
// WHEN the aids arrive late in a seeded random order (fixes 0.3–1.5 s late,
// magnetometer and barometer samples up to 0.35 s, i.e. after up to 35 IMU
// samples), for three seeds
// THEN every final solution is bit-identical to the in-order run's, so are the
// end state and P, and so is every count of the accounting.
TEST(DelayedFusion, AnyArrivalOrderInsideTheHorizonGivesTheInOrderSolutionsBitForBit) {
  const Outcomes ref = run(flight().samples);
  ASSERT_EQ(ref.finals.size(), 12000u);
  EXPECT_EQ(ref.acc.replays, 0u);
  EXPECT_GT(ref.acc.count(Sensor::kPositionFix, Outcome::kFused), 80u);
  EXPECT_GT(ref.acc.count(Sensor::kScalarMag, Outcome::kFused), 1000u);
  for (unsigned seed : {1u, 2u, 3u}) {
    const Outcomes late = run(shuffled(1.2, 0.35, seed));
    EXPECT_GT(late.acc.replays, 2000u);  // most aids came after a later sample
    ASSERT_EQ(late.finals.size(), ref.finals.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < ref.finals.size(); ++i) differ += !sameBits(ref.finals[i], late.finals[i]);
    EXPECT_EQ(differ, 0u) << "seed " << seed;
    EXPECT_EQ(std::memcmp(late.end_P.data(), ref.end_P.data(), sizeof(double) * late.end_P.size()), 0);
    EXPECT_EQ(std::memcmp(&late.end_state.lla, &ref.end_state.lla, sizeof ref.end_state.lla), 0);
    for (std::size_t s = 0; s < static_cast<std::size_t>(Sensor::kCount); ++s)
      for (std::size_t k = 0; k < static_cast<std::size_t>(Outcome::kCount); ++k)
        EXPECT_EQ(late.acc.counts[s][k], ref.acc.counts[s][k])
            << toString(static_cast<Sensor>(s)) << " " << toString(static_cast<Outcome>(k));
    // The real-time output came once per IMU sample, in time order.
    ASSERT_EQ(late.live.size(), ref.live.size());
    EXPECT_TRUE(std::is_sorted(late.live.begin(), late.live.end(),
                               [](const Solution& a, const Solution& b) { return a.t < b.t; }));
  }
}

// GIVEN the in-order flight with every fix arriving 2.5 s late (horizon 2 s)
// THEN each fix is rejected as out of horizon, none is fused, and every sample
// is still counted exactly once.
TEST(DelayedFusion, SamplesOlderThanTheHorizonAreRejectedAndCounted) {
  std::vector<std::pair<Time, Sample>> a;
  std::size_t fixes = 0;
  for (const Sample& s : flight().samples) {
    Time at = timeOf(s);
    if (std::holds_alternative<PositionFix>(s)) {
      at = at + Time::fromSeconds(2.5);
      ++fixes;
    }
    a.emplace_back(at, s);
  }
  std::stable_sort(a.begin(), a.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  // Those that would arrive after the end of the stream are never pushed.
  const Time end = timeOf(flight().samples.back());
  std::vector<Sample> arrivals;
  std::size_t pushed_fixes = 0;
  for (auto& [t, s] : a)
    if (t <= end) {
      arrivals.push_back(s);
      pushed_fixes += std::holds_alternative<PositionFix>(s);
    }
  const Outcomes r = run(arrivals);
  EXPECT_GT(pushed_fixes, 80u);
  EXPECT_EQ(r.acc.count(Sensor::kPositionFix, Outcome::kOutOfHorizon), pushed_fixes);
  EXPECT_EQ(r.acc.count(Sensor::kPositionFix, Outcome::kFused), 0u);
  EXPECT_EQ(r.acc.total(Sensor::kPositionFix), pushed_fixes);
  (void)fixes;
}

// GIVEN the in-order flight with one IMU sample and one scalar magnetometer
// sample stamped a year ahead (a glitched clock), with delayed fusion on and off
// THEN both are rejected as `future`, and every other sample gives the solution
// of the clean run bit for bit: the glitch does not become the engine's time.
TEST(DelayedFusion, ASampleStampedAYearAheadIsRejectedAsFutureAndChangesNothing) {
  for (double history_s : {2.0, 0.0}) {
    EngineOptions o;
    o.history_s = history_s;
    const Outcomes ref = run(flight().samples, o);
    std::vector<Sample> a = flight().samples;
    std::size_t imu_at = 0, mag_at = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!imu_at && std::holds_alternative<ImuSample>(a[i]) && timeOf(a[i]).seconds() > 30.0) imu_at = i;
      if (!mag_at && std::holds_alternative<ScalarMagSample>(a[i]) && timeOf(a[i]).seconds() > 60.0) mag_at = i;
    }
    const Time year = Time::fromSeconds(3.15e7);
    Sample imu = a[imu_at], mag = a[mag_at];
    std::get<ImuSample>(imu).t = std::get<ImuSample>(imu).t + year;
    std::get<ScalarMagSample>(mag).t = std::get<ScalarMagSample>(mag).t + year;
    a.insert(a.begin() + static_cast<std::ptrdiff_t>(mag_at) + 1, mag);
    a.insert(a.begin() + static_cast<std::ptrdiff_t>(imu_at) + 1, imu);
    const Outcomes r = run(a, o);
    EXPECT_EQ(r.acc.count(Sensor::kImu, Outcome::kFuture), 1u) << history_s;
    EXPECT_EQ(r.acc.count(Sensor::kScalarMag, Outcome::kFuture), 1u) << history_s;
    EXPECT_EQ(r.acc.count(Sensor::kImu, Outcome::kOutOfHorizon), 0u) << history_s;
    EXPECT_EQ(r.acc.total(Sensor::kImu), ref.acc.total(Sensor::kImu) + 1);
    ASSERT_EQ(r.finals.size(), ref.finals.size()) << history_s;
    std::size_t differ = 0;
    for (std::size_t i = 0; i < ref.finals.size(); ++i) differ += !sameBits(ref.finals[i], r.finals[i]);
    EXPECT_EQ(differ, 0u) << history_s;
    EXPECT_NEAR(r.finals.back().t.seconds(), 120.0, 0.02);
  }
}

// GIVEN the flight with an IMU outage of 15 s from t = 40 s (longer than
// max_lead_s, 10 s), with delayed fusion on and off
// THEN the first 0.1 s of IMU after it (10 samples at 100 Hz) is rejected as
// future, then the clock follows the IMU: one clock jump, one gap bridged, the
// solutions go on to the end of the flight, and a lone sample a year ahead
// later on is still rejected.
TEST(DelayedFusion, AnIMUOutageLongerThanTheLeadBoundIsFollowedOnceConfirmed) {
  for (double history_s : {2.0, 0.0}) {
    EngineOptions o;
    o.history_s = history_s;
    std::vector<Sample> a;
    bool glitched = false;
    for (const Sample& x : flight().samples) {
      const double t = timeOf(x).seconds();
      if (std::holds_alternative<ImuSample>(x) && t > 40.0 && t <= 55.0) continue;
      a.push_back(x);
      if (!glitched && std::holds_alternative<ImuSample>(x) && t > 90.0) {
        Sample g = x;
        std::get<ImuSample>(g).t = std::get<ImuSample>(g).t + Time::fromSeconds(3.15e7);
        a.push_back(g);
        glitched = true;
      }
    }
    const Outcomes r = run(a, o);
    EXPECT_EQ(r.acc.imu_clock_jumps, 1u) << history_s;
    EXPECT_EQ(r.acc.count(Sensor::kImu, Outcome::kFuture), 9u + 1u) << history_s;
    EXPECT_GE(r.acc.imu_gaps, 1u) << history_s;
    EXPECT_NEAR(r.acc.imu_gap_s, 15.1, 0.02) << history_s;
    ASSERT_FALSE(r.finals.empty());
    EXPECT_NEAR(r.finals.back().t.seconds(), 120.0, 0.02) << history_s;
    EXPECT_TRUE(std::isfinite(r.finals.back().state.lla.lat_rad) && std::isfinite(r.finals.back().state.lla.h_m));
  }
}

// GIVEN a fix pushed twice (late both times) and an IMU sample pushed twice
// THEN the second copies are rejected as duplicates and change nothing.
TEST(DelayedFusion, DuplicatesAreRejectedAndChangeNothing) {
  const Outcomes ref = run(flight().samples);
  std::vector<Sample> a = flight().samples;
  std::size_t fix_at = 0, imu_at = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!fix_at && std::holds_alternative<PositionFix>(a[i]) && timeOf(a[i]).seconds() > 50.0) fix_at = i;
    if (!imu_at && std::holds_alternative<ImuSample>(a[i]) && timeOf(a[i]).seconds() > 60.0) imu_at = i;
  }
  const Sample fix = a[fix_at], imu = a[imu_at];
  a.insert(a.begin() + static_cast<std::ptrdiff_t>(imu_at) + 1, imu);   // on time, again
  a.insert(a.begin() + static_cast<std::ptrdiff_t>(fix_at) + 40, fix);  // late, again
  const Outcomes r = run(a);
  EXPECT_EQ(r.acc.count(Sensor::kPositionFix, Outcome::kDuplicate), 1u);
  EXPECT_EQ(r.acc.count(Sensor::kImu, Outcome::kDuplicate), 1u);
  ASSERT_EQ(r.finals.size(), ref.finals.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < ref.finals.size(); ++i) differ += !sameBits(ref.finals[i], r.finals[i]);
  EXPECT_EQ(differ, 0u);
}

// GIVEN a history sized for 100 samples (about 0.6 s of this stream, below the
// 2 s horizon) and fixes 1.2 s late
// THEN the oldest samples are finalized early and counted as overflows, the
// fixes that now fall before the history are rejected as out of horizon, and
// every sample is counted exactly once.
TEST(DelayedFusion, AFullHistoryShortensTheHorizonAndSaysSo) {
  EngineOptions o;
  o.history_entries = 100;
  std::vector<std::pair<Time, Sample>> a;
  std::array<std::uint64_t, static_cast<std::size_t>(Sensor::kCount)> pushed{};
  for (const Sample& s : flight().samples) {
    Time at = timeOf(s);
    if (std::holds_alternative<PositionFix>(s)) at = at + Time::fromSeconds(1.2);
    a.emplace_back(at, s);
  }
  std::stable_sort(a.begin(), a.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<Sample> arrivals;
  const Time end = timeOf(flight().samples.back());
  for (auto& [t, s] : a)
    if (t <= end) {
      arrivals.push_back(s);
      ++pushed[s.index()];
    }
  const Outcomes r = run(arrivals, o);
  EXPECT_GT(r.acc.history_overflows, 10000u);
  EXPECT_EQ(r.acc.count(Sensor::kPositionFix, Outcome::kOutOfHorizon), pushed[4]);
  for (std::size_t k = 0; k < pushed.size(); ++k) EXPECT_EQ(r.acc.total(static_cast<Sensor>(k)), pushed[k]);
  EXPECT_EQ(r.finals.size(), 12000u);
}

// GIVEN delayed fusion switched off (history_s = 0)
// THEN a late fix is fused at the current state (as it comes), an IMU sample
// repeated is a duplicate and an earlier one a time reversal.
TEST(DelayedFusion, SwitchedOffLateSamplesAreFusedAsTheyCome) {
  EngineOptions o;
  o.history_s = 0.0;
  std::vector<Sample> a = shuffled(0.0, 0.0, 1);  // fixes at their available time
  std::size_t imu_at = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::holds_alternative<ImuSample>(a[i]) && timeOf(a[i]).seconds() > 60.0) {
      imu_at = i;
      break;
    }
  const Sample imu = a[imu_at];
  a.insert(a.begin() + static_cast<std::ptrdiff_t>(imu_at) + 1, imu);   // the same again
  a.insert(a.begin() + static_cast<std::ptrdiff_t>(imu_at) + 20, imu);  // again, after later ones
  const Outcomes r = run(a, o);
  const Outcomes ref = run(flight().samples, o);
  EXPECT_EQ(r.acc.replays, 0u);
  EXPECT_EQ(r.acc.count(Sensor::kImu, Outcome::kDuplicate), 1u);
  EXPECT_EQ(r.acc.count(Sensor::kImu, Outcome::kTimeReversal), 1u);
  // Every fix reached the filter (fused or gated: it is judged against a
  // state 0.3 s later), none was refused for its lateness.
  EXPECT_EQ(r.acc.count(Sensor::kPositionFix, Outcome::kFused) + r.acc.count(Sensor::kPositionFix, Outcome::kGate),
            ref.acc.total(Sensor::kPositionFix));
  EXPECT_EQ(r.acc.count(Sensor::kPositionFix, Outcome::kTimeReversal), 0u);
  EXPECT_EQ(r.finals.size(), 12000u);
  // Fused 0.3 s late at the current state: not the in-order solution.
  EXPECT_FALSE(sameBits(r.finals.back(), ref.finals.back()));
}

// GIVEN the engine warmed up past its horizon (3 s)
// WHEN 30 s more of the stream go in with late fixes and magnetometer samples
// THEN not one heap allocation is made.
TEST(DelayedFusion, NoHeapAllocationPerSample) {
  const std::vector<Sample> a = shuffled(1.2, 0.35, 7);
  auto e = test::makeEngine(flight(), EngineOptions{});
  std::uint64_t n = 0;
  e->onFinal([&](const Solution&) { ++n; });
  std::size_t i = 0;
  for (; i < a.size() && timeOf(a[i]).seconds() < 3.0; ++i) e->push(a[i]);
  const std::size_t before = test::g_allocations;
  const std::uint64_t replays = e->accounting().replays;
  std::size_t pushed = 0;
  for (; i < a.size() && timeOf(a[i]).seconds() < 33.0; ++i, ++pushed) e->push(a[i]);
  const std::size_t allocations = test::g_allocations - before;
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(pushed, 3000u);
  EXPECT_GT(e->accounting().replays - replays, 500u);
  EXPECT_GT(n, 2500u);
}

// GIVEN IMU samples up to t and nothing after
// THEN healthAt flags the IMU timeout once imu_timeout_s has passed, and the
// magnetometer timeout after mag_timeout_s without a fused scalar sample.
TEST(DelayedFusion, TimeoutsSetHealthFlags) {
  auto e = test::makeEngine(flight(), EngineOptions{});
  Time last;
  for (const Sample& s : flight().samples) {
    if (timeOf(s).seconds() > 10.0) break;
    e->push(s);
    last = timeOf(s);
  }
  EXPECT_EQ(e->healthAt(last) & HealthFlag::kImuTimeout, 0u);
  EXPECT_EQ(e->healthAt(last + Time::fromSeconds(0.04)) & HealthFlag::kImuTimeout, 0u);
  EXPECT_NE(e->healthAt(last + Time::fromSeconds(0.06)) & HealthFlag::kImuTimeout, 0u);
  EXPECT_EQ(e->healthAt(last + Time::fromSeconds(4.8)) & HealthFlag::kMagTimeout, 0u);
  EXPECT_NE(e->healthAt(last + Time::fromSeconds(5.2)) & HealthFlag::kMagTimeout, 0u);
}

}  // namespace magvis::engine
