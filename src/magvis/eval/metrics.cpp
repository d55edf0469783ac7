#include "magvis/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace magvis::eval {

namespace {

// Regularized lower incomplete gamma P(a, x) (Numerical Recipes §6.2).
double gammaP(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double gln = std::lgamma(a);
  if (x < a + 1.0) {
    double sum = 1.0 / a, del = sum, ap = a;
    for (int n = 0; n < 100000; ++n) {
      ap += 1.0;
      del *= x / ap;
      sum += del;
      if (std::abs(del) < std::abs(sum) * 1e-15) break;
    }
    return sum * std::exp(-x + a * std::log(x) - gln);
  }
  double b = x + 1.0 - a, c = 1e300, d = 1.0 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-15) break;
  }
  return 1.0 - std::exp(-x + a * std::log(x) - gln) * h;
}

}  // namespace

void HorizontalErrors::add(double n, double e) {
  const double r2 = n * n + e * e;
  norms_.push_back(std::sqrt(r2));
  sum2_ += r2;
}

double HorizontalErrors::drms() const {
  return norms_.empty() ? std::numeric_limits<double>::quiet_NaN() : std::sqrt(sum2_ / static_cast<double>(norms_.size()));
}

double HorizontalErrors::cep(double percentile) const {
  if (norms_.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> v = norms_;
  // Linear interpolation between order statistics (type 7).
  std::sort(v.begin(), v.end());
  const double pos = percentile / 100.0 * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

double HorizontalErrors::max() const {
  return norms_.empty() ? std::numeric_limits<double>::quiet_NaN() : *std::max_element(norms_.begin(), norms_.end());
}

double HorizontalErrors::final() const {
  return norms_.empty() ? std::numeric_limits<double>::quiet_NaN() : norms_.back();
}

double chiSquareQuantile(double k, double p) {
  const double a = 0.5 * k;
  double lo = 0.0, hi = std::max(1.0, k);
  while (gammaP(a, 0.5 * hi) < p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (gammaP(a, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::pair<double, double> ChiSquareMean::bounds95() const {
  if (n_ == 0) return {0.0, 0.0};
  const double k = static_cast<double>(dof_) * static_cast<double>(n_);
  return {chiSquareQuantile(k, 0.025) / static_cast<double>(n_), chiSquareQuantile(k, 0.975) / static_cast<double>(n_)};
}

}  // namespace magvis::eval
