// Sequence accounting: gaps, duplicates, reordering, sender restarts, stray numbers.
#include "magvis/net/sequence.hpp"

#include <gtest/gtest.h>

#include <vector>

#include <limits>

namespace magvis::net {
namespace {

constexpr auto kImu = MessageType::imu;

TEST(SequenceTracker, InOrderStreamHasNoLoss) {
  SequenceTracker t;
  for (std::int64_t s = 0; s < 1000; ++s) t.observe(kImu, 1, s);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.received, 1000u);
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.duplicates, 0u);
  EXPECT_EQ(c.out_of_order, 0u);
  EXPECT_EQ(c.restarts, 0u);
}

TEST(SequenceTracker, GapsCountTheMissingNumbers) {
  SequenceTracker t;
  for (std::int64_t s : {0, 1, 2, 5, 6, 10}) t.observe(kImu, 1, s);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.received, 6u);
  EXPECT_EQ(c.lost, 2u + 3u);
}

TEST(SequenceTracker, ALateStartIsTheBaselineNotLoss) {
  SequenceTracker t;
  for (std::int64_t s = 500; s < 510; ++s) t.observe(kImu, 1, s);
  EXPECT_EQ(t.counts(kImu, 1).received, 10u);
  EXPECT_EQ(t.counts(kImu, 1).lost, 0u);
}

TEST(SequenceTracker, DuplicatesAndLateMessages) {
  SequenceTracker t;
  // 0 1 2 2 4 3 4 5: one duplicate (2), a gap (3) then 3 late, 4 again (out of order)
  for (std::int64_t s : {0, 1, 2, 2, 4, 3, 4, 5}) t.observe(kImu, 1, s);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.received, 8u);
  EXPECT_EQ(c.duplicates, 2u);    // the second 2, the second 4 (== last)
  EXPECT_EQ(c.out_of_order, 1u);  // 3 after 4
  EXPECT_EQ(c.lost, 0u);          // counted when the gap opened, then 3 came
  EXPECT_EQ(c.restarts, 0u);
}

// GIVEN 0..99 with 10 numbers held back and sent after later ones, 20 never
// sent, and 5 sent twice long after THEN the 10 are out of order and not
// lost, the 20 lost, the 5 duplicates: every message is counted once.
TEST(SequenceTracker, ReorderedMessagesAreNotLost) {
  SequenceTracker t;
  std::vector<std::int64_t> order;
  for (std::int64_t s = 0; s < 100; ++s) {
    if (s % 10 == 3) continue;            // held back ...
    if (s % 10 == 7 && s < 70) continue;  // ... or lost
    if (s % 10 == 8 && s < 30) continue;  // ... or lost
    order.push_back(s);
    if (s % 10 == 5 && s > 3) order.push_back(s - 2);  // ... then sent 2 later
  }
  for (std::int64_t s : {11, 21, 31, 41, 51}) order.push_back(s);  // again, long after
  for (std::int64_t s : order) t.observe(kImu, 1, s);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.received, order.size());
  EXPECT_EQ(c.out_of_order, 10u);
  EXPECT_EQ(c.lost, 7u + 3u);
  EXPECT_EQ(c.duplicates, 5u);
  EXPECT_EQ(c.received, 100u - c.lost + c.duplicates);
}

TEST(SequenceTracker, ARestartFromZeroStartsANewRun) {
  SequenceTracker t;
  for (std::int64_t s = 0; s < 50; ++s) t.observe(kImu, 1, s);
  for (std::int64_t s = 0; s < 20; ++s) t.observe(kImu, 1, s);  // the sender restarted
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.received, 70u);
  EXPECT_EQ(c.restarts, 1u);
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.out_of_order, 0u);
  EXPECT_EQ(c.duplicates, 0u);
}

TEST(SequenceTracker, ARestartWhoseFirstMessagesAreLost) {
  SequenceTracker t(100);
  for (std::int64_t s = 0; s < 5000; ++s) t.observe(kImu, 1, s);
  // new run, 0..2 lost: a jump back by 4996 > window 100
  for (std::int64_t s = 3; s < 10; ++s) t.observe(kImu, 1, s);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.restarts, 1u);
  EXPECT_EQ(c.lost, 3u);
  EXPECT_EQ(c.out_of_order, 0u);
  EXPECT_EQ(c.received, 5007u);
  // A jump back within the window is no restart: 4 came already (a
  // duplicate); 1 was lost and comes late (out of order, no longer lost).
  t.observe(kImu, 1, 9 - 5);
  EXPECT_EQ(t.counts(kImu, 1).duplicates, 1u);
  EXPECT_EQ(t.counts(kImu, 1).restarts, 1u);
  t.observe(kImu, 1, 1);
  EXPECT_EQ(t.counts(kImu, 1).out_of_order, 1u);
  EXPECT_EQ(t.counts(kImu, 1).lost, 2u);
}

TEST(SequenceTracker, SourcesAndTypesAreSeparateStreamsAndSummed) {
  SequenceTracker t;
  for (std::int64_t s = 0; s < 10; ++s) t.observe(kImu, 1, s);
  for (std::int64_t s = 0; s < 10; s += 2) t.observe(kImu, 2, s);  // 4 lost
  for (std::int64_t s = 0; s < 3; ++s) t.observe(MessageType::baro, 1, s);
  const SequenceCounts imu = t.summary(kImu);
  EXPECT_EQ(imu.sources, 2u);
  EXPECT_EQ(imu.received, 15u);
  EXPECT_EQ(imu.lost, 4u);
  EXPECT_EQ(t.summary(MessageType::baro).received, 3u);
  EXPECT_EQ(t.summary(MessageType::solution).received, 0u);
  EXPECT_EQ(t.total().received, 18u);
  EXPECT_EQ(t.total().sources, 3u);
  EXPECT_EQ(t.counts(MessageType::solution, 1).received, 0u);
}

