// `magvis serve --in URL --out URL --flight FLIGHT.h5`: the engine on live
// input. Samples come in LCM-encoded (udp://127.0.0.1:PORT, or any LCM URL),
// each is pushed into the engine as it arrives (late aids are fused at their
// own time, engine/engine.hpp), and the real-time solution of every IMU sample
// is published at once. The input accounting, the message loss from the
// sequence numbers, the malformed datagrams and the latency from the
// datagram's arrival to its solution being sent are written to --stats as JSON
// when serve stops (SIGINT, SIGTERM, --idle-exit, or the end of an LCM log).
#include <sys/stat.h>

#include <csignal>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "cli_util.hpp"
#include "flight_setup.hpp"
#include "magvis/ins/imu_errors.hpp"
#include "magvis/net/latency.hpp"
#include "magvis/net/transport.hpp"
#include "run_eval.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("serve", msg); }

volatile std::sig_atomic_t g_stop = 0;
extern "C" void onSignal(int) { g_stop = 1; }

struct ServeArgs {
  std::string in, out, flight, map, tl, config, output, stats, ready;
  double idle_exit_s = 0.0;
  double history_s = 2.0;
  double imu_timeout_ms = 50.0;
  int source = 1;
  int receive_buffer = net::UdpReceiver::kReceiveBufferBytes;
  LiveSetupArgs live;  // without --flight
};

using Clock = std::chrono::steady_clock;

NavSolutionSample toWire(const engine::Solution& s) {
  NavSolutionSample w;
  w.t = s.t;
  w.lat_rad = s.state.lla.lat_rad;
  w.lon_rad = s.state.lla.lon_rad;
  w.h_m = s.state.lla.h_m;
  w.v_eb_n = s.state.v_eb_n;
  w.q_n_b = s.state.q_n_b;
  for (int k = 0; k < filter::st::kDim; ++k) w.sigma[static_cast<std::size_t>(k)] = s.sigma[k];
  w.health = s.health;
  w.mag_bias_nT = s.mag_bias_nT;
  return w;
}

