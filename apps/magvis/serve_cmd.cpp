// `magvis serve --in URL --out URL --flight FLIGHT.h5`: the engine on live
// input (session::serve), stopped by SIGINT or SIGTERM, --idle-exit, or the
// end of an LCM log; the statistics go to --stats as JSON. Exit status 3:
// an LCM log was not served to its end.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

#include "cli_util.hpp"
#include "magvis/config/sections.hpp"
#include "magvis/core/format.hpp"
#include "magvis/ins/imu_errors.hpp"
#include "magvis/net/transport.hpp"
#include "magvis/session/flight_setup.hpp"
#include "magvis/session/map_stack_cost.hpp"
#include "magvis/session/serve.hpp"
#include "stop_signals.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("serve", msg); }

struct ServeArgs {
  std::string flight, map, tl, config, stats, ready;
  double history_s = 2.0;
  double imu_timeout_ms = 50.0;
  session::ServeOptions serve;
  session::LiveSetupArgs live;  // without --flight
};

// Without --flight: the map stack's cost from --max-alt (or the start + 3000
// m), refused beyond the budget with the estimate (session/map_tools.hpp);
// the estimated seconds (0: unknown).
double liveStackEstimate(const ServeArgs& a) {
  const double max_alt = a.live.max_alt_m;
  if (!std::isfinite(max_alt) || max_alt < 0.0)
    fail(format("--max-alt %g: expected a height ≥ 0 m (0: the start height + 3000 m)", max_alt));
  if (a.live.start.size() != 3 || a.map.empty()) return 0.0;  // setUpLive says what is missing
  if (max_alt > 0.0 && max_alt < a.live.start[2])
    fail(format("--max-alt %g m is below the start height %g m", max_alt, a.live.start[2]));
  auto m = session::readMapOrFlightMap(a.map);
  if (!m) return 0.0;  // setUpLive reports it
  const std::string what = max_alt > 0.0 ? format("--max-alt %g m", max_alt)
                                         : format("the start height %g m + 3000 m (--max-alt 0)", a.live.start[2]);
  auto cost = session::checkMapStackCost(*m, max_alt > 0.0 ? max_alt : a.live.start[2] + 3000.0, what);
  if (!cost) fail(cost.error().message);
  return cost->seconds;
}

void serve(const ServeArgs& a) {
  if (!(a.history_s >= config::kMinHistoryS && a.history_s <= config::kMaxHistoryS))
    fail(format("--history %g: expected %g … %g s (the range of engine.history_s; the history is allocated up front)",
                a.history_s, config::kMinHistoryS, config::kMaxHistoryS));
  if (!(a.imu_timeout_ms > 0.0)) fail("--imu-timeout " + std::to_string(a.imu_timeout_ms) + ": expected > 0 ms");
  const bool live_setup = a.flight.empty();
  if (!live_setup && (!a.live.start.empty() || !a.live.velocity.empty() || !a.live.attitude.empty()))
    fail("--start, --velocity and --attitude are for serving without --flight (the flight gives the initial state)");
  session::LiveSetupArgs la = a.live;
  la.map = a.map;
  la.config = a.config;
  la.tl = a.tl;
  const double estimate_s = live_setup ? liveStackEstimate(a) : 0.0;
  auto setup = [&] {
    ProgressTicker progress("serve", "continuing the map to the stack's levels", estimate_s);
    return live_setup ? session::setUpLive(la) : session::setUpFlight({a.flight, a.map, a.config, a.tl});
  }();
  if (!setup) fail(setup.error().message);
  setup->options.history_s = a.history_s;
  setup->options.imu_timeout_s = a.imu_timeout_ms * 1e-3;
  if (!setup->field_warning.empty()) std::fprintf(stderr, "magvis serve: warning: %s\n", setup->field_warning.c_str());

  StopSignals signals(false);  // no SA_RESTART: poll returns on a signal
  session::ServeOptions o = a.serve;
  o.start_at_first_imu = live_setup;
  o.stop = StopSignals::predicate();
  std::unique_ptr<ProgressTicker> building;
  o.building_engine = [&building, &a](bool done) {
    if (done)
      building.reset();
    else
      building = std::make_unique<ProgressTicker>(
          "serve", format("allocating the engine's %g s delayed-fusion history", a.history_s));
  };
  o.listening = [&a, &o](const std::string& url) {
    std::fprintf(stderr, "magvis serve: listening on %s%s%s\n", url.c_str(), o.out.empty() ? "" : ", solutions to ",
                 o.out.c_str());
    if (!a.ready.empty()) {
      std::ofstream r(a.ready);
      r << url << "\n";
      if (!r) fail(a.ready + ": write failed");
    }
  };
  auto r = session::serve(std::move(*setup), o);
  if (!r) fail(r.error().message);
  std::fputs(r->text.c_str(), stdout);
  if (!a.stats.empty()) {
    std::ofstream j(a.stats);
    j << r->stats_json;
    if (!j) fail(a.stats + ": write failed");
    std::printf("wrote %s\n", a.stats.c_str());
  }
  std::fflush(stdout);
  for (const std::string& w : r->warnings) std::fprintf(stderr, "magvis serve: warning: %s\n", w.c_str());
  if (!r->complete) throw CLI::RuntimeError(kExitIncomplete);
}

}  // namespace

