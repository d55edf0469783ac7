#include "magvis/session/replay.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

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
  std::array<std::int64_t, net::kMessageTypeCount> log_seq{};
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
  // Sends one sample at flight time `at`.
  const auto send = [&](Time at, const net::WireSample& sample) -> Result<void> {
    if (!first) first = at;
    last = at;
    const Clock::time_point due = pacer.due(at.nanoseconds(), start);
    if (o.speed > 0.0) {
      std::this_thread::sleep_until(due);
      const double late_ms = std::chrono::duration<double, std::milli>(Clock::now() - due).count();
      if (late_ms > 1.0) ++r.late;
      r.worst_late_ms = std::max(r.worst_late_ms, late_ms);
    }
    const auto type = static_cast<std::size_t>(net::messageTypeOf(sample));
    if (sender)
      if (auto s = sender->send(sample); !s) return s.error();
    if (log) {
      const std::int64_t wall_us = std::chrono::duration_cast<std::chrono::microseconds>(
                                       std::chrono::system_clock::now().time_since_epoch())
                                       .count();
      if (auto w = log->write(sample, log_seq[type]++, o.source, wall_us); !w) return w.error();
    }
    ++r.sent[type];
    return {};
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
  if (log)
    if (auto w = log->close(); !w) return w.error();
  r.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  r.span_s = first ? (*last - *first).seconds() : 0.0;
  r.jumps = pacer.jumps();
  r.largest_jump_s = pacer.largestJumpS();
  r.largest_jump_from = Time::fromNanoseconds(pacer.largestJumpFrom());
  r.largest_jump_to = Time::fromNanoseconds(pacer.largestJumpTo());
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
  return t;
}

}  // namespace magvis::session