void serve(const ServeArgs& a) {
  if (!(a.history_s >= 0.0)) fail("--history " + std::to_string(a.history_s) + ": expected ≥ 0 s");
  if (!(a.imu_timeout_ms > 0.0)) fail("--imu-timeout " + std::to_string(a.imu_timeout_ms) + ": expected > 0 ms");
  const bool live_setup = a.flight.empty();
  if (!live_setup && (!a.live.start.empty() || !a.live.velocity.empty() || !a.live.attitude.empty()))
    fail("--start, --velocity and --attitude are for serving without --flight (the flight gives the initial state)");
  LiveSetupArgs la = a.live;
  la.map = a.map;
  la.config = a.config;
  la.tl = a.tl;
  auto setup = live_setup ? setUpLive(la) : setUpFlight({a.flight, a.map, a.config, a.tl});
  if (!setup) fail(setup.error().message);
  setup->options.history_s = a.history_s;
  setup->options.imu_timeout_s = a.imu_timeout_ms * 1e-3;
  if (!setup->field_warning.empty()) std::fprintf(stderr, "magvis serve: warning: %s\n", setup->field_warning.c_str());

  if (a.receive_buffer < 4096) fail("--receive-buffer " + std::to_string(a.receive_buffer) + ": expected ≥ 4096 bytes");
  Result<std::unique_ptr<net::Receiver>> receiver = Error{""};
  net::UdpReceiver* udp = nullptr;
  if (a.in.compare(0, 6, "udp://") == 0) {
    auto u = net::UdpReceiver::open(a.in, a.receive_buffer);
    if (!u) fail(u.error().message);
    udp = u->get();
    receiver = std::unique_ptr<net::Receiver>(std::move(*u));
  } else {
    receiver = net::openReceiver(a.in);
  }
  if (!receiver) fail(receiver.error().message);
  const std::string in_url = udp ? udp->url() : a.in;
  std::unique_ptr<net::Sender> sender;
  if (!a.out.empty()) {
    auto s = net::openSender(a.out, a.source);
    if (!s) fail(s.error().message);
    sender = std::move(*s);
  }
  std::unique_ptr<RunOutput> output;
  if (!a.output.empty()) {
    ::mkdir(a.output.c_str(), 0755);
    const auto every = static_cast<std::size_t>(std::max(1.0, std::round(0.1 / setup->options.imu_period_s)));
    auto o = RunOutput::create(a.output, 1, every);
    if (!o) fail(o.error().message);
    output = std::move(*o);
  }

  // Counts of what came in and went out.
  std::array<std::uint64_t, net::kMessageTypeCount> in{};
  std::uint64_t sent = 0, send_errors = 0, imu_timeouts = 0, mag_timeout_solutions = 0;
  std::string last_send_error;
  net::LatencyHistogram latency;
  net::DecodeCounter decoder;
  Clock::time_point receipt{};  // of the message being processed
  // The engine: built now from a flight file, or (without one) at the first
  // IMU sample, whose start is the initial state's time; aids before it are
  // counted and not used.
  std::unique_ptr<engine::Engine> engine;
  std::array<std::uint64_t, net::kMessageTypeCount> before_start{};
  const auto onLive = [&](const engine::Solution& s) {
    if (s.health & engine::kHealthMagTimeout) ++mag_timeout_solutions;
    if (sender) {
      if (auto r = sender->send(toWire(s)); !r) {
        ++send_errors;
        last_send_error = r.error().message;
      } else {
        ++sent;
      }
    }
    latency.add(std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - receipt).count());
  };
  const auto build = [&](Time t0) {
    if (live_setup) setup->start.t = t0;
    auto made = setup->makeEngine();
    if (!made) fail(made.error().message);
    engine = std::move(*made);
    engine->onSolution(onLive);
    if (output) output->attach(*engine);
  };
  if (!live_setup) build(setup->start.t);

  struct sigaction sa {};
  sa.sa_handler = onSignal;  // no SA_RESTART: poll returns on a signal
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);

  std::fprintf(stderr, "magvis serve: listening on %s%s%s\n", in_url.c_str(), a.out.empty() ? "" : ", solutions to ",
               a.out.c_str());
  if (!a.ready.empty()) {
    std::ofstream r(a.ready);
    r << in_url << "\n";
    if (!r) fail(a.ready + ": write failed");
  }

  const Clock::time_point start = Clock::now();
  Clock::time_point last_message = start, last_imu{};
  bool imu_seen = false, in_imu_timeout = false;
  std::string stop_reason = "signal";
  std::string receive_error;
  const auto handler = [&](const net::RawMessage& raw) {
    auto d = decoder.decode(raw);
    last_message = Clock::now();
    if (!d) return;  // counted by kind
    ++in[static_cast<std::size_t>(d.value().type)];
    receipt = raw.received;
    if (!engine) {
      if (const auto* imu = std::get_if<ImuSample>(&d.value().sample); imu && imu->dt.nanoseconds() > 0)
        build(imu->t - imu->dt);
      else if (d.value().type != net::MessageType::camera_frame && d.value().type != net::MessageType::solution) {
        ++before_start[static_cast<std::size_t>(d.value().type)];
        return;
      }
    }
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, ImuSample>) {
            imu_seen = true;
            in_imu_timeout = false;
            last_imu = raw.received;
          }
          if constexpr (std::is_same_v<T, ImuSample> || std::is_same_v<T, ScalarMagSample> ||
                        std::is_same_v<T, VectorMagSample> || std::is_same_v<T, BaroSample> ||
                        std::is_same_v<T, PositionFix>)
            engine->push(x);
          // Camera frame metadata (no pixels on the wire) and solutions are counted only.
        },
        d.value().sample);
  };
  while (!g_stop) {
    auto n = (*receiver)->receive(Time::fromSeconds(0.01), handler);
    if (!n) {
      receive_error = n.error().message;
      stop_reason = a.in.compare(0, 7, "file://") == 0 ? "end of log" : "receive error";
      break;
    }
    const Clock::time_point now = Clock::now();
    if (imu_seen && !in_imu_timeout &&
        std::chrono::duration<double>(now - last_imu).count() > setup->options.imu_timeout_s) {
      in_imu_timeout = true;
      ++imu_timeouts;
    }
    if (a.idle_exit_s > 0.0 && std::chrono::duration<double>(now - last_message).count() > a.idle_exit_s) {
      stop_reason = "idle for " + jsonNumber(a.idle_exit_s) + " s";
      break;
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  // Messages lost (from the sequence numbers: in transport or dropped on a
  // full receive buffer) are the engine's dropped samples.
  const net::SequenceTracker& seq = decoder.sequence();
  const std::pair<net::MessageType, engine::Sensor> kinds[] = {
      {net::MessageType::imu, engine::Sensor::kImu},
      {net::MessageType::scalar_mag, engine::Sensor::kScalarMag},
      {net::MessageType::vector_mag, engine::Sensor::kVectorMag},
      {net::MessageType::baro, engine::Sensor::kBaro},
      {net::MessageType::position_fix, engine::Sensor::kPositionFix}};
  const std::uint64_t buffer_drops = udp ? udp->bufferDrops() : 0;
  engine::Accounting acc;
  if (engine) {
    for (const auto& [type, sensor] : kinds) engine->recordDropped(sensor, seq.summary(type).lost);
    engine->flush();
    acc = engine->accounting();
  }
  if (output)
    if (auto r = output->finish(); !r) fail(r.error().message);
  std::uint64_t early = 0;
  for (std::uint64_t n : before_start) early += n;

  // Report.
  std::uint64_t lost = 0;
  for (std::size_t k = 0; k < net::kMessageTypeCount; ++k) lost += seq.summary(static_cast<net::MessageType>(k)).lost;
  std::printf("serve         %s: stopped (%s) after %.1f s\n", in_url.c_str(), stop_reason.c_str(), wall);
  if (!receive_error.empty() && stop_reason != "end of log") std::printf("              %s\n", receive_error.c_str());
  std::printf("messages in  ");
  for (std::size_t k = 0; k < net::kMessageTypeCount; ++k)
    if (in[k]) std::printf(" %s %llu", net::toString(static_cast<net::MessageType>(k)), static_cast<unsigned long long>(in[k]));
  std::printf("; lost %llu, malformed %llu", static_cast<unsigned long long>(lost),
              static_cast<unsigned long long>(decoder.refusedTotal()));
  if (udp) std::printf("; dropped by the full receive buffer %llu", static_cast<unsigned long long>(buffer_drops));
  std::printf("\n");
  if (decoder.refusedTotal()) std::printf("              last malformed: %s\n", decoder.lastError().c_str());
  std::printf("solutions out %llu%s; latency p50 %.0f us, p99 %.0f us, max %.0f us (arrival to solution sent)\n",
              static_cast<unsigned long long>(sent), sender ? "" : " (no --out)", latency.quantileUs(0.5),
              latency.quantileUs(0.99), latency.maxUs());
  if (send_errors) std::printf("              %llu sends failed, last: %s\n", static_cast<unsigned long long>(send_errors), last_send_error.c_str());
  if (early) std::printf("              %llu aiding samples before the first IMU sample not used\n", static_cast<unsigned long long>(early));
  if (!engine) std::printf("              no IMU sample came in: the engine never started\n");
  printAccounting(acc);

  if (!a.stats.empty()) {
    std::ofstream j(a.stats);
    const auto perType = [&](auto get) {
      std::ostringstream s;
      s << "{";
      for (std::size_t k = 0; k < net::kMessageTypeCount; ++k)
        s << (k ? ", " : "") << "\"" << net::toString(static_cast<net::MessageType>(k)) << "\": " << get(k);
      s << "}";
      return s.str();
    };
    const auto counts = [&](std::size_t k) { return seq.summary(static_cast<net::MessageType>(k)); };
    j << "{\n  \"in_url\": \"" << in_url << "\",\n  \"out_url\": \"" << a.out << "\",\n  \"stop\": \"" << stop_reason
      << "\",\n  \"wall_s\": " << jsonNumber(wall) << ",\n  \"in\": " << perType([&](std::size_t k) { return in[k]; })
      << ",\n  \"out\": {\"solution\": " << sent << ", \"send_errors\": " << send_errors << "}"
      << ",\n  \"lost\": " << perType([&](std::size_t k) { return counts(k).lost; })
      << ",\n  \"duplicates\": " << perType([&](std::size_t k) { return counts(k).duplicates; })
      << ",\n  \"out_of_order\": " << perType([&](std::size_t k) { return counts(k).out_of_order; })
      << ",\n  \"restarts\": " << perType([&](std::size_t k) { return counts(k).restarts; })
      << ",\n  \"receive_buffer_drops\": " << buffer_drops
      << ",\n  \"before_start\": " << perType([&](std::size_t k) { return before_start[k]; })
      << ",\n  \"malformed\": {\"total\": " << decoder.refusedTotal();
    for (std::size_t k = 0; k < net::kDecodeErrorKindCount; ++k)
      j << ", \"" << net::toString(static_cast<net::DecodeErrorKind>(k))
        << "\": " << decoder.refused(static_cast<net::DecodeErrorKind>(k));
    j << "},\n  \"accounting\": " << accountingJson(acc) << ",\n  \"health\": {\"imu_timeouts\": " << imu_timeouts
      << ", \"mag_timeout_solutions\": " << mag_timeout_solutions << "}"
      << ",\n  \"latency_us\": {\"count\": " << latency.count() << ", \"p50\": " << jsonNumber(latency.quantileUs(0.5))
      << ", \"p99\": " << jsonNumber(latency.quantileUs(0.99)) << ", \"max\": " << jsonNumber(latency.maxUs())
      << ", \"mean\": " << jsonNumber(latency.meanUs()) << "}\n}\n";
    if (!j) fail(a.stats + ": write failed");
    std::printf("wrote %s\n", a.stats.c_str());
  }
}

}  // namespace

