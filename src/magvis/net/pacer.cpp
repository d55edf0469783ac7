#include "magvis/net/pacer.hpp"

#include <cmath>

namespace magvis::net {

Pacer::Pacer(double speed, Time max_step, Time tick) : speed_(speed), max_step_(max_step), tick_(tick) {}

Pacer::Clock::time_point Pacer::due(std::int64_t t, Clock::time_point now) {
  if (!started_) {
    started_ = true;
    last_ = t;
    due_ = now;
    return due_;
  }
  // |t − last| in ticks without signed overflow, then against max_step.
  const bool forward = t >= last_;
  const std::uint64_t ticks = forward ? static_cast<std::uint64_t>(t) - static_cast<std::uint64_t>(last_)
                                      : static_cast<std::uint64_t>(last_) - static_cast<std::uint64_t>(t);
  const auto tick_ns = static_cast<std::uint64_t>(tick_.nanoseconds());
  const auto max_ns = static_cast<std::uint64_t>(max_step_.nanoseconds());
  if (ticks > max_ns / tick_ns) {
    const double s = (forward ? 1.0 : -1.0) * static_cast<double>(ticks) * static_cast<double>(tick_ns) * 1e-9;
    ++jumps_;
    if (std::abs(s) > std::abs(jump_s_)) {
      jump_s_ = s;
      jump_from_ = last_;
      jump_to_ = t;
    }
    last_ = t;  // paced from it: a real gap is crossed once
    return due_;
  }
  if (!forward) return due_;  // a step back within the bound: at once, paced from the latest
  last_ = t;
  if (speed_ > 0.0) {
    const auto step_ns = static_cast<std::int64_t>(ticks * tick_ns);  // ≤ max_step
    due_ += std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(step_ns) / speed_));
  }
  return due_;
}

}  // namespace magvis::net
