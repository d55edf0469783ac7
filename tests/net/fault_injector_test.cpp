// net::FaultInjector: each kind of fault does what it says to the messages of
// its window and types, and nothing else.
#include "magvis/net/fault_injector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace magvis::net {
namespace {

ImuSample imu(double t_s) {
  ImuSample s;
  s.t = Time::fromSeconds(t_s);
  s.dt = Time::fromSeconds(0.01);
  s.dv_b = Vec3(0.0, 0.0, -0.098);
  return s;
}

ScalarMagSample mag(double t_s) {
  ScalarMagSample s;
  s.t = Time::fromSeconds(t_s);
  s.value_nT = 50000.0;
  return s;
}

// 10 s of a 100 Hz IMU and a 10 Hz magnetometer through `plan`; all that comes out, in order.
std::vector<Outgoing> stream(const FaultPlan& plan, FaultInjector* keep = nullptr) {
  FaultInjector f(plan, Time::fromSeconds(0.0));
  std::vector<Outgoing> out;
  for (int i = 1; i <= 1000; ++i) {
    const Time at = Time::fromSeconds(0.01 * i);
    f.push(at, imu(0.01 * i));
    if (i % 10 == 0) f.push(at, mag(0.01 * i));
    while (auto m = f.pop(at)) out.push_back(*m);
  }
  while (auto m = f.pop(Time::fromSeconds(1e6))) out.push_back(*m);
  if (keep) *keep = f;
  return out;
}

std::size_t countType(const std::vector<Outgoing>& v, MessageType t) {
  std::size_t n = 0;
  for (const Outgoing& o : v) n += messageTypeOf(o.sample) == t;
  return n;
}

Fault fault(FaultKind k, double from, double to, std::uint32_t types, double fraction = 1.0, double shift = 0.0) {
  Fault f;
  f.kind = k;
  f.from_s = from;
  f.to_s = to;
  f.types = types;
  f.fraction = fraction;
  f.shift_s = shift;
  return f;
}

constexpr std::uint32_t kImu = 1u << static_cast<unsigned>(MessageType::imu);
constexpr std::uint32_t kMag = 1u << static_cast<unsigned>(MessageType::scalar_mag);

// GIVEN no faults THEN every message comes out once, in order, numbered 0, 1, 2, ... per type.
TEST(FaultInjector, NoFaultsIsTheStreamAsItCame) {
  const auto out = stream({});
  ASSERT_EQ(out.size(), 1100u);
  std::int64_t imu_seq = 0, mag_seq = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (i) {
      EXPECT_FALSE(out[i].send_at < out[i - 1].send_at);
    }
    if (messageTypeOf(out[i].sample) == MessageType::imu) {
      EXPECT_EQ(out[i].seq, imu_seq++);
    } else {
      EXPECT_EQ(out[i].seq, mag_seq++);
    }
  }
}

// GIVEN an IMU outage over [2, 3) s THEN 100 IMU samples are not sent and
// the numbers go on without a gap (a pause); the magnetometer is untouched.
TEST(FaultInjector, OutageTakesNoSequenceNumbers) {
  FaultPlan p;
  p.faults = {fault(FaultKind::outage, 2.0, 3.0, kImu)};
  FaultInjector f(p, Time{});
  const auto out = stream(p, &f);
  EXPECT_EQ(countType(out, MessageType::imu), 900u);
  EXPECT_EQ(countType(out, MessageType::scalar_mag), 100u);
  EXPECT_EQ(f.hits(FaultKind::outage, MessageType::imu), 100u);
  std::int64_t last = -1;
  for (const Outgoing& o : out)
    if (messageTypeOf(o.sample) == MessageType::imu) {
      EXPECT_EQ(o.seq, last + 1);
      last = o.seq;
    }
}

// GIVEN 30 % of the IMU dropped over [0, 10) s THEN about that many are
// missing, each leaving a gap in the numbers, and the same plan drops the
// same messages again.
TEST(FaultInjector, DropLeavesGapsAndIsRepeatable) {
  FaultPlan p;
  p.faults = {fault(FaultKind::drop, 0.0, 10.0, kImu, 0.3)};
  FaultInjector f(p, Time{});
  const auto out = stream(p, &f);
  const std::size_t sent = countType(out, MessageType::imu);
  EXPECT_NEAR(static_cast<double>(1000 - sent), 300.0, 45.0);  // 3 σ of a binomial(1000, 0.3)
  EXPECT_EQ(f.hits(FaultKind::drop, MessageType::imu), 1000u - sent);
  EXPECT_EQ(f.hits()[0], 1000u - sent);
  std::int64_t last = -1, gaps = 0;
  for (const Outgoing& o : out)
    if (messageTypeOf(o.sample) == MessageType::imu) {
      gaps += o.seq - last - 1;
      last = o.seq;
    }
  EXPECT_EQ(static_cast<std::size_t>(gaps), 1000u - sent - (999 - static_cast<std::size_t>(last)));
  const auto again = stream(p);
  ASSERT_EQ(again.size(), out.size());
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_EQ(again[i].seq, out[i].seq);
  // Another seed drops others.
  p.seed = 2;
  const auto other = stream(p);
  std::size_t differ = other.size() != out.size();
  for (std::size_t i = 0; !differ && i < out.size(); ++i) differ += other[i].seq != out[i].seq;
  EXPECT_GT(differ, 0u);
}