void addServe(CLI::App& app) {
  auto a = std::make_shared<ServeArgs>();
  a->serve.receive_buffer = net::UdpReceiver::kReceiveBufferBytes;
  CLI::App* cmd = app.add_subcommand(
      "serve",
      "Run the engine on live input: LCM-encoded samples (IMU, scalar and vector magnetometer, barometer,\n"
      "position fixes) arrive on --in, each goes into the engine as it comes (late aids within the horizon\n"
      "are fused at their own time), and the solution of every IMU sample is published on --out at once.\n"
      "The engine is set up from a magvis-flight file (--flight: its map, main field, IMU model and initial\n"
      "state, as `magvis run` does), so a flight streamed by `magvis replay` gives the same final solutions\n"
      "(-o) as `magvis run` of the file; or, without one, from --map, --start (and --velocity, --attitude,\n"
      "--imu-grade, ...), starting at the first IMU sample. Stops on SIGINT/SIGTERM, after --idle-exit seconds without input,\n"
      "or at the end of an LCM log; then prints and writes (--stats) the messages in and out per type, the\n"
      "messages lost (from the sequence numbers), the malformed datagrams by kind, every sample's outcome,\n"
      "and the latency percentiles from a datagram's arrival to its solution being sent. Anomalies of the\n"
      "input (samples too far ahead, stray sequence numbers, jumps in a log's timestamps) are warnings;\n"
      "exit status 3 if an LCM log was not served to its end.\n"
      "URLs: udp://127.0.0.1:PORT or udp://[::1]:PORT (loopback only; port 0 picks one, see --ready), or an\n"
      "LCM URL (memq://, udpm://... on a deployment), or file://LOG[?speed=S&max_step=S] to serve a recorded\n"
      "log, paced by its timestamps (a step longer than max_step, 1 s, is not waited for).");
  cmd->add_option("--in", a->serve.in, "Input URL")->required();
  cmd->add_option("--out", a->serve.out, "Solution output URL (none: solutions are not published)");
  cmd->add_option("--flight", a->flight,
                  "magvis-flight file the engine is set up from (map, main field, IMU model, initial state);\n"
                  "without it: --map and --start (the engine starts at the first IMU sample)");
  cmd->add_option("--start", a->live.start, "Without --flight: initial position LAT,LON,H [deg, deg, m]")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--velocity", a->live.velocity, "Without --flight: initial velocity VN,VE,VD [m/s] (default 0)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--attitude", a->live.attitude, "Without --flight: initial attitude ROLL,PITCH,YAW [deg] (default 0)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--imu-grade", a->live.imu_grade,
                  std::string("Without --flight: IMU grade for the error model: ") + ins::kGradeNames)
      ->capture_default_str();
  cmd->add_option("--imu-rate", a->live.imu_rate_Hz, "Without --flight: nominal IMU rate [Hz]")->capture_default_str();
  cmd->add_option("--mag-rate", a->live.mag_rate_Hz, "Without --flight: scalar magnetometer rate [Hz]")
      ->capture_default_str();
  cmd->add_option("--year", a->live.year, "Without --flight: decimal year for the main field")->capture_default_str();
  cmd->add_option("--max-alt", a->live.max_alt_m,
                  "Without --flight: highest height flown, for the map's continuation [m] (0: start + 3000);\n"
                  "refused, with the estimate, when continuing the map that high would take too long")
      ->capture_default_str();
  cmd->add_option("--model-dir", a->live.field.dir, "Without --flight: folder of the WMM files (GeographicLib format)");
  cmd->add_flag("--allow-dipole", a->live.field.allow_dipole,
                "Without --flight: the built-in dipole if the WMM files are absent (simulation only)");
  cmd->add_option(
      "--map", a->map,
      "Anomaly map (a map file or folder, or a magvis-flight file: its /map); default: the one in the flight file");
  cmd->add_option("--tl", a->tl, "Tolles-Lawson coefficient file (from `magvis calibrate`)");
  cmd->add_option("--config", a->config, "Filter configuration (YAML, docs/file-formats.md)");
  cmd->add_option("-o,--output", a->serve.output,
                  "Folder for the final solutions (solution.h5, solution.csv, innovations.csv), as `magvis run`");
  cmd->add_option("--stats", a->stats, "Statistics file (JSON) written when serve stops");
  cmd->add_option(
         "--latency-window", a->serve.latency_window_s,
         "Also give the latency percentiles per window of S seconds of flight time (at least 1; 0: overall only)")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            const double s = std::strtod(v.c_str(), nullptr);
            return s == 0.0 || (s >= 1.0 && s <= 86400.0) ? ""
                                                          : "--latency-window " + v + ": expected 0 or [1, 86400] s";
          },
          "S"));
  cmd->add_option("--ready", a->ready, "File to write the bound input URL into once listening");
  cmd->add_option("--idle-exit", a->serve.idle_exit_s, "Stop after this long without input [s] (0: never)")
      ->capture_default_str();
  cmd->add_option("--history", a->history_s, "Delayed-fusion horizon [s] (0: off; at most 60)")->capture_default_str();
  cmd->add_option("--imu-timeout", a->imu_timeout_ms, "Count an IMU timeout after this long without IMU [ms]")
      ->capture_default_str();
  cmd->add_option("--source", a->serve.source, "Source id of the published solutions")->capture_default_str();
  cmd->add_option("--receive-buffer", a->serve.receive_buffer,
                  "udp://: kernel receive buffer to ask for [bytes] (datagrams dropped when it is full are counted)")
      ->capture_default_str();
  cmd->callback([a] { serve(*a); });
}

}  // namespace magvis::app
