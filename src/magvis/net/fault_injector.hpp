#pragma once
// Faults injected into a stream of wire samples (`magvis replay --faults`),
// for soak tests of a receiver: what a link or a sensor does wrong, in
// windows of flight time. Each message passes the faults in the plan's order:
//
//   outage     the sensor produces nothing: the message is not sent and takes
//              no sequence number (a receiver sees a pause, not a loss)
//   drop       the link loses it: it takes its sequence number and is not
//              sent (a receiver sees a gap in the numbers)
//   nan        its measured values become NaN (time and sequence kept)
//   future     its time stamp moves shift_s ahead (a corrupt clock)
//   clock_jump its time stamp moves shift_s back (a clock stepped back for
//              the window: later samples are stamped before earlier ones)
//   delay      it is sent shift_s of flight time later, after messages that
//              follow it (reordering; its stamp is unchanged)
//   duplicate  it is sent twice with the same sequence number
//
// A window [from_s, to_s) is in seconds of flight time from the stream's
// start, taken at the message's send time (before any delay). `fraction` of
// the window's messages of the listed types are hit, chosen by a hash of the
// plan's seed, the fault, the type and the sequence number, so the same plan
// hits the same messages whatever the pacing. A window shorter than a
// sensor's period hits at most one of its samples.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/core/time.hpp"
#include "magvis/net/codec.hpp"

namespace magvis::net {

enum class FaultKind { outage, drop, nan, future, clock_jump, delay, duplicate };
constexpr std::size_t kFaultKindCount = 7;
const char* toString(FaultKind k);

struct Fault {
  FaultKind kind = FaultKind::drop;
  double from_s = 0.0, to_s = 0.0;  ///< the window [from_s, to_s) of flight time from the start [s]
  /// The message types it hits (bit k: MessageType k); all sample types by default.
  std::uint32_t types = (1u << kMessageTypeCount) - 1u;
  double fraction = 1.0;  ///< share of the window's messages hit, in [0, 1]
  double shift_s = 0.0;   ///< future, clock_jump: the stamp's shift; delay: the send delay [s] (> 0)
};

struct FaultPlan {
  std::vector<Fault> faults;
  std::uint64_t seed = 1;
};

/// A plan's consistency: windows with from_s < to_s, fractions in [0, 1],
/// shifts positive and finite for future, clock_jump and delay; errors name
/// the fault by its index ("faults[2]: ...").
Result<void> checkFaultPlan(const FaultPlan& plan);

/// What to send: the sample (as changed), its sequence number and when.
struct Outgoing {
  Time send_at;
  WireSample sample;
  std::int64_t seq = 0;
};

class FaultInjector {
 public:
  /// `start`: flight time 0 of the windows (the stream's first time).
  FaultInjector(FaultPlan plan, Time start);

  /// A message of the stream, due at `at`; numbered here (per type 0, 1, …).
  void push(Time at, const WireSample& sample);
  /// The next message due at or before `upto`, in send order (ties: in the
  /// order pushed); none when nothing is due.
  std::optional<Outgoing> pop(Time upto);
  bool empty() const { return queue_.empty(); }

  /// Messages hit by each fault of the plan (by index).
  const std::vector<std::uint64_t>& hits() const { return hits_; }
  /// Messages hit per kind and message type.
  std::uint64_t hits(FaultKind k, MessageType t) const {
    return by_kind_[static_cast<std::size_t>(k)][static_cast<std::size_t>(t)];
  }
  const FaultPlan& plan() const { return plan_; }

 private:
  bool hit(std::size_t fault, MessageType type, std::int64_t seq) const;
  FaultPlan plan_;
  Time start_;
  std::array<std::int64_t, kMessageTypeCount> next_seq_{};
  std::uint64_t order_ = 0;
  std::multimap<std::pair<Time, std::uint64_t>, Outgoing> queue_;
  std::vector<std::uint64_t> hits_;
  std::array<std::array<std::uint64_t, kMessageTypeCount>, kFaultKindCount> by_kind_{};
};

}  // namespace magvis::net
