#pragma once
// The engine on live input (`magvis serve`): LCM-encoded samples arrive on a
// receiver (net::openReceiver: udp://127.0.0.1:PORT or an LCM URL), each is
// pushed into the engine as it arrives (late aids within the horizon are
// fused at their own time, engine/engine.hpp), and the real-time solution of
// every IMU sample is published at once. The input accounting, the message
// loss from the sequence numbers, the malformed datagrams and the latency
// from a datagram's arrival to its solution being sent are gathered until the
// service stops (its stop predicate, idle input, or the end of an LCM log).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "magvis/core/result.hpp"
#include "magvis/session/flight_setup.hpp"

namespace magvis::session {

struct ServeOptions {
  std::string in;            ///< input URL
  std::string out;           ///< solution output URL; empty: not published
  std::string output;        ///< folder for the final solutions; empty: none
  double idle_exit_s = 0.0;  ///< stop after this long without input [s] (0: never)
  int source = 1;            ///< source id of the published solutions
  int receive_buffer = 0;    ///< udp://: the kernel receive buffer [bytes] (0: the default)
  /// The latency percentiles also per window of this many seconds of flight
  /// time from the first solution (0: overall only).
  double latency_window_s = 0.0;
  /// Without a flight file the initial state's time is the first IMU
  /// sample's start, once the next start_confirmations IMU samples confirm
  /// it (each later than the one before by at most the engine's max_lead_s):
  /// a first sample stamped a year ahead does not start the engine a year
  /// ahead; it is dropped, counted and warned of (docs/real-time.md).
  bool start_at_first_imu = false;
  std::size_t start_confirmations = 2;                    ///< IMU samples that must follow the first before the start
  std::function<bool()> stop;                             ///< polled; true: stop
  std::function<void(const std::string& url)> listening;  ///< once the input is bound
  /// Before (false) and after (true) the engine is built: its history is
  /// allocated then, which takes a second for a 60 s horizon.
  std::function<void(bool done)> building_engine;
};

struct ServeResult {
  std::string text;        ///< the printout
  std::string stats_json;  ///< the statistics, as --stats writes them
  /// Anomalies of the input, each a line (also in text and stats_json):
  /// samples rejected as future, stray or restarted sequence numbers, jumps in
  /// a log's timestamps, a corrupt log, a log not served to its end.
  std::vector<std::string> warnings;
  /// False when a finite input (an LCM log) was not served to its end.
  bool complete = true;
};

/// Runs the engine of `setup` on the input until it stops.
Result<ServeResult> serve(FlightSetup setup, const ServeOptions& o);

}  // namespace magvis::session
