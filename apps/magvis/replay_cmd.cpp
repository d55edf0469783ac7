// `magvis replay FLIGHT.h5 --to URL`: streams a recorded or simulated flight
// as LCM-encoded messages, paced by the wall clock (--speed 1: real time;
// 0: as fast as it can send). Each sample is sent when it became available:
// the IMU, magnetometer and barometer samples at their time, a position fix
// at its `available` time (exposure plus processing), so a receiver sees
// the fixes late, as it would live. --record writes what is sent to an LCM
// log (lcm-logger's format).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cli_util.hpp"
#include "magvis/io/flight_reader.hpp"
#include "magvis/net/log.hpp"
#include "magvis/net/transport.hpp"
#include "subcommands.hpp"

namespace magvis::app {

namespace {

[[noreturn]] void fail(const std::string& msg) { app::fail("replay", msg); }

struct ReplayArgs {
  std::string flight, to, record;
  double speed = 1.0;
  double duration_s = 0.0;  // 0: all
  int source = 1;
};

using Clock = std::chrono::steady_clock;

struct Outgoing {
  Time at;  ///< when it is sent (flight time)
  net::WireSample sample;
};

void replay(const ReplayArgs& a) {
  if (a.to.empty() && a.record.empty()) fail("nothing to do: give --to URL and/or --record LOG");
  if (!(a.speed >= 0.0)) fail("--speed " + std::to_string(a.speed) + ": expected ≥ 0 (0: as fast as possible)");
  if (!(a.duration_s >= 0.0)) fail("--duration " + std::to_string(a.duration_s) + ": expected ≥ 0 s");
  auto fl = io::readFlight(a.flight);
  if (!fl) fail(fl.error().message + "\n(`magvis replay` streams magvis-flight files, e.g. from `magvis simulate`)");
  const io::RecordedFlight& f = *fl;
  if (f.imu.empty()) fail(a.flight + ": no IMU samples");

  // Every sample with the time it is sent, in the recorded order for ties.
  std::vector<Outgoing> out;
  const Time t0 = f.imu.front().t - f.imu.front().dt;
  const Time end = a.duration_s > 0.0 ? t0 + Time::fromSeconds(a.duration_s) : Time::fromNanoseconds(INT64_MAX);
  for (const io::RecordedSample& r : io::mergeInTimeOrder(f)) {
    if (r.t > end) continue;
    using K = io::RecordedSample::Kind;
    switch (r.kind) {
      case K::kImu: out.push_back({r.t, f.imu[r.index]}); break;
      case K::kBaro: out.push_back({r.t, f.baro[r.index]}); break;
      case K::kScalarMag: out.push_back({r.t, f.scalar_mag[r.index]}); break;
      case K::kVectorMag: out.push_back({r.t, f.vector_mag[r.index]}); break;
      case K::kFix: {
        const PositionFix& x = f.fixes[r.index];
        out.push_back({std::max(x.t, x.available), x});
        break;
      }
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const Outgoing& x, const Outgoing& y) { return x.at < y.at; });

  std::unique_ptr<net::Sender> sender;
  if (!a.to.empty()) {
    auto s = net::openSender(a.to, a.source);
    if (!s) fail(s.error().message);
    sender = std::move(*s);
  }
  std::optional<net::LogWriter> log;
  std::array<std::int64_t, net::kMessageTypeCount> log_seq{};
  if (!a.record.empty()) {
    auto w = net::LogWriter::create(a.record);
    if (!w) fail(w.error().message);
    log.emplace(std::move(*w));
  }

  std::array<std::uint64_t, net::kMessageTypeCount> count{};
  std::uint64_t behind = 0;  // sent more than 1 ms after its time
  double worst_behind_ms = 0.0;
  const Clock::time_point start = Clock::now();
  const Time first = out.empty() ? t0 : out.front().at;
  for (const Outgoing& m : out) {
    if (a.speed > 0.0) {
      const auto due = start + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                   static_cast<double>((m.at - first).nanoseconds()) / a.speed));
      std::this_thread::sleep_until(due);
      const double late_ms = std::chrono::duration<double, std::milli>(Clock::now() - due).count();
      if (late_ms > 1.0) ++behind;
      worst_behind_ms = std::max(worst_behind_ms, late_ms);
    }
    const auto type = net::messageTypeOf(m.sample);
    if (sender)
      if (auto r = sender->send(m.sample); !r) fail(r.error().message);
    if (log) {
      const std::int64_t wall_us =
          std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
              .count();
      if (auto r = log->write(m.sample, log_seq[static_cast<std::size_t>(type)]++, a.source, wall_us); !r)
        fail(r.error().message);
    }
    ++count[static_cast<std::size_t>(type)];
  }
  if (log)
    if (auto r = log->close(); !r) fail(r.error().message);
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const double span = out.empty() ? 0.0 : (out.back().at - first).seconds();
  std::printf("replay        %s: %.1f s of flight in %.1f s (speed %s)\n", a.flight.c_str(), span, wall,
              a.speed > 0.0 ? std::to_string(a.speed).c_str() : "as fast as possible");
  std::printf("sent         ");
  for (std::size_t k = 0; k < count.size(); ++k)
    if (count[k]) std::printf(" %s %llu", net::toString(static_cast<net::MessageType>(k)), static_cast<unsigned long long>(count[k]));
  std::printf("%s%s%s\n", a.to.empty() ? "" : " to ", a.to.c_str(), a.record.empty() ? "" : (", recorded in " + a.record).c_str());
  if (a.speed > 0.0)
    std::printf("pacing        %llu messages sent more than 1 ms late, worst %.2f ms\n",
                static_cast<unsigned long long>(behind), worst_behind_ms);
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
  cmd->add_option("--speed", a->speed, "Pace: 1 real time, 2 twice as fast, 0 as fast as possible")->capture_default_str();
  cmd->add_option("--duration", a->duration_s, "Stream only the first S seconds (0: all)")->capture_default_str();
  cmd->add_option("--source", a->source, "Source id in the message headers")->capture_default_str();
  cmd->callback([a] { replay(*a); });
}

}  // namespace magvis::app
