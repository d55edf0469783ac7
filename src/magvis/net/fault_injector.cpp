#include "magvis/net/fault_injector.hpp"

#include <cmath>
#include <limits>
#include <type_traits>

#include "magvis/core/format.hpp"

namespace magvis::net {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
/// The largest stamp shift or delay of a plan [s] (a year and more).
constexpr double kMaxShiftS = 1e8;

// splitmix64: a well-mixed 64-bit hash of a counter.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

bool shifts(FaultKind k) { return k == FaultKind::future || k == FaultKind::clock_jump || k == FaultKind::delay; }

void setNan(WireSample& w) {
  std::visit(
      [](auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, ImuSample>) {
          x.dtheta_b.setConstant(kNan);
          x.dv_b.setConstant(kNan);
        } else if constexpr (std::is_same_v<T, ScalarMagSample>) {
          x.value_nT = kNan;
        } else if constexpr (std::is_same_v<T, VectorMagSample>) {
          x.B_b_nT.setConstant(kNan);
        } else if constexpr (std::is_same_v<T, BaroSample>) {
          x.alt_m = kNan;
        } else if constexpr (std::is_same_v<T, PositionFix>) {
          x.lat_rad = x.lon_rad = x.h_m = kNan;
        }
        // A camera frame's metadata and a solution carry no measured value.
      },
      w);
}

void shiftStamp(WireSample& w, Time by) {
  std::visit([by](auto& x) { x.t = x.t + by; }, w);
}

}  // namespace

const char* toString(FaultKind k) {
  switch (k) {
    case FaultKind::outage: return "outage";
    case FaultKind::drop: return "drop";
    case FaultKind::nan: return "nan";
    case FaultKind::future: return "future";
    case FaultKind::clock_jump: return "clock_jump";
    case FaultKind::delay: return "delay";
    case FaultKind::duplicate: return "duplicate";
  }
  return "?";
}

Result<void> checkFaultPlan(const FaultPlan& plan) {
  for (std::size_t i = 0; i < plan.faults.size(); ++i) {
    const Fault& f = plan.faults[i];
    const std::string at = format("faults[%zu] (%s): ", i, toString(f.kind));
    if (!(std::isfinite(f.from_s) && std::isfinite(f.to_s) && f.from_s >= 0.0 && f.from_s < f.to_s && f.to_s <= 1e9))
      return Error{at + format("window [%g, %g) s: expected 0 <= from_s < to_s <= 1e9", f.from_s, f.to_s)};
    if (!(f.fraction >= 0.0 && f.fraction <= 1.0))
      return Error{at + format("fraction %g: expected a value in [0, 1]", f.fraction)};
    if (shifts(f.kind) && !(f.shift_s > 0.0 && f.shift_s <= kMaxShiftS))
      return Error{at + format("shift_s %g: expected a value in (0, %g] s", f.shift_s, kMaxShiftS)};
    if (f.types == 0) return Error{at + "no message type to hit"};
  }
  return {};
}

FaultInjector::FaultInjector(FaultPlan plan, Time start)
    : plan_(std::move(plan)), start_(start), hits_(plan_.faults.size(), 0) {}

bool FaultInjector::hit(std::size_t fault, MessageType type, std::int64_t seq) const {
  const double fraction = plan_.faults[fault].fraction;
  if (fraction >= 1.0) return true;
  if (fraction <= 0.0) return false;
  const std::uint64_t h = mix(plan_.seed ^ mix(fault * 131u + static_cast<std::uint64_t>(type)) ^
                              mix(static_cast<std::uint64_t>(seq)));
  return static_cast<double>(h >> 11) * 0x1.0p-53 < fraction;
}

void FaultInjector::push(Time at, const WireSample& sample) {
  const MessageType type = messageTypeOf(sample);
  const auto k = static_cast<std::size_t>(type);
  const double t_s = (at - start_).seconds();
  Outgoing out{at, sample, 0};
  bool numbered = false, duplicate = false;
  for (std::size_t i = 0; i < plan_.faults.size(); ++i) {
    const Fault& f = plan_.faults[i];
    if (!((f.types >> k) & 1u) || t_s < f.from_s || !(t_s < f.to_s)) continue;
    // An outage comes before the numbering: the sensor made no sample.
    if (f.kind == FaultKind::outage && !numbered) {
      ++hits_[i];
      ++by_kind_[static_cast<std::size_t>(f.kind)][k];
      return;
    }
    if (!numbered) {
      out.seq = next_seq_[k]++;
      numbered = true;
    }
    if (f.kind == FaultKind::outage || !hit(i, type, out.seq)) continue;
    ++hits_[i];
    ++by_kind_[static_cast<std::size_t>(f.kind)][k];
    switch (f.kind) {
      case FaultKind::outage: break;
      case FaultKind::drop: return;
      case FaultKind::nan: setNan(out.sample); break;
      case FaultKind::future: shiftStamp(out.sample, Time::fromSeconds(f.shift_s)); break;
      case FaultKind::clock_jump: shiftStamp(out.sample, Time::fromSeconds(-f.shift_s)); break;
      case FaultKind::delay: out.send_at = out.send_at + Time::fromSeconds(f.shift_s); break;
      case FaultKind::duplicate: duplicate = true; break;
    }
  }
  if (!numbered) out.seq = next_seq_[k]++;
  if (duplicate) queue_.emplace(std::make_pair(out.send_at, order_++), out);
  queue_.emplace(std::make_pair(out.send_at, order_++), std::move(out));
}

std::optional<Outgoing> FaultInjector::pop(Time upto) {
  if (queue_.empty() || upto < queue_.begin()->first.first) return std::nullopt;
  Outgoing o = std::move(queue_.begin()->second);
  queue_.erase(queue_.begin());
  return o;
}

}  // namespace magvis::net
