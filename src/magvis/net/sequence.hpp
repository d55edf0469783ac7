#pragma once
// Sequence accounting of received messages, per (type, source): every sender
// numbers its messages of one type 0, 1, 2, ... (header_t.seq), so the
// receiver sees loss as gaps and duplication or reordering as numbers at or
// below the last one.
//
// Rules, for a message with sequence number s from a (type, source) whose
// highest number so far is `last` (W: the restart window):
//   first message       the baseline: counted received; numbers before it are
//                       not counted lost (the receiver may have started late)
//   s == last + 1       in order
//   last + 1 < s ≤ last + W + 1
//                       s − last − 1 messages lost
//   s == last           duplicate
//   last − W ≤ s < last a late message, judged by what became of its number:
//                       missing (counted lost when the gap opened): out of
//                       order, and no longer lost; already received: a
//                       duplicate; before the first message: out of order
//   any other s         a break in the numbering: s == 0 with last > 0, s more
//                       than W below last, or s more than W + 1 above it. A
//                       break is judged by the next message of the stream:
//     - the next one continues from s (s < next ≤ s + W + 1): s starts a new
//       run. Backwards (s < last): the sender restarted, counted as a
//       restart, and the s messages 0 … s−1 of the new run are counted lost
//       (if s ≤ max_gap). Forwards: the s − last − 1 missing numbers are
//       counted lost if they are at most max_gap (a long outage); a larger
//       jump is no loss a receiver could have seen but a renumbering,
//       counted as a restart and never as lost messages.
//     - otherwise s was a stray number (a corrupt header): counted as a
//       stray, the stream goes on from `last`, and the next message is judged
//       again by these rules. The stray message itself came: if the next
//       message opens a gap, one of its numbers was the stray's and is not
//       counted lost.
//   A break not yet judged (the stream's last message so far) counts as a
//   stray in counts() and summary() until the next message comes.
// So one sequence number jumping to 2^62 costs one stray, not 2^62 lost
// messages (nor, when the numbers go on as before, a restart whose first
// thousands of messages are "lost"). A restart whose first messages are lost
// and which ran fewer than W messages before is indistinguishable from
// reordering; it is counted out of order until its numbers pass the old
// `last`.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "magvis/net/codec.hpp"

namespace magvis::net {

struct SequenceCounts {
  std::uint64_t received = 0;      ///< every message seen, whatever its number
  std::uint64_t lost = 0;          ///< missing numbers (gaps)
  std::uint64_t duplicates = 0;    ///< a number received before
  std::uint64_t out_of_order = 0;  ///< late: s < last (within the restart window), not received before
  std::uint64_t restarts = 0;      ///< new runs: sender restarts, renumberings beyond max_gap
  std::uint64_t strays = 0;        ///< stray numbers: breaks the next message did not continue
  std::uint64_t sources = 0;       ///< distinct sources (summaries only)

  SequenceCounts& operator+=(const SequenceCounts& o);
};

class SequenceTracker {
 public:
  /// A backward jump by more than this many numbers, or a forward jump by
  /// more than this plus one, is a break (judged by the next message).
  static constexpr std::int64_t kDefaultRestartWindow = 1000;
  /// The most messages one confirmed forward gap may count lost: over 40
  /// minutes of a 400 Hz IMU stream. A larger jump is a renumbering.
  static constexpr std::int64_t kDefaultMaxGap = 1'000'000;

  explicit SequenceTracker(std::int64_t restart_window = kDefaultRestartWindow, std::int64_t max_gap = kDefaultMaxGap)
      : restart_window_(restart_window), max_gap_(max_gap) {}

  /// Accounts one received message.
  void observe(MessageType type, std::int32_t source, std::int64_t seq);
  void observe(const Decoded& d) { observe(d.type, d.source, d.seq); }

  /// Counts of one (type, source); all zero if never seen.
  SequenceCounts counts(MessageType type, std::int32_t source) const;
  /// Counts of a type summed over its sources (`sources` = how many).
  SequenceCounts summary(MessageType type) const;
  /// Summed over every type and source.
  SequenceCounts total() const;

 private:
  /// What became of a number of the window below `last`.
  enum class Slot : std::uint8_t { kUnknown, kReceived, kMissing };
  struct Stream {
    std::int64_t last = 0;
    std::optional<std::int64_t> pending;  ///< a break not yet judged
    bool stray_slot = false;              ///< a stray just came: it fills one number of the next gap
    /// Missing numbers whose loss was not counted: a stray held one of them.
    std::uint64_t stray_credit = 0;
    /// The numbers (last − W, last] by number modulo W + 1.
    std::vector<Slot> window;
    SequenceCounts counts;
  };
  bool continues(const Stream& s, std::int64_t seq) const;
  void take(Stream& s, std::int64_t seq);
  Slot& slot(Stream& s, std::int64_t seq) const;
  /// The numbers after `from` and before `to` become missing (those within
  /// the window of `to`), `to` received.
  void advance(Stream& s, std::int64_t from, std::int64_t to) const;
  void confirm(Stream& s, std::int64_t seq);
  static SequenceCounts countsOf(const Stream& s);
  std::int64_t restart_window_;
  std::int64_t max_gap_;
  std::map<std::pair<MessageType, std::int32_t>, Stream> streams_;
};

}  // namespace magvis::net
