#pragma once
// Pacing a recorded stream by its own timestamps against the steady clock
// (`magvis replay` of a flight file, `magvis serve` of an LCM log), with a
// bounded wait: a recording's timestamps are input, and one of them stamped a
// year ahead must not make the sender sleep for a year.
//
// At speed s > 0 an item is due (its timestamp − the previous item's) / s
// after the previous item was due; the first item is due at once. A step of
// more than `max_step` either way is not waited for: that item is due with
// the previous one, the step is counted as a jump (the largest is kept), and
// the items after it are paced from it. So one item stamped a year ahead
// costs two jumps (to it and back) and no waiting, and a gap in a recording
// longer than max_step is crossed at once. A backward step within max_step is
// due at once too, and the items after it are paced from the latest
// timestamp seen (no drift). Speed ≤ 0: every item is due at once.
//
// Timestamps are integer ticks of `tick` (nanoseconds for magvis::Time,
// microseconds for an LCM log's event timestamps); any int64 is handled
// without overflow.
#include <chrono>
#include <cstdint>

#include "magvis/core/time.hpp"

namespace magvis::net {

class Pacer {
 public:
  using Clock = std::chrono::steady_clock;
  /// The default bound on a step that is waited for: no recorded stream of
  /// magvis (IMU at tens to hundreds of Hz) pauses this long.
  static constexpr double kDefaultMaxStepS = 1.0;

  /// `speed`: 1 real time, 2 twice as fast, ≤ 0 not paced; `max_step` > 0;
  /// `tick`: the length of one timestamp unit (> 0).
  Pacer(double speed, Time max_step, Time tick = Time::fromNanoseconds(1));

  /// When the item stamped `t` (in ticks) is due; `now` anchors the first item.
  Clock::time_point due(std::int64_t t, Clock::time_point now = Clock::now());

  double speed() const { return speed_; }
  Time maxStep() const { return max_step_; }
  /// Steps longer than max_step (either way) not waited for.
  std::uint64_t jumps() const { return jumps_; }
  /// The largest such step: from and to (ticks), its size [s] (signed; 0 without jumps).
  std::int64_t largestJumpFrom() const { return jump_from_; }
  std::int64_t largestJumpTo() const { return jump_to_; }
  double largestJumpS() const { return jump_s_; }

 private:
  double speed_;
  Time max_step_;
  Time tick_;
  bool started_ = false;
  std::int64_t last_ = 0;    ///< the latest timestamp paced from [ticks]
  Clock::time_point due_{};  ///< when it was due
  std::uint64_t jumps_ = 0;
  std::int64_t jump_from_ = 0, jump_to_ = 0;
  double jump_s_ = 0.0;
};

}  // namespace magvis::net