// GIVEN NaN values, a stamp a day ahead, a clock stepped back 0.5 s THEN the
// values or stamps of exactly those messages change, their number does not.
TEST(FaultInjector, NanFutureAndClockJumpChangeOnlyTheirMessages) {
  FaultPlan p;
  p.faults = {fault(FaultKind::nan, 1.0, 1.1, kImu), fault(FaultKind::future, 5.0, 5.1, kMag, 1.0, 86400.0),
              fault(FaultKind::clock_jump, 7.0, 8.0, kImu | kMag, 1.0, 0.5)};
  const auto out = stream(p);
  ASSERT_EQ(out.size(), 1100u);
  std::size_t nan = 0, ahead = 0, back = 0;
  for (const Outgoing& o : out) {
    const double at = o.send_at.seconds();
    if (const auto* s = std::get_if<ImuSample>(&o.sample)) {
      nan += std::isnan(s->dv_b.z());
      const double shift = s->t.seconds() - at;
      if (std::abs(shift + 0.5) < 1e-9) ++back;
      EXPECT_TRUE(std::abs(shift) < 1e-9 || std::abs(shift + 0.5) < 1e-9) << at;
      EXPECT_EQ(std::isnan(s->dv_b.z()), at >= 1.0 - 1e-9 && at < 1.1 - 1e-9) << at;
    } else if (const auto* m = std::get_if<ScalarMagSample>(&o.sample)) {
      const double shift = m->t.seconds() - at;
      if (std::abs(shift - 86400.0) < 1e-6) ++ahead;
      if (std::abs(shift + 0.5) < 1e-9) ++back;
    }
  }
  EXPECT_EQ(nan, 10u);
  EXPECT_EQ(ahead, 1u);         // one 10 Hz sample in a 0.1 s window
  EXPECT_EQ(back, 100u + 10u);  // [7, 8) s of both
}

// GIVEN 10 % of the magnetometer delayed 0.35 s and 5 % of the IMU duplicated
// THEN the delayed ones come after later ones with their own number and
// stamp, the duplicates twice with one number, and nothing is lost.
TEST(FaultInjector, DelayReordersDuplicateRepeats) {
  FaultPlan p;
  // (delays end before the last second: each delayed one has later ones to come after)
  p.faults = {fault(FaultKind::delay, 0.0, 9.0, kMag, 0.1, 0.35), fault(FaultKind::duplicate, 0.0, 10.0, kImu, 0.05)};
  FaultInjector f(p, Time{});
  const auto out = stream(p, &f);
  const std::uint64_t delayed = f.hits(FaultKind::delay, MessageType::scalar_mag);
  const std::uint64_t duplicated = f.hits(FaultKind::duplicate, MessageType::imu);
  EXPECT_GT(delayed, 2u);
  EXPECT_GT(duplicated, 20u);
  EXPECT_EQ(countType(out, MessageType::scalar_mag), 100u);
  EXPECT_EQ(countType(out, MessageType::imu), 1000u + duplicated);
  std::int64_t last_mag = -1;
  std::uint64_t behind = 0, repeats = 0;
  std::int64_t last_imu = -1;
  for (const Outgoing& o : out) {
    if (const auto* m = std::get_if<ScalarMagSample>(&o.sample)) {
      if (o.seq < last_mag) {
        ++behind;
        EXPECT_NEAR(o.send_at.seconds() - m->t.seconds(), 0.35, 1e-9);
      }
      last_mag = std::max(last_mag, o.seq);
    } else {
      repeats += o.seq == last_imu;
      last_imu = o.seq;
    }
  }
  EXPECT_EQ(behind, delayed);
  EXPECT_EQ(repeats, duplicated);
}

// checkFaultPlan names the fault and the value.
TEST(FaultInjector, PlanChecks) {
  FaultPlan p;
  p.faults = {fault(FaultKind::drop, 1.0, 2.0, kImu), fault(FaultKind::delay, 3.0, 2.0, kImu, 1.0, 0.1)};
  auto c = checkFaultPlan(p);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("faults[1] (delay): window [3, 2) s"), std::string::npos) << c.error().message;
  p.faults[1] = fault(FaultKind::future, 3.0, 4.0, kImu, 1.0, 0.0);
  c = checkFaultPlan(p);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("faults[1] (future): shift_s 0"), std::string::npos) << c.error().message;
  p.faults[1] = fault(FaultKind::nan, 3.0, 4.0, kImu, 1.5);
  c = checkFaultPlan(p);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("fraction 1.5"), std::string::npos) << c.error().message;
}

}  // namespace
}  // namespace magvis::net
