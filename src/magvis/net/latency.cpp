#include "magvis/net/latency.hpp"

#include <algorithm>
#include <cmath>

namespace magvis::net {

void LatencyHistogram::add(std::int64_t ns) {
  ns = std::max<std::int64_t>(ns, 0);
  const std::int64_t bin = ns / 1000;
  if (bin < kBins)
    ++bins_[static_cast<std::size_t>(bin)];
  else
    ++overflow_;
  ++count_;
  sum_ns_ += ns;
  max_ns_ = std::max(max_ns_, ns);
}

void LatencyHistogram::clear() {
  std::fill(bins_.begin(), bins_.end(), 0u);
  overflow_ = count_ = 0;
  max_ns_ = sum_ns_ = 0;
}

double LatencyHistogram::quantileUs(double q) const {
  if (count_ == 0) return 0.0;
  // The smallest bin whose cumulative count reaches ceil(q·n).
  const auto need = static_cast<std::uint64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::int64_t b = 0; b < kBins; ++b) {
    seen += bins_[static_cast<std::size_t>(b)];
    if (seen >= std::max<std::uint64_t>(need, 1)) return std::min(static_cast<double>(b + 1), maxUs());
  }
  return maxUs();
}

}  // namespace magvis::net
