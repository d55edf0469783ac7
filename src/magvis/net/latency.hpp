#pragma once
// LatencyHistogram: latency percentiles of a live run without storing every
// sample or allocating while it runs: 1 µs bins up to 100 ms (allocated at
// construction), everything above in one overflow bin, and the exact maximum.
// A percentile is the upper edge of the bin that holds it, so it is exact to
// 1 µs below 100 ms; above, it is reported as the maximum.
#include <cstdint>
#include <vector>

namespace magvis::net {

class LatencyHistogram {
 public:
  static constexpr std::int64_t kBins = 100'000;  ///< 1 µs each: 0 … 100 ms

  LatencyHistogram() : bins_(kBins, 0) {}

  /// One latency [ns] (negative values, from clock steps, count as 0).
  void add(std::int64_t ns);
  std::uint64_t count() const { return count_; }
  /// The q-quantile (0 < q ≤ 1) [µs]; 0 when empty.
  double quantileUs(double q) const;
  double maxUs() const { return static_cast<double>(max_ns_) * 1e-3; }
  double meanUs() const { return count_ ? static_cast<double>(sum_ns_) * 1e-3 / static_cast<double>(count_) : 0.0; }
  /// Empties it (its bins stay allocated).
  void clear();

 private:
  std::vector<std::uint32_t> bins_;
  std::uint64_t overflow_ = 0;
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
  std::int64_t sum_ns_ = 0;
};

}  // namespace magvis::net
