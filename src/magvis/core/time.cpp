#include "magvis/core/time.hpp"

#include "magvis/core/assert.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace magvis {

std::optional<Time> Time::tryFromSeconds(double s) {
  if (!(std::abs(s) <= kMaxSeconds)) return std::nullopt;  // NaN too
  return Time(static_cast<std::int64_t>(std::llround(s * 1e9)));
}

Time Time::fromSeconds(double s) {
  const std::optional<Time> t = tryFromSeconds(s);
  MAGVIS_ASSERT(t.has_value(), "Time::fromSeconds(" + std::to_string(s) + "): not a time within ±9.2e9 s");
  return *t;
}

std::string Time::toString() const {
  char buf[48];
  const std::int64_t a = ns_ < 0 ? -ns_ : ns_;
  std::snprintf(buf, sizeof buf, "%s%lld.%09lld s", ns_ < 0 ? "-" : "", static_cast<long long>(a / 1'000'000'000),
                static_cast<long long>(a % 1'000'000'000));
  return buf;
}

}  // namespace magvis