TEST(SequenceTracker, ExtremeNumbersDoNotOverflow) {
  SequenceTracker t;
  t.observe(kImu, 1, std::numeric_limits<std::int64_t>::min());
  t.observe(kImu, 1, std::numeric_limits<std::int64_t>::max());
  t.observe(kImu, 1, -5);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.received, 3u);
  EXPECT_EQ(c.lost, 0u);    // no jump of 2^64 is a loss
  EXPECT_EQ(c.strays, 2u);  // max (not continued by -5) and -5 (not judged yet)
  EXPECT_EQ(c.restarts, 0u);
}

// GIVEN an in-order IMU stream WHEN one message's header carries 2^62 (a
// corrupt sequence number) and the numbers then go on as before
// THEN nothing is counted lost (not 4.6e18), it is one stray number, and the
// stream is neither restarted nor out of order.
TEST(SequenceTracker, OneNumberJumpingTo2Pow62IsAStrayNotLoss) {
  SequenceTracker t;
  for (std::int64_t s = 0; s < 100; ++s) t.observe(kImu, 1, s);
  t.observe(kImu, 1, std::int64_t{1} << 62);
  for (std::int64_t s = 100; s < 200; ++s) t.observe(kImu, 1, s);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.received, 201u);
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.strays, 1u);
  EXPECT_EQ(c.restarts, 0u);
  EXPECT_EQ(c.out_of_order, 0u);
  EXPECT_EQ(c.duplicates, 0u);
  EXPECT_EQ(t.total().lost, 0u);
  // The same with the stray in place of a message (its number 100 corrupt):
  // the message came, so its number is not lost either.
  SequenceTracker r;
  for (std::int64_t s = 0; s < 100; ++s) r.observe(kImu, 1, s);
  r.observe(kImu, 1, std::int64_t{1} << 62);
  for (std::int64_t s = 101; s < 200; ++s) r.observe(kImu, 1, s);
  EXPECT_EQ(r.counts(kImu, 1).received, 200u);
  EXPECT_EQ(r.counts(kImu, 1).lost, 0u);
  EXPECT_EQ(r.counts(kImu, 1).strays, 1u);
  // A real gap after a stray: all but the stray's number are lost.
  SequenceTracker g;
  for (std::int64_t s : {0, 1, 2}) g.observe(kImu, 1, s);
  g.observe(kImu, 1, -1'000'000'000);
  for (std::int64_t s : {6, 7}) g.observe(kImu, 1, s);
  EXPECT_EQ(g.counts(kImu, 1).lost, 2u);  // 3, 4, 5 missing, one of them was the stray
}

// GIVEN a stream WHEN its numbers jump to 2^62 and go on from there (a
// sender renumbering) THEN that is one restart and nothing lost.
TEST(SequenceTracker, ARenumberingBeyondThePlausibleGapIsARestartNotLoss) {
  SequenceTracker t;
  for (std::int64_t s = 0; s < 100; ++s) t.observe(kImu, 1, s);
  for (std::int64_t s = 0; s < 10; ++s) t.observe(kImu, 1, (std::int64_t{1} << 62) + s);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.received, 110u);
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.restarts, 1u);
  EXPECT_EQ(c.strays, 0u);
  // The bound itself: a confirmed gap of max_gap is loss, one more is a renumbering.
  SequenceTracker b(10, 5000);
  for (std::int64_t s : {0, 1, 5002, 5003}) b.observe(kImu, 1, s);
  EXPECT_EQ(b.counts(kImu, 1).lost, 5000u);
  EXPECT_EQ(b.counts(kImu, 1).restarts, 0u);
  SequenceTracker c2(10, 5000);
  for (std::int64_t s : {0, 1, 5003, 5004}) c2.observe(kImu, 1, s);
  EXPECT_EQ(c2.counts(kImu, 1).lost, 0u);
  EXPECT_EQ(c2.counts(kImu, 1).restarts, 1u);
}

// GIVEN a stream WHEN the numbers skip 5000 (longer than the restart window:
// an outage) and go on THEN the 5000 are lost, nothing else.
TEST(SequenceTracker, ALongOutageIsLossOnceTheNextMessageContinuesIt) {
  SequenceTracker t;
  for (std::int64_t s = 0; s < 100; ++s) t.observe(kImu, 1, s);
  EXPECT_EQ(t.counts(kImu, 1).lost, 0u);
  for (std::int64_t s = 5100; s < 5200; ++s) t.observe(kImu, 1, s);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.lost, 5000u);
  EXPECT_EQ(c.restarts, 0u);
  EXPECT_EQ(c.strays, 0u);
}

// GIVEN a long stream WHEN one number is corrupt backwards (3 after 4999)
// and the stream goes on THEN it is a stray: no restart, and its 3 "first
// messages of a new run" are not counted lost.
TEST(SequenceTracker, AStrayNumberBackwardsIsNotARestart) {
  SequenceTracker t(100);
  for (std::int64_t s = 0; s < 5000; ++s) t.observe(kImu, 1, s);
  t.observe(kImu, 1, 3);
  EXPECT_EQ(t.counts(kImu, 1).strays, 1u);  // not judged yet: counted as a stray until then
  for (std::int64_t s = 5000; s < 5010; ++s) t.observe(kImu, 1, s);
  const SequenceCounts c = t.counts(kImu, 1);
  EXPECT_EQ(c.received, 5011u);
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.strays, 1u);
  EXPECT_EQ(c.restarts, 0u);
  EXPECT_EQ(c.out_of_order, 0u);
}

}  // namespace
}  // namespace magvis::net
