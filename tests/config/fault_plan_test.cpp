// config::readFaultPlan: the fault plan file of `magvis replay --faults`.
#include "magvis/config/fault_plan.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace magvis::config {
namespace {

std::string writeFile(const std::string& text) {
  const std::string path = "/tmp/magvis_fault_plan_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

// GIVEN a plan with every kind THEN each fault is read as written; sensors
// default to every sample type (never solutions).
TEST(FaultPlanFile, ReadsEveryKind) {
  const std::string path = writeFile(
      "format: magvis-faults\nseed: 9\nfaults:\n"
      "  - {kind: drop, from_s: 10, to_s: 20, fraction: 0.02}\n"
      "  - {kind: outage, from_s: 30, to_s: 35, sensors: [imu]}\n"
      "  - {kind: nan, from_s: 40, to_s: 41, sensors: [imu, scalar_mag]}\n"
      "  - {kind: future, from_s: 50, to_s: 50.05, sensors: [scalar_mag], shift_s: 86400}\n"
      "  - {kind: clock_jump, from_s: 60, to_s: 62, shift_s: 1}\n"
      "  - {kind: delay, from_s: 70, to_s: 80, fraction: 0.1, shift_s: 0.2}\n"
      "  - {kind: duplicate, from_s: 90, to_s: 100, sensors: [baro, position_fix]}\n");
  auto p = readFaultPlan(path);
  std::remove(path.c_str());
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->seed, 9u);
  ASSERT_EQ(p->faults.size(), 7u);
  EXPECT_EQ(p->faults[0].kind, net::FaultKind::drop);
  EXPECT_EQ(p->faults[0].fraction, 0.02);
  EXPECT_EQ(p->faults[0].types, 0b0111111u);
  EXPECT_EQ(p->faults[1].kind, net::FaultKind::outage);
  EXPECT_EQ(p->faults[1].types, 1u);
  EXPECT_EQ(p->faults[2].types, 0b11u);
  EXPECT_EQ(p->faults[3].shift_s, 86400.0);
  EXPECT_EQ(p->faults[3].to_s, 50.05);
  EXPECT_EQ(p->faults[4].kind, net::FaultKind::clock_jump);
  EXPECT_EQ(p->faults[5].kind, net::FaultKind::delay);
  EXPECT_EQ(p->faults[6].types, (1u << 3) | (1u << 4));
}

// Every problem is named by its key path and value.
TEST(FaultPlanFile, RefusesWithKeyPaths) {
  const std::string path = writeFile("format: magvis-faults\nfaults:\n"
                                     "  - {kind: explode, from_s: 10, to_s: 20}\n"
                                     "  - {kind: drop, from_s: 30, to_s: 25}\n"
                                     "  - {kind: delay, from_s: 30, to_s: 35}\n"
                                     "  - {kind: nan, from_s: 40, to_s: 41, shift_s: 2}\n"
                                     "  - {kind: drop, from_s: 40, to_s: 41, sensors: [gps]}\n"
                                     "  - {kind: drop, from_s: 40, to_s: 41, fraction: 2}\n"
                                     "  - {kind: drop, to_s: 41}\n");
  auto p = readFaultPlan(path);
  std::remove(path.c_str());
  ASSERT_FALSE(p.ok());
  const std::string& m = p.error().message;
  for (const char* want : {"faults[0].kind: ", "explode", "faults[1].to_s: 25 is not after from_s 30",
                           "faults[2]: shift_s is required by kind delay", "faults[3].shift_s: kind nan takes no shift",
                           "faults[4].sensors: 'gps' is not a sensor", "faults[5].fraction", "faults[6]", "from_s"})
    EXPECT_NE(m.find(want), std::string::npos) << want << "\n" << m;
}

}  // namespace
}  // namespace magvis::config
