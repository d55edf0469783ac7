#include "magvis/session/replay.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "magvis/net/log.hpp"
#include "magvis/net/pacer.hpp"
#include "magvis/net/transport.hpp"
#include "magvis/session/summary.hpp"

namespace magvis::session {

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

Result<ReplayResult> replay(io::FlightReader& f, const ReplayOptions& o) {
  const io::FlightHeader& h = f.header();
  if (!h.first_imu) return Error{o.flight + ": no IMU samples"};
  if (!(o.duration_s <= 1e9)) return Error{"--duration " + std::to_string(o.duration_s) + ": expected at most 1e9 s"};
  const Time t0 = h.first_imu->t - h.first_imu->dt;
  const Time end = o.duration_s > 0.0 ? t0 + Time::fromSeconds(o.duration_s) : Time::fromNanoseconds(INT64_MAX);

  std::unique_ptr<net::Sender> sender;
  if (!o.to.empty()) {
    auto s = net::openSender(o.to, o.source);
    if (!s) return s.error();
    sender = std::move(*s);
  }
  std::optional<net::LogWriter> log;
  if (!o.record.empty()) {
    auto w = net::LogWriter::create(o.record);
    if (!w) return w.error();
    log.emplace(std::move(*w));
  }

  ReplayResult r;
  const Clock::time_point start = Clock::now();
  std::optional<Time> first, last;
  // Paced by the steps between the samples' times, a step longer than
  // max_step not waited for (net/pacer.hpp).
  net::Pacer pacer(o.speed, Time::fromSeconds(o.max_step_s));
  // Every sample goes through the fault injector (no faults: each type
  // numbered 0, 1, 2, ... and sent at its time, in order).
  net::FaultInjector injector(o.faults, t0);
  // Sends one message at flight time `at` with its sequence number.
  const auto transmit = [&](const net::Outgoing& m) -> Result<void> {
    const Time at = m.send_at;
    if (!first) first = at;
    last = at;
    const Clock::time_point due = pacer.due(at.nanoseconds(), start);
    if (o.speed > 0.0) {
      std::this_thread::sleep_until(due);
      const double late_ms = std::chrono::duration<double, std::milli>(Clock::now() - due).count();
      if (late_ms > 1.0) ++r.late;
      r.worst_late_ms = std::max(r.worst_late_ms, late_ms);
    }
    const auto type = static_cast<std::size_t>(net::messageTypeOf(m.sample));
    if (sender)
      if (auto s = sender->send(m.sample, m.seq); !s) return s.error();
    if (log) {
      const std::int64_t wall_us = std::chrono::duration_cast<std::chrono::microseconds>(
                                       std::chrono::system_clock::now().time_since_epoch())
                                       .count();
      if (auto w = log->write(m.sample, m.seq, o.source, wall_us); !w) return w.error();
    }
    ++r.sent[type];
    return {};
  };
  // Sends what is due up to `upto`.
  const auto drain = [&](Time upto) -> Result<void> {
    while (auto m = injector.pop(upto))
      if (auto s = transmit(*m); !s) return s;
    return {};
  };
  const auto send = [&](Time at, const net::WireSample& sample) -> Result<void> {
    injector.push(at, sample);
    return drain(at);
  };
  // Fixes wait for their available time; at one time they go before the
  // samples that follow them in the flight's order (a stable order by the
  // time each is sent).
  std::multimap<std::pair<Time, std::uint64_t>, PositionFix> pending;
  std::uint64_t seq = 0;
  const auto release = [&](Time upto) -> Result<void> {
    while (!pending.empty() && !(upto < pending.begin()->first.first)) {
      const auto it = pending.begin();
      if (auto s = send(it->first.first, it->second); !s) return s;
      pending.erase(it);
    }
    return {};
  };
  for (;;) {
    auto item = f.next();
    if (!item) return item.error();
    if (!*item) break;
    const auto* sample = std::get_if<Sample>(&**item);
    if (!sample) continue;  // the truth is not streamed
    const Time t = keyOf(*sample).t;
    if (t > end) continue;
    if (auto s = release(t); !s) return s.error();
    if (const auto* fix = std::get_if<PositionFix>(sample); fix && fix->available > t) {
      pending.emplace(std::make_pair(fix->available, seq++), *fix);
      continue;
    }
    ++seq;
    const std::optional<net::WireSample> w = std::visit(
        [](const auto& x) -> std::optional<net::WireSample> {
          if constexpr (std::is_same_v<std::decay_t<decltype(x)>, InsSolutionSample>)
            return std::nullopt;  // no message type carries an external INS solution
          else
            return net::WireSample(x);
        },
        *sample);
    if (!w) return Error{o.flight + ": an external INS solution at t = " + t.toString() + " has no message type"};
    if (auto s = send(t, *w); !s) return s.error();
  }
  if (auto s = release(Time::fromNanoseconds(INT64_MAX)); !s) return s.error();
  if (auto s = drain(Time::fromNanoseconds(INT64_MAX)); !s) return s.error();
  if (log)
    if (auto w = log->close(); !w) return w.error();
  r.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  r.span_s = first ? (*last - *first).seconds() : 0.0;
  r.jumps = pacer.jumps();
  r.largest_jump_s = pacer.largestJumpS();
  r.largest_jump_from = Time::fromNanoseconds(pacer.largestJumpFrom());
  r.largest_jump_to = Time::fromNanoseconds(pacer.largestJumpTo());
  for (std::size_t k = 0; k < net::kFaultKindCount; ++k)
    for (std::size_t t = 0; t < net::kMessageTypeCount; ++t)
      r.fault_hits[k][t] = injector.hits(static_cast<net::FaultKind>(k), static_cast<net::MessageType>(t));
  r.hits_per_fault = injector.hits();
  return r;
}

std::string text(const ReplayOptions& o, const ReplayResult& r) {
  std::string t = format("replay        %s: %.1f s of flight in %.1f s (speed %s)\n", o.flight.c_str(), r.span_s,
                         r.wall_s, o.speed > 0.0 ? std::to_string(o.speed).c_str() : "as fast as possible");
  t += "sent         ";
  for (std::size_t k = 0; k < r.sent.size(); ++k)
    if (r.sent[k])
      t += format(" %s %llu", net::toString(static_cast<net::MessageType>(k)),
                  static_cast<unsigned long long>(r.sent[k]));
  t += (o.to.empty() ? "" : " to " + o.to) + (o.record.empty() ? "" : ", recorded in " + o.record) + "\n";
  if (o.speed > 0.0)
    t += format("pacing        %llu messages sent more than 1 ms late, worst %.2f ms\n",
                static_cast<unsigned long long>(r.late), r.worst_late_ms);
  if (r.jumps)
    t += format("time jumps    %llu steps of more than %s s between samples%s; the largest %+.6g s, "
                "from t = %s to t = %s\n",
                static_cast<unsigned long long>(r.jumps), csvNumber(o.max_step_s).c_str(),
                o.speed > 0.0 ? ", sent without waiting" : "", r.largest_jump_s, r.largest_jump_from.toString().c_str(),
                r.largest_jump_to.toString().c_str());
  for (std::size_t k = 0; k < net::kFaultKindCount; ++k) {
    std::string line;
    for (std::size_t m = 0; m < net::kMessageTypeCount; ++m)
      if (r.fault_hits[k][m])
        line += format(" %s %llu", net::toString(static_cast<net::MessageType>(m)),
                       static_cast<unsigned long long>(r.fault_hits[k][m]));
    if (!line.empty()) t += format("fault %-10s", net::toString(static_cast<net::FaultKind>(k))) + line + "\n";
  }
  return t;
}

std::string statsJson(const ReplayOptions& o, const ReplayResult& r) {
  using json = nlohmann::ordered_json;
  const auto perType = [](const std::array<std::uint64_t, net::kMessageTypeCount>& v) {
    json j;
    for (std::size_t k = 0; k < v.size(); ++k) j[net::toString(static_cast<net::MessageType>(k))] = v[k];
    return j;
  };
  json j;
  j["flight"] = o.flight;
  j["to"] = o.to;
  j["span_s"] = jsonNumber(r.span_s);
  j["wall_s"] = jsonNumber(r.wall_s);
  j["speed"] = jsonNumber(o.speed);
  j["sent"] = perType(r.sent);
  j["late"] = r.late;
  j["worst_late_ms"] = jsonNumber(r.worst_late_ms);
  j["jumps"] = r.jumps;
  json kinds;
  for (std::size_t k = 0; k < net::kFaultKindCount; ++k)
    kinds[net::toString(static_cast<net::FaultKind>(k))] = perType(r.fault_hits[k]);
  j["faults"] = kinds;
  json plan = json::array();
  for (std::size_t i = 0; i < o.faults.faults.size(); ++i) {
    const net::Fault& f = o.faults.faults[i];
    json types = json::array();
    for (std::size_t k = 0; k < net::kMessageTypeCount; ++k)
      if ((f.types >> k) & 1u) types.push_back(net::toString(static_cast<net::MessageType>(k)));
    plan.push_back({{"kind", net::toString(f.kind)},
                    {"from_s", jsonNumber(f.from_s)},
                    {"to_s", jsonNumber(f.to_s)},
                    {"sensors", types},
                    {"fraction", jsonNumber(f.fraction)},
                    {"shift_s", jsonNumber(f.shift_s)},
                    {"hits", i < r.hits_per_fault.size() ? r.hits_per_fault[i] : 0}});
  }
  j["plan"] = plan;
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

}  // namespace magvis::session
