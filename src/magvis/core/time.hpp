#pragma once
// magvis::Time — a point or span of time as int64 nanoseconds.
// Time is never a floating-point key; double seconds appear only as a local dt
// inside math (ARCHITECTURE.md §3).
#include <cstdint>
#include <optional>
#include <string>

namespace magvis {

class Time {
 public:
  constexpr Time() = default;
  static constexpr Time fromNanoseconds(std::int64_t ns) { return Time(ns); }
  /// The largest |s| [s] that is a Time (int64 nanoseconds reach ±9.22e9 s).
  static constexpr double kMaxSeconds = 9.2e9;
  /// Nearest nanosecond to `s` seconds (round half away from zero). `s` must
  /// be finite and within ±kMaxSeconds (check data with tryFromSeconds
  /// first): anything else throws AssertionError, never rounds to INT64_MIN.
  static Time fromSeconds(double s);
  /// As fromSeconds; none when `s` is not finite or beyond ±kMaxSeconds.
  static std::optional<Time> tryFromSeconds(double s);
  static constexpr Time zero() { return Time(0); }

  constexpr std::int64_t nanoseconds() const { return ns_; }
  /// Seconds as double; exact for |t| < 2^53 ns (~104 days).
  constexpr double seconds() const { return static_cast<double>(ns_) * 1e-9; }

  constexpr Time operator+(Time o) const { return Time(ns_ + o.ns_); }
  constexpr Time operator-(Time o) const { return Time(ns_ - o.ns_); }
  constexpr Time operator-() const { return Time(-ns_); }
  constexpr Time& operator+=(Time o) {
    ns_ += o.ns_;
    return *this;
  }
  constexpr Time& operator-=(Time o) {
    ns_ -= o.ns_;
    return *this;
  }
  constexpr Time operator*(std::int64_t k) const { return Time(ns_ * k); }
  constexpr std::int64_t operator/(Time o) const { return ns_ / o.ns_; }

  constexpr bool operator==(Time o) const { return ns_ == o.ns_; }
  constexpr bool operator!=(Time o) const { return ns_ != o.ns_; }
  constexpr bool operator<(Time o) const { return ns_ < o.ns_; }
  constexpr bool operator<=(Time o) const { return ns_ <= o.ns_; }
  constexpr bool operator>(Time o) const { return ns_ > o.ns_; }
  constexpr bool operator>=(Time o) const { return ns_ >= o.ns_; }

  /// "12.345678901 s" — for messages, not for parsing.
  std::string toString() const;

 private:
  constexpr explicit Time(std::int64_t ns) : ns_(ns) {}
  std::int64_t ns_ = 0;
};

constexpr Time nanoseconds(std::int64_t ns) { return Time::fromNanoseconds(ns); }
constexpr Time milliseconds(std::int64_t ms) { return Time::fromNanoseconds(ms * 1'000'000); }
constexpr Time seconds(std::int64_t s) { return Time::fromNanoseconds(s * 1'000'000'000); }

}  // namespace magvis
