#pragma once
// The messages of a Receiver as a SampleSource (sample/sample.hpp): for a
// consumer that pulls a live or logged stream one item at a time (a script,
// a test, a replay of an LCM log through the engine). Items come in arrival
// order, as they were sent: a live stream is not re-sorted (the engine's
// delayed-measurement history takes samples that arrive late). Solutions are
// outputs, not samples: they are skipped and counted. Datagrams that do not
// decode are counted by kind (decoder()), never passed on. The source ends
// when no message has come for `idle`.
//
// `magvis serve` keeps its own receive loop: it wakes on timeouts to judge the
// health, print statistics and stop on a signal, which a pull interface that
// ends on silence does not offer.
#include <cstdint>
#include <deque>
#include <optional>

#include "magvis/core/result.hpp"
#include "magvis/core/time.hpp"
#include "magvis/net/transport.hpp"
#include "magvis/sample/sample.hpp"

namespace magvis::net {

class ReceiverSource : public SampleSource {
 public:
  /// `receiver` must outlive the source.
  ReceiverSource(Receiver& receiver, Time idle) : receiver_(receiver), idle_(idle) {}
  Result<std::optional<FlightItem>> next() override;

  const DecodeCounter& decoder() const { return decoder_; }
  std::uint64_t solutionsSkipped() const { return solutions_skipped_; }

 private:
  Receiver& receiver_;
  Time idle_;
  std::deque<FlightItem> queue_;
  DecodeCounter decoder_;
  std::uint64_t solutions_skipped_ = 0;
};

}  // namespace magvis::net
