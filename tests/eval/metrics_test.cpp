#include "magvis/eval/metrics.hpp"

#include "magvis/core/chi_square.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace magvis::eval {

using magvis::chiSquareQuantile;

TEST(Metrics, DrmsCepMaxFinal) {
  HorizontalErrors e;
  e.add(3.0, 4.0);   // 5
  e.add(0.0, 1.0);   // 1
  e.add(-6.0, 8.0);  // 10
  e.add(0.0, 0.0);   // 0
  EXPECT_EQ(e.count(), 4u);
  EXPECT_NEAR(e.drms(), std::sqrt((25.0 + 1.0 + 100.0) / 4.0), 1e-12);
  EXPECT_NEAR(e.cep(50.0), 3.0, 1e-12);  // between 1 and 5
  EXPECT_NEAR(e.cep(100.0 * 2.0 / 3.0), 5.0, 1e-12);
  EXPECT_DOUBLE_EQ(e.max(), 10.0);
  EXPECT_DOUBLE_EQ(e.final(), 0.0);
  EXPECT_TRUE(std::isnan(HorizontalErrors{}.drms()));
}

// For a circular Gaussian with σ per axis: DRMS = √2 σ, CEP50 = 1.1774 σ,
// CEP95 = 2.4477 σ (Rayleigh quantiles).
// percentile: type 7 interpolation; 0 and 100 are the extremes; NaN when empty.
TEST(Metrics, Percentile) {
  EXPECT_EQ(percentile({4.0, 1.0, 3.0, 2.0}, 0.0), 1.0);
  EXPECT_EQ(percentile({4.0, 1.0, 3.0, 2.0}, 100.0), 4.0);
  EXPECT_NEAR(percentile({4.0, 1.0, 3.0, 2.0}, 50.0), 2.5, 1e-15);
  EXPECT_NEAR(percentile({10.0, 20.0}, 95.0), 19.5, 1e-12);
  EXPECT_TRUE(std::isnan(percentile({}, 50.0)));
}

TEST(Metrics, CircularGaussianFigures) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 2.0);
  HorizontalErrors e;
  for (int i = 0; i < 200000; ++i) e.add(n(rng), n(rng));
  EXPECT_NEAR(e.drms(), std::sqrt(2.0) * 2.0, 0.01);
  EXPECT_NEAR(e.cep(50.0), 1.17741 * 2.0, 0.01);
  EXPECT_NEAR(e.cep(95.0), 2.44775 * 2.0, 0.02);
}

TEST(Metrics, ChiSquareBounds) {
  EXPECT_NEAR(chiSquareQuantile(1.0, 0.95), 3.841459, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(9.0, 0.975), 19.022768, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(1000.0, 0.025), 914.2572, 1e-3);
  ChiSquareMean m(9);
  for (int i = 0; i < 100; ++i) m.add(9.0);
  const auto b = m.bounds95();
  EXPECT_NEAR(b.first, chiSquareQuantile(900.0, 0.025) / 100.0, 1e-12);
  EXPECT_LT(b.first, 9.0);
  EXPECT_GT(b.second, 9.0);
  EXPECT_DOUBLE_EQ(m.mean(), 9.0);
}

}  // namespace magvis::eval

namespace magvis::eval {
namespace {

// GIVEN 20 runs of χ²(9) NEES draws (a consistent filter) THEN the ANEES is 9
// within its own 1σ over 500 epochs (sd of the mean 0.03) and 95 % ± 3 % of
// the epochs lie inside the interval; NEES twice too large leaves none inside;
// runs of unequal length are taken over the epochs they share.
TEST(AneesStatistics, ConsistentRunsSitInsideTheIntervalInflatedOnesDoNot) {
  std::mt19937_64 rng(17);
  std::chi_squared_distribution<double> chi2(9.0);
  std::vector<std::vector<double>> runs(20, std::vector<double>(500));
  for (auto& r : runs)
    for (double& v : r) v = chi2(rng);
  runs[3].resize(480);
  std::vector<const std::vector<double>*> p, twice_p;
  std::vector<std::vector<double>> twice = runs;
  for (auto& r : twice)
    for (double& v : r) v *= 2.0;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    p.push_back(&runs[k]);
    twice_p.push_back(&twice[k]);
  }
  const AneesStatistics a = aneesStatistics(p, 9.0);
  EXPECT_EQ(a.epochs, 480u);
  EXPECT_NEAR(a.mean, 9.0, 3 * std::sqrt(2.0 * 9.0 / 20.0 / 480.0));
  EXPECT_NEAR(a.fraction_inside, 0.95, 0.03);
  // M·ANEES ~ χ²(180): the interval is [144.741, 219.044] / 20 (the
  // regularized incomplete gamma function inverted by bisection).
  EXPECT_NEAR(a.lo, 7.237063, 1e-5);
  EXPECT_NEAR(a.hi, 10.952216, 1e-5);
  const AneesStatistics b = aneesStatistics(twice_p, 9.0);
  EXPECT_LT(b.fraction_inside, 0.01);
  EXPECT_TRUE(std::isnan(aneesStatistics({}, 9.0).mean));
}

}  // namespace
}  // namespace magvis::eval
