// `magvis replay FLIGHT.h5 --to URL`: streams a recorded or simulated flight
// as LCM-encoded messages paced by the wall clock (session/replay.hpp);
// --record writes what is sent to an LCM log (lcm-logger's format).
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "cli_util.hpp"
#include "magvis/config/fault_plan.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/session/replay.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("replay", msg); }

struct ReplayArgs : session::ReplayOptions {
  std::string faults_file, stats;
};

void replay(ReplayArgs& a) {
  if (a.to.empty() && a.record.empty()) fail("nothing to do: give --to URL and/or --record LOG");
  if (!(a.speed >= 0.0)) fail("--speed " + std::to_string(a.speed) + ": expected ≥ 0 (0: as fast as possible)");
  if (!(a.duration_s >= 0.0)) fail("--duration " + std::to_string(a.duration_s) + ": expected ≥ 0 s");
  if (!(a.max_step_s > 0.0 && a.max_step_s <= 86400.0))
    fail("--max-step " + std::to_string(a.max_step_s) + ": expected a step in (0, 86400] s");
  if (!a.faults_file.empty()) {
    auto plan = config::readFaultPlan(a.faults_file);
    if (!plan) fail(plan.error().message);
    a.faults = std::move(*plan);
  }
  auto fl = io::FlightReader::open(a.flight);
  if (!fl) fail(fl.error().message + "\n(`magvis replay` streams magvis-flight files, e.g. from `magvis simulate`)");
  auto r = session::replay(**fl, a);
  if (!r) fail(r.error().message);
  std::fputs(session::text(a, *r).c_str(), stdout);
  if (!a.stats.empty()) {
    std::ofstream out(a.stats);
    out << session::statsJson(a, *r);
    if (!out.flush()) fail(a.stats + ": cannot write the statistics");
  }
}

}  // namespace

void addReplay(CLI::App& app) {
  auto a = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand(
      "replay",
      "Stream a recorded or simulated flight (magvis-flight file) as LCM-encoded messages, paced by the wall\n"
      "clock: IMU, scalar and vector magnetometer and barometer samples at their time, position fixes at the\n"
      "time they became available (exposure plus processing), each type numbered 0, 1, 2, ... from this\n"
      "source. --to udp://127.0.0.1:PORT (loopback only) or an LCM URL (file://LOG?mode=w writes a log);\n"
      "--record LOG also writes what is sent to an LCM log (lcm-logger's format, for lcm-logplayer or\n"
      "`magvis serve --in file://LOG?mode=r`).");
  cmd->add_option("FLIGHT", a->flight, "Flight file (.h5, magvis-flight)")->required();
  cmd->add_option("--to", a->to, "Destination URL");
  cmd->add_option("--record", a->record, "LCM log file to record the stream in");
  cmd->add_option("--speed", a->speed, "Pace: 1 real time, 2 twice as fast, 0 as fast as possible")
      ->capture_default_str();
  cmd->add_option("--duration", a->duration_s, "Stream only the first S seconds (0: all)")->capture_default_str();
  cmd->add_option("--max-step", a->max_step_s,
                  "Longest step between two samples' times that is waited for [s]; a longer one (a gap, a\n"
                  "corrupt time) is sent at once and counted")
      ->capture_default_str();
  cmd->add_option("--source", a->source, "Source id in the message headers")->capture_default_str();
  cmd->add_option("--faults", a->faults_file,
                  "Fault plan (YAML, format magvis-faults): outages, drops, NaN values, stamps ahead or\n"
                  "stepped back, delays and duplicates injected in windows of flight time (soak tests)");
  cmd->add_option("--stats", a->stats, "Write the figures (sent per type, faults injected) as JSON");
  cmd->callback([a] { replay(*a); });
}

}  // namespace magvis::app
