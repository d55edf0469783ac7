#include "magvis/net/sequence.hpp"

#include <algorithm>

namespace magvis::net {

SequenceCounts& SequenceCounts::operator+=(const SequenceCounts& o) {
  received += o.received;
  lost += o.lost;
  duplicates += o.duplicates;
  out_of_order += o.out_of_order;
  restarts += o.restarts;
  strays += o.strays;
  sources += o.sources;
  return *this;
}

namespace {
// Distance b − a without signed overflow (numbers come off the wire: any int64).
std::uint64_t distance(std::int64_t a, std::int64_t b) {
  return static_cast<std::uint64_t>(b) - static_cast<std::uint64_t>(a);
}
}  // namespace

// Whether `seq` belongs to the stream's run (in order, a gap within the
// window, a duplicate or a late message), rather than breaking it.
bool SequenceTracker::continues(const Stream& s, std::int64_t seq) const {
  if (seq == 0 && s.last > 0) return false;  // a restart from 0
  if (seq >= s.last) return distance(s.last, seq) <= static_cast<std::uint64_t>(restart_window_) + 1;
  return distance(seq, s.last) <= static_cast<std::uint64_t>(restart_window_);
}

SequenceTracker::Slot& SequenceTracker::slot(Stream& s, std::int64_t seq) const {
  if (s.window.empty()) s.window.assign(static_cast<std::size_t>(restart_window_) + 1, Slot::kUnknown);
  return s.window[static_cast<std::size_t>(static_cast<std::uint64_t>(seq) % s.window.size())];
}

void SequenceTracker::advance(Stream& s, std::int64_t from, std::int64_t to) const {
  const std::uint64_t span = distance(from, to);
  const std::uint64_t mark = std::min<std::uint64_t>(span, static_cast<std::uint64_t>(restart_window_) + 1);
  for (std::uint64_t i = 1; i < mark; ++i)
    slot(s, static_cast<std::int64_t>(static_cast<std::uint64_t>(to) - i)) = Slot::kMissing;
  slot(s, to) = Slot::kReceived;
}

// A message of the run.
void SequenceTracker::take(Stream& s, std::int64_t seq) {
  if (seq > s.last) {
    std::uint64_t gap = distance(s.last, seq) - 1;
    if (s.stray_slot && gap > 0) {
      --gap;  // the stray was one of them, with a corrupt number
      ++s.stray_credit;
    }
    s.counts.lost += gap;
    advance(s, s.last, seq);
    s.last = seq;
  } else if (seq == s.last) {
    ++s.counts.duplicates;
  } else {
    Slot& k = slot(s, seq);
    if (k == Slot::kReceived) {
      ++s.counts.duplicates;
    } else {
      ++s.counts.out_of_order;
      if (k == Slot::kMissing) {
        // It was counted lost when the gap opened (unless a stray held its place).
        if (s.stray_credit)
          --s.stray_credit;
        else if (s.counts.lost)
          --s.counts.lost;
      }
      k = Slot::kReceived;
    }
  }
  s.stray_slot = false;
}

// The pending break continued by `seq`: a new run from it.
void SequenceTracker::confirm(Stream& s, std::int64_t seq) {
  const std::int64_t p = *s.pending;
  const auto max_gap = static_cast<std::uint64_t>(max_gap_);
  // The window starts again from the new run (what it held is too far back).
  s.window.assign(s.window.size(), Slot::kUnknown);
  s.stray_credit = 0;
  if (p > s.last && distance(s.last, p) - 1 <= max_gap) {
    s.counts.lost += distance(s.last, p) - 1;  // a long outage
    advance(s, s.last, p);
  } else {
    ++s.counts.restarts;
    // A sender restarted from 0: the numbers before p are its new run's lost
    // messages (none for a negative p, none for an implausible count).
    if (p < s.last && p > 0 && static_cast<std::uint64_t>(p) <= max_gap) {
      s.counts.lost += static_cast<std::uint64_t>(p);
      advance(s, -1, p);
    } else {
      slot(s, p) = Slot::kReceived;
    }
  }
  s.counts.lost += distance(p, seq) - 1;
  advance(s, p, seq);
  s.last = seq;
  s.pending.reset();
  s.stray_slot = false;
}

void SequenceTracker::observe(MessageType type, std::int32_t source, std::int64_t seq) {
  auto [it, inserted] = streams_.try_emplace({type, source});
  Stream& s = it->second;
  ++s.counts.received;
  if (inserted) {
    s.last = seq;
    slot(s, seq) = Slot::kReceived;
    return;
  }
  if (s.pending) {
    const std::int64_t p = *s.pending;
    if (seq == p) {
      ++s.counts.duplicates;
      return;
    }
    if (seq > p && distance(p, seq) <= static_cast<std::uint64_t>(restart_window_) + 1) {
      confirm(s, seq);
      return;
    }
    ++s.counts.strays;  // not continued: a stray number
    s.pending.reset();
    s.stray_slot = true;
  }
  if (continues(s, seq)) {
    take(s, seq);
    return;
  }
  s.pending = seq;
}

SequenceCounts SequenceTracker::countsOf(const Stream& s) {
  SequenceCounts c = s.counts;
  if (s.pending) ++c.strays;  // not judged yet
  return c;
}

SequenceCounts SequenceTracker::counts(MessageType type, std::int32_t source) const {
  const auto it = streams_.find({type, source});
  if (it == streams_.end()) return {};
  SequenceCounts c = countsOf(it->second);
  c.sources = 1;
  return c;
}

SequenceCounts SequenceTracker::summary(MessageType type) const {
  SequenceCounts c;
  for (const auto& [key, stream] : streams_) {
    if (key.first != type) continue;
    c += countsOf(stream);
    ++c.sources;
  }
  return c;
}

SequenceCounts SequenceTracker::total() const {
  SequenceCounts c;
  for (const auto& [key, stream] : streams_) {
    c += countsOf(stream);
    ++c.sources;
  }
  return c;
}

}  // namespace magvis::net
