#include "magvis/net/sequence.hpp"

namespace magvis::net {

SequenceCounts& SequenceCounts::operator+=(const SequenceCounts& o) {
  received += o.received;
  lost += o.lost;
  duplicates += o.duplicates;
  out_of_order += o.out_of_order;
  restarts += o.restarts;
  sources += o.sources;
  return *this;
}

namespace {
// Distance b − a without signed overflow (numbers come off the wire: any int64).
std::uint64_t distance(std::int64_t a, std::int64_t b) {
  return static_cast<std::uint64_t>(b) - static_cast<std::uint64_t>(a);
}
}  // namespace

void SequenceTracker::observe(MessageType type, std::int32_t source, std::int64_t seq) {
  auto [it, inserted] = streams_.try_emplace({type, source});
  Stream& s = it->second;
  ++s.counts.received;
  if (inserted) {
    s.last = seq;
    return;
  }
  if (seq > s.last) {
    s.counts.lost += distance(s.last, seq) - 1;
    s.last = seq;
    return;
  }
  if (seq == s.last) {
    ++s.counts.duplicates;
    return;
  }
  const bool restarted = (seq == 0 && s.last > 0) ||
                         distance(seq, s.last) > static_cast<std::uint64_t>(restart_window_);
  if (restarted) {
    ++s.counts.restarts;
    // The new run starts at 0: numbers before seq are its lost messages (a
    // negative seq is no run of ours, nothing is counted lost for it).
    if (seq > 0) s.counts.lost += static_cast<std::uint64_t>(seq);
    s.last = seq;
    return;
  }
  ++s.counts.out_of_order;
}

SequenceCounts SequenceTracker::counts(MessageType type, std::int32_t source) const {
  const auto it = streams_.find({type, source});
  if (it == streams_.end()) return {};
  SequenceCounts c = it->second.counts;
  c.sources = 1;
  return c;
}

SequenceCounts SequenceTracker::summary(MessageType type) const {
  SequenceCounts c;
  for (const auto& [key, stream] : streams_) {
    if (key.first != type) continue;
    c += stream.counts;
    ++c.sources;
  }
  return c;
}

SequenceCounts SequenceTracker::total() const {
  SequenceCounts c;
  for (const auto& [key, stream] : streams_) {
    c += stream.counts;
    ++c.sources;
  }
  return c;
}

}  // namespace magvis::net
