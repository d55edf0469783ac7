#include "magvis/session/serve.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "magvis/net/latency.hpp"
#include "magvis/net/transport.hpp"
#include "magvis/session/run_output.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::ordered_json;

}  // namespace

Result<ServeResult> serve(FlightSetup setup_value, const ServeOptions& a) {
  FlightSetup* setup = &setup_value;
  const bool live_setup = a.start_at_first_imu;
  ServeResult res;
  std::string& text = res.text;
  const int receive_buffer = a.receive_buffer > 0 ? a.receive_buffer : net::UdpReceiver::kReceiveBufferBytes;
  if (receive_buffer < 4096)
    return Error{"--receive-buffer " + std::to_string(receive_buffer) + ": expected ≥ 4096 bytes"};
  Result<std::unique_ptr<net::Receiver>> receiver = Error{""};
  net::UdpReceiver* udp = nullptr;
  if (a.in.compare(0, 6, "udp://") == 0) {
    auto u = net::UdpReceiver::open(a.in, receive_buffer);
    if (!u) return Error{u.error().message};
    udp = u->get();
    receiver = std::unique_ptr<net::Receiver>(std::move(*u));
  } else {
    receiver = net::openReceiver(a.in);
  }
  if (!receiver) return Error{receiver.error().message};
  // An LCM log: read by magvis, paced with a bounded wait (net/pacer.hpp).
  const auto* log = dynamic_cast<const net::LogReceiver*>(receiver->get());
  const std::string in_url = udp ? udp->url() : a.in;
  std::unique_ptr<net::Sender> sender;
  if (!a.out.empty()) {
    auto s = net::openSender(a.out, a.source);
    if (!s) return Error{s.error().message};
    sender = std::move(*s);
  }
  std::unique_ptr<RunOutput> output;
  if (!a.output.empty()) {
    ::mkdir(a.output.c_str(), 0755);
    if (auto r = clearRunOutputs(a.output); !r) return r.error();
    const auto every = static_cast<std::size_t>(std::max(1.0, std::round(0.1 / setup->options.imu_period_s)));
    auto o = RunOutput::create(a.output, 1, every);
    if (!o) return Error{o.error().message};
    output = std::move(*o);
  }

  // Counts of what came in and went out.
  std::array<std::uint64_t, net::kMessageTypeCount> in{};
  std::uint64_t sent = 0, send_errors = 0, imu_timeouts = 0, mag_timeout_solutions = 0;
  std::string last_send_error;
  net::LatencyHistogram latency;
  // Per window of flight time: the window's own histogram, summarised into
  // `windows` when the solutions pass into the next one (a step back in time
  // stays in the current window).
  struct LatencyWindow {
    std::int64_t index = 0;
    std::uint64_t count = 0;
    double p50_us = 0.0, p99_us = 0.0, max_us = 0.0;
  };
  std::vector<LatencyWindow> windows;
  net::LatencyHistogram window_latency;
  std::int64_t window_index = 0;
  const auto closeWindow = [&] {
    if (!window_latency.count()) return;
    windows.push_back({window_index, window_latency.count(), window_latency.quantileUs(0.5),
                       window_latency.quantileUs(0.99), window_latency.maxUs()});
    window_latency.clear();
  };
  // The output's continuity: the longest pause between two solutions sent,
  // in wall time and in the solutions' flight time.
  std::optional<Time> first_solution_t, last_solution_t;
  Clock::time_point last_solution_wall{};
  double largest_gap_wall_s = 0.0, largest_gap_flight_s = 0.0;
  net::DecodeCounter decoder;
  Clock::time_point receipt{};  // of the message being processed
  // The engine: built now from a flight file, or (without one) at the first
  // IMU sample, whose start is the initial state's time; aids before it are
  // counted and not used.
  std::unique_ptr<engine::Engine> engine;
  std::array<std::uint64_t, net::kMessageTypeCount> before_start{};
  // Live start: the messages since the first IMU sample of a run not yet confirmed.
  std::vector<std::pair<net::MessageType, net::WireSample>> pending;
  std::size_t pending_imus = 0;
  Time first_pending_imu, first_pending_start, last_pending_imu;
  std::uint64_t unconfirmed = 0;  // IMU samples dropped before the start: not confirmed by the next ones
  std::string unconfirmed_first;  // the first such sample's time
  const Time confirm_step = Time::fromSeconds(setup->options.max_lead_s > 0.0 ? setup->options.max_lead_s : 10.0);
  const auto onLive = [&](const engine::Solution& s) {
    if (s.health & engine::HealthFlag::kMagTimeout) ++mag_timeout_solutions;
    if (sender) {
      if (auto r = sender->send(s); !r) {
        ++send_errors;
        last_send_error = r.error().message;
      } else {
        ++sent;
      }
    }
    const Clock::time_point now = Clock::now();
    const std::int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now - receipt).count();
    latency.add(ns);
    if (last_solution_t) {
      largest_gap_wall_s = std::max(largest_gap_wall_s,
                                    std::chrono::duration<double>(now - last_solution_wall).count());
      largest_gap_flight_s = std::max(largest_gap_flight_s, (s.t - *last_solution_t).seconds());
    } else {
      first_solution_t = s.t;
    }
    last_solution_t = s.t;
    last_solution_wall = now;
    if (a.latency_window_s > 0.0) {
      const double w = std::floor((s.t - *first_solution_t).seconds() / a.latency_window_s);
      const auto index = static_cast<std::int64_t>(std::clamp(w, -1e15, 1e15));
      if (index > window_index) {
        closeWindow();
        window_index = index;
      }
      window_latency.add(ns);
    }
  };
  std::string build_error;
  const auto build = [&](Time t0) {
    if (live_setup) setup->start.t = t0;
    if (a.building_engine) a.building_engine(false);
    auto made = setup->makeEngine();
    if (a.building_engine) a.building_engine(true);
    if (!made) {
      build_error = made.error().message;
      return;
    }
    engine = std::move(*made);
    engine->onSolution(onLive);
    if (output) {
      // The final solutions: in time order and as if every sample had come in order.
      engine->onFinal([&output](const engine::Solution& s) { output->solution(s); });
      engine->onFinalUpdate([&output](const engine::AidReport& r) { output->update(r); });
    }
  };
  if (!live_setup) build(setup->start.t);

  if (!build_error.empty()) return Error{build_error};
  if (a.listening) a.listening(in_url);
  if (log && log->ended() && !log->tailError().empty()) return Error{log->tailError()};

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
    const auto deliver = [&](const net::WireSample& sample) {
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
          sample);
    };
    if (!engine) {
      const bool counted = d.value().type != net::MessageType::camera_frame &&
                           d.value().type != net::MessageType::solution;
      if (const auto* imu = std::get_if<ImuSample>(&d.value().sample); imu && imu->dt.nanoseconds() > 0) {
        // The start is the first IMU sample that the next start_confirmations
        // confirm, each later than the one before by at most max_lead_s; a
        // run broken off (a sample a year ahead, one going back) is dropped
        // and counted, and the next sample begins a new one. The aids that
        // came in meanwhile wait with them, in their order of arrival.
        if (pending_imus > 0) {
          const Time step = imu->t - last_pending_imu;
          if (!(step > Time{} && step <= confirm_step)) {
            unconfirmed += pending_imus;
            if (unconfirmed_first.empty())
              unconfirmed_first = format("%.9g s", first_pending_imu.seconds()) +
                                  (pending_imus > 1 ? format(" (and %zu after it)", pending_imus - 1) : "");
            for (const auto& [type, x] : pending)
              if (!std::holds_alternative<ImuSample>(x)) ++before_start[static_cast<std::size_t>(type)];
            pending.clear();
            pending_imus = 0;
          }
        }
        if (pending_imus == 0) first_pending_imu = imu->t, first_pending_start = imu->t - imu->dt;
        pending.emplace_back(d.value().type, d.value().sample);
        last_pending_imu = imu->t;
        if (++pending_imus <= a.start_confirmations) return;
        build(first_pending_start);
        if (!engine) return;
        for (const auto& p : pending) deliver(p.second);
        pending.clear();
        return;
      }
      if (pending_imus > 0 && counted) {
        pending.emplace_back(d.value().type, d.value().sample);
        return;
      }
      if (counted) ++before_start[static_cast<std::size_t>(d.value().type)];
      return;
    }
    deliver(d.value().sample);
  };
  while (!(a.stop && a.stop())) {
    if (!build_error.empty()) return Error{build_error};
    auto n = (*receiver)->receive(Time::fromSeconds(0.01), handler);
    if (!n) {
      receive_error = n.error().message;
      stop_reason = "receive error";
      break;
    }
    if ((*receiver)->ended()) {
      stop_reason = "end of log";
      break;
    }
    const Clock::time_point now = Clock::now();
    if (imu_seen && !in_imu_timeout &&
        std::chrono::duration<double>(now - last_imu).count() > setup->options.imu_timeout_s) {
      in_imu_timeout = true;
      ++imu_timeouts;
    }
    if (a.idle_exit_s > 0.0 && std::chrono::duration<double>(now - last_message).count() > a.idle_exit_s) {
      stop_reason = "idle for " + csvNumber(a.idle_exit_s) + " s";
      break;
    }
  }
  // A log not served to its end (a signal, --idle-exit shorter than a wait
  // of the log's pacing, a receive error): the run is incomplete.
  if (log && !log->ended()) {
    res.complete = false;
    res.warnings.push_back(format("stopped (%s) before the end of the log: %lld events served, the rest not read",
                                  stop_reason.c_str(), static_cast<long long>(log->eventsServed())));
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
    if (auto r = output->finish(); !r) return Error{r.error().message};
  std::uint64_t early = 0;
  for (std::uint64_t n : before_start) early += n;
  std::uint64_t future = 0;
  for (int k = 0; k < static_cast<int>(engine::Sensor::kCount); ++k)
    future += acc.count(static_cast<engine::Sensor>(k), engine::Outcome::kFuture);
  if (unconfirmed)
    res.warnings.push_back(format("%llu IMU sample%s before the start not confirmed by the next %zu (each later "
                                  "than the one before by at most %s s) and not used, the first at %s",
                                  static_cast<unsigned long long>(unconfirmed), unconfirmed == 1 ? "" : "s",
                                  a.start_confirmations, csvNumber(confirm_step.seconds()).c_str(),
                                  unconfirmed_first.c_str()));
  if (future)
    res.warnings.push_back(format("%llu sample%s stamped more than %s s ahead of the IMU clock rejected (future)",
                                  static_cast<unsigned long long>(future), future == 1 ? "" : "s",
                                  csvNumber(setup->options.max_lead_s).c_str()));
  const net::SequenceCounts seq_total = seq.total();
  if (seq_total.strays || seq_total.restarts)
    res.warnings.push_back(format("sequence numbers: %llu stray (not continued), %llu restarts (new runs); "
                                  "neither is counted as lost messages",
                                  static_cast<unsigned long long>(seq_total.strays),
                                  static_cast<unsigned long long>(seq_total.restarts)));
  if (log && log->pacer().jumps())
    res.warnings.push_back(format("the log's timestamps jumped %llu times by more than %s s between events, "
                                  "served without waiting; the largest %+.6g s (from %lld to %lld us)",
                                  static_cast<unsigned long long>(log->pacer().jumps()),
                                  csvNumber(log->pacer().maxStep().seconds()).c_str(), log->pacer().largestJumpS(),
                                  static_cast<long long>(log->pacer().largestJumpFrom()),
                                  static_cast<long long>(log->pacer().largestJumpTo())));
  if (log && log->bytesSkipped())
    res.warnings.push_back(format("%llu bytes of the log between events were skipped (corrupt)",
                                  static_cast<unsigned long long>(log->bytesSkipped())));
  if (log && !log->tailError().empty()) res.warnings.push_back(log->tailError());

  // Report.
  std::uint64_t lost = 0;
  for (std::size_t k = 0; k < net::kMessageTypeCount; ++k) lost += seq.summary(static_cast<net::MessageType>(k)).lost;
  text += format("serve         %s: stopped (%s) after %.1f s\n", in_url.c_str(), stop_reason.c_str(), wall);
  if (!receive_error.empty() && stop_reason != "end of log")
    text += format("              %s\n", receive_error.c_str());
  text += format("messages in  ");
  for (std::size_t k = 0; k < net::kMessageTypeCount; ++k)
    if (in[k])
      text += format(" %s %llu", net::toString(static_cast<net::MessageType>(k)),
                     static_cast<unsigned long long>(in[k]));
  text += format("; lost %llu, malformed %llu", static_cast<unsigned long long>(lost),
                 static_cast<unsigned long long>(decoder.refusedTotal()));
  if (udp) text += format("; dropped by the full receive buffer %llu", static_cast<unsigned long long>(buffer_drops));
  text += format("\n");
  if (decoder.refusedTotal()) text += format("              last malformed: %s\n", decoder.lastError().c_str());
  text += format("solutions out %llu%s; latency p50 %.0f us, p99 %.0f us, max %.0f us (arrival to solution sent)\n",
                 static_cast<unsigned long long>(sent), sender ? "" : " (no --out)", latency.quantileUs(0.5),
                 latency.quantileUs(0.99), latency.maxUs());
  if (send_errors)
    text += format("              %llu sends failed, last: %s\n", static_cast<unsigned long long>(send_errors),
                   last_send_error.c_str());
  if (early)
    text += format("              %llu aiding samples before the first IMU sample not used\n",
                   static_cast<unsigned long long>(early));
  if (!engine) text += format("              no IMU sample came in: the engine never started\n");
  text += accountingText(acc);
  for (const std::string& w : res.warnings) text += format("warning       %s\n", w.c_str());

  const auto perType = [&](auto get) {
    json o = json::object();
    for (std::size_t k = 0; k < net::kMessageTypeCount; ++k)
      o[net::toString(static_cast<net::MessageType>(k))] = get(k);
    return o;
  };
  const auto counts = [&](std::size_t k) { return seq.summary(static_cast<net::MessageType>(k)); };
  json malformed = {{"total", decoder.refusedTotal()}};
  for (std::size_t k = 0; k < net::kDecodeErrorKindCount; ++k)
    malformed[net::toString(static_cast<net::DecodeErrorKind>(k))] = decoder.refused(
        static_cast<net::DecodeErrorKind>(k));
  json j;
  j["in_url"] = in_url;
  j["out_url"] = a.out;
  j["stop"] = stop_reason;
  j["wall_s"] = jsonNumber(wall);
  j["in"] = perType([&](std::size_t k) { return in[k]; });
  j["out"] = {{"solution", sent},
              {"send_errors", send_errors},
              {"first_t_s", first_solution_t ? jsonNumber(first_solution_t->seconds()) : json(nullptr)},
              {"last_t_s", last_solution_t ? jsonNumber(last_solution_t->seconds()) : json(nullptr)},
              {"largest_gap_wall_s", jsonNumber(largest_gap_wall_s)},
              {"largest_gap_flight_s", jsonNumber(largest_gap_flight_s)}};
  j["lost"] = perType([&](std::size_t k) { return counts(k).lost; });
  j["duplicates"] = perType([&](std::size_t k) { return counts(k).duplicates; });
  j["out_of_order"] = perType([&](std::size_t k) { return counts(k).out_of_order; });
  j["restarts"] = perType([&](std::size_t k) { return counts(k).restarts; });
  j["strays"] = perType([&](std::size_t k) { return counts(k).strays; });
  j["receive_buffer_drops"] = buffer_drops;
  if (log)
    j["log"] = {{"events", log->eventsServed()},
                {"ended", log->ended()},
                {"speed", jsonNumber(log->pacer().speed())},
                {"max_step_s", jsonNumber(log->pacer().maxStep().seconds())},
                {"jumps", log->pacer().jumps()},
                {"largest_jump_s", jsonNumber(log->pacer().largestJumpS())},
                {"bytes_skipped", log->bytesSkipped()},
                {"error", log->tailError()}};
  j["before_start"] = perType([&](std::size_t k) { return before_start[k]; });
  j["imu_unconfirmed_before_start"] = unconfirmed;
  j["malformed"] = malformed;
  j["accounting"] = accountingJson(acc);
  j["health"] = {{"imu_timeouts", imu_timeouts}, {"mag_timeout_solutions", mag_timeout_solutions}};
  j["latency_us"] = {{"count", latency.count()},
                     {"p50", jsonNumber(latency.quantileUs(0.5))},
                     {"p99", jsonNumber(latency.quantileUs(0.99))},
                     {"max", jsonNumber(latency.maxUs())},
                     {"mean", jsonNumber(latency.meanUs())}};
  if (a.latency_window_s > 0.0) {
    closeWindow();
    json wj = json::array();
    for (const LatencyWindow& w : windows)
      wj.push_back({{"from_s", jsonNumber(static_cast<double>(w.index) * a.latency_window_s)},
                    {"to_s", jsonNumber(static_cast<double>(w.index + 1) * a.latency_window_s)},
                    {"count", w.count},
                    {"p50", jsonNumber(w.p50_us)},
                    {"p99", jsonNumber(w.p99_us)},
                    {"max", jsonNumber(w.max_us)}});
    j["latency_windows_us"] = wj;
  }
  j["complete"] = res.complete;
  j["warnings"] = res.warnings;
  res.stats_json = j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
  return res;
}

}  // namespace magvis::session