void addServe(CLI::App& app) {
  auto a = std::make_shared<ServeArgs>();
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
      "and the latency percentiles from a datagram's arrival to its solution being sent.\n"
      "URLs: udp://127.0.0.1:PORT or udp://[::1]:PORT (loopback only; port 0 picks one, see --ready), or an\n"
      "LCM URL (memq://, file://LOG?mode=r to serve a recorded log, udpm://... on a deployment).");
  cmd->add_option("--in", a->in, "Input URL")->required();
  cmd->add_option("--out", a->out, "Solution output URL (none: solutions are not published)");
  cmd->add_option("--flight", a->flight,
                  "magvis-flight file the engine is set up from (map, main field, IMU model, initial state);\n"
                  "without it: --map and --start (the engine starts at the first IMU sample)");
  cmd->add_option("--start", a->live.start, "Without --flight: initial position LAT,LON,H [deg, deg, m]")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--velocity", a->live.velocity, "Without --flight: initial velocity VN,VE,VD [m/s] (default 0)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--attitude", a->live.attitude,
                  "Without --flight: initial attitude ROLL,PITCH,YAW [deg] (default 0)")
      ->delimiter(',')
      ->expected(3);
  cmd->add_option("--imu-grade", a->live.imu_grade, std::string("Without --flight: IMU grade for the error model: ") +
                                                         ins::kGradeNames)
      ->capture_default_str();
  cmd->add_option("--imu-rate", a->live.imu_rate_Hz, "Without --flight: nominal IMU rate [Hz]")->capture_default_str();
  cmd->add_option("--mag-rate", a->live.mag_rate_Hz, "Without --flight: scalar magnetometer rate [Hz]")
      ->capture_default_str();
  cmd->add_option("--year", a->live.year, "Without --flight: decimal year for the main field")->capture_default_str();
  cmd->add_option("--max-alt", a->live.max_alt_m,
                  "Without --flight: highest height flown, for the map's continuation [m] (0: start + 3000)")
      ->capture_default_str();
  cmd->add_option("--model-dir", a->live.field.dir, "Without --flight: folder of the WMM files (GeographicLib format)");
  cmd->add_flag("--allow-dipole", a->live.field.allow_dipole,
                "Without --flight: the built-in dipole if the WMM files are absent (simulation only)");
  cmd->add_option("--map", a->map, "Anomaly map (.h5 or CSV folder); default: the one in the flight file");
  cmd->add_option("--tl", a->tl, "Tolles-Lawson coefficient file (from `magvis calibrate`)");
  cmd->add_option("--config", a->config, "Filter configuration (YAML, docs/file-formats.md)");
  cmd->add_option("-o,--output", a->output,
                  "Folder for the final solutions (solution.h5, solution.csv, innovations.csv), as `magvis run`");
  cmd->add_option("--stats", a->stats, "Statistics file (JSON) written when serve stops");
  cmd->add_option("--ready", a->ready, "File to write the bound input URL into once listening");
  cmd->add_option("--idle-exit", a->idle_exit_s, "Stop after this long without input [s] (0: never)")
      ->capture_default_str();
  cmd->add_option("--history", a->history_s, "Delayed-fusion horizon [s] (0: off)")->capture_default_str();
  cmd->add_option("--imu-timeout", a->imu_timeout_ms, "Count an IMU timeout after this long without IMU [ms]")
      ->capture_default_str();
  cmd->add_option("--source", a->source, "Source id of the published solutions")->capture_default_str();
  cmd->add_option("--receive-buffer", a->receive_buffer,
                  "udp://: kernel receive buffer to ask for [bytes] (datagrams dropped when it is full are counted)")
      ->capture_default_str();
  cmd->callback([a] { serve(*a); });
}

}  // namespace magvis::app
