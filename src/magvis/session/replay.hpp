#pragma once
// A recorded or simulated flight streamed as LCM-encoded messages (`magvis
// replay`), paced by the wall clock (speed 1: real time; 0: as fast as it can
// send). Each sample is sent when it became available: the IMU, magnetometer
// and barometer samples at their time, a position fix at its `available` time
// (exposure plus processing), so a receiver sees the fixes late, as it would
// live. What is sent can also be recorded in an LCM log (lcm-logger's format).
// The wait is bounded: a sample more than max_step_s from the previous one
// (a gap, or a corrupt time such as one a year ahead) is sent without
// waiting, and counted (net/pacer.hpp).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/net/codec.hpp"
#include "magvis/net/fault_injector.hpp"
#include "magvis/net/pacer.hpp"

namespace magvis::session {

struct ReplayOptions {
  std::string flight;       ///< the flight's name in messages and the printout (its file)
  std::string to;           ///< destination URL (net::openSender); empty: none
  std::string record;       ///< LCM log to record the stream in; empty: none
  double speed = 1.0;       ///< 1 real time, 2 twice as fast; <= 0 as fast as possible
  double duration_s = 0.0;  ///< stream only the first S seconds (<= 0: all)
  /// The longest step between two samples' times that is waited for [s]; a
  /// longer one (either way) is sent at once and counted as a jump.
  double max_step_s = net::Pacer::kDefaultMaxStepS;
  int source = 1;  ///< source id in the message headers
  /// Faults injected into the stream (net/fault_injector.hpp); none by default.
  net::FaultPlan faults;
};

struct ReplayResult {
  double span_s = 0.0;                                       ///< flight time streamed
  double wall_s = 0.0;                                       ///< wall time it took
  std::array<std::uint64_t, net::kMessageTypeCount> sent{};  ///< per message type
  std::uint64_t late = 0;                                    ///< paced messages sent more than 1 ms after their time
  double worst_late_ms = 0.0;
  std::uint64_t jumps = 0;      ///< steps longer than max_step_s, not waited for
  double largest_jump_s = 0.0;  ///< the largest of them (signed)
  Time largest_jump_from, largest_jump_to;
  /// Injected faults: messages hit per kind and message type, and per fault of the plan.
  std::array<std::array<std::uint64_t, net::kMessageTypeCount>, net::kFaultKindCount> fault_hits{};
  std::vector<std::uint64_t> hits_per_fault;
};

/// Streams the flight; errors: no IMU samples, a destination or log that cannot be opened or written.
Result<ReplayResult> replay(io::FlightReader& f, const ReplayOptions& o);
/// The printout (three lines; two when not paced; one more with time jumps).
std::string text(const ReplayOptions& o, const ReplayResult& r);
/// The figures as JSON (`replay --stats`): sent per type, the pacing, the
/// injected faults per kind and type and per fault.
std::string statsJson(const ReplayOptions& o, const ReplayResult& r);

}  // namespace magvis::session
