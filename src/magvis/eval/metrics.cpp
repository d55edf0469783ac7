#include "magvis/eval/metrics.hpp"

#include "magvis/core/chi_square.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace magvis::eval {

void HorizontalErrors::add(double n, double e) {
  const double r2 = n * n + e * e;
  norms_.push_back(std::sqrt(r2));
  sum2_ += r2;
}

double HorizontalErrors::drms() const {
  return norms_.empty() ? std::numeric_limits<double>::quiet_NaN()
                        : std::sqrt(sum2_ / static_cast<double>(norms_.size()));
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = p / 100.0 * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

double HorizontalErrors::cep(double p) const { return percentile(norms_, p); }

double HorizontalErrors::max() const {
  return norms_.empty() ? std::numeric_limits<double>::quiet_NaN() : *std::max_element(norms_.begin(), norms_.end());
}

double HorizontalErrors::final() const {
  return norms_.empty() ? std::numeric_limits<double>::quiet_NaN() : norms_.back();
}

std::pair<double, double> ChiSquareMean::bounds95() const {
  if (n_ == 0) return {0.0, 0.0};
  const double k = static_cast<double>(dof_) * static_cast<double>(n_);
  return {chiSquareQuantile(k, 0.025) / static_cast<double>(n_), chiSquareQuantile(k, 0.975) / static_cast<double>(n_)};
}

AneesStatistics aneesStatistics(const std::vector<const std::vector<double>*>& nees_per_run, double dof) {
  AneesStatistics a;
  a.mean = a.fraction_inside = std::nan("");
  if (nees_per_run.empty()) return a;
  const auto M = static_cast<double>(nees_per_run.size());
  a.lo = chiSquareQuantile(dof * M, 0.025) / M;
  a.hi = chiSquareQuantile(dof * M, 0.975) / M;
  std::size_t n = nees_per_run.front()->size();
  for (const auto* r : nees_per_run) n = std::min(n, r->size());
  double sum = 0.0;
  std::size_t inside = 0;
  for (std::size_t e = 0; e < n; ++e) {
    double x = 0.0;
    for (const auto* r : nees_per_run) x += (*r)[e];
    x /= M;
    sum += x;
    if (x >= a.lo && x <= a.hi) ++inside;
  }
  a.epochs = n;
  if (n) {
    a.mean = sum / static_cast<double>(n);
    a.fraction_inside = static_cast<double>(inside) / static_cast<double>(n);
  }
  return a;
}

}  // namespace magvis::eval
