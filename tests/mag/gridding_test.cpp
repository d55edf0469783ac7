// The map maker (mag/gridding.hpp): tie-line levelling, minimum-curvature
// gridding and the per-cell 1σ, on surveys flown over a known field.
#include "magvis/mag/gridding.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/mag/synthetic_map.hpp"
#include "support/gmt.hpp"
#include "support/survey.hpp"
#include <filesystem>
#include <unistd.h>

namespace magvis::mag {
namespace {

namespace c = magvis::constants;

TEST(Levelling, RecoversLineOffsetsUpToTheirMean) {
  const Map truth = test::surveyTruth(6000.0, 25.0, 3);
  test::SurveyPlan plan;
  plan.extent_m = 6000.0;
  plan.line_offset_nT = 5.0;
  const test::Survey s = test::flySurvey(truth, plan, 11);
  auto l = levelLines(s.data);
  ASSERT_TRUE(l) << l.error().message;
  // 15 lines × 2 ties = 30 crossings (lines 400 m apart, ties 4 km: x = 0 and 4000 m... within 6 km)
  EXPECT_EQ(l->lines.size(), s.offsets.size());
  EXPECT_GE(l->crossings, 2u * 15u);
  double mean_true = 0.0, mean_est = 0.0;
  for (std::size_t k = 0; k < l->lines.size(); ++k) {
    mean_true += s.offsets.at(l->lines[k]);
    mean_est += l->offset_nT[k];
  }
  mean_true /= static_cast<double>(l->lines.size());
  mean_est /= static_cast<double>(l->lines.size());
  EXPECT_NEAR(mean_est, 0.0, 1e-9);
  double worst = 0.0;
  for (std::size_t k = 0; k < l->lines.size(); ++k)
    worst = std::max(worst, std::abs(l->offset_nT[k] - (s.offsets.at(l->lines[k]) - mean_true)));
  std::printf("levelling: %zu crossings, RMS %.3f -> %.3f nT, worst offset error %.4f nT\n", l->crossings,
              l->rms_before_nT, l->rms_after_nT, worst);
  // Without other errors the crossings are explained up to the linear
  // interpolation along each line (7 m samples of a smooth field).
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(l->rms_before_nT, 3.0);
  EXPECT_LT(l->rms_after_nT, 0.05);
}

// GIVEN 12 km surveys (lines 400 m, ties 4 km, 3 nT line offsets, 0.1 nT
//       noise) over 25 m fields of three seeds
// WHEN each is levelled and gridded to 100 m
// THEN the map is within 1 nT RMS of the field (about the map's datum level,
//      which levelling cannot know), and the error over the 1σ has an RMS
//      between 0.7 and 1.4: the 1σ is neither much too optimistic nor
//      inflated (measured 1.09, 1.00, 1.30: it leans optimistic).
class GriddingSeeds : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(GriddingSeeds, MatchesTheFieldAndItsSigmaIsHonest) {
  const Map truth = test::surveyTruth(12000.0, 25.0, GetParam());
  test::SurveyPlan plan;
  plan.extent_m = 12000.0;
  plan.noise_nT = 0.1;
  plan.line_offset_nT = 3.0;
  const test::Survey s = test::flySurvey(truth, plan, GetParam() + 100);
  GridOptions o;
  o.cell_m = 100.0;
  auto r = gridSurvey(s.data, o);
  ASSERT_TRUE(r) << r.error().message;
  std::printf("%s", text(r->report).c_str());
  const Map& m = r->map;
  const MapGrid& g = m.grid();
  std::vector<double> err, sig;
  double st = 0.0;
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) {
      if (!m.cellValid(i, j)) continue;
      const MapSample t = truth.at(g.lat0_rad + i * g.dlat_rad, g.lon0_rad + j * g.dlon_rad);
      if (!t.valid) continue;
      const std::size_t q = static_cast<std::size_t>(i * g.nx + j);
      err.push_back(g.values_nT[q] - t.value_nT);
      sig.push_back(g.sigma_nT[q]);
      st += t.value_nT * t.value_nT;
    }
  const int n = static_cast<int>(err.size());
  ASSERT_GT(n, 10000);
  double mean = 0.0;
  for (double e : err) mean += e / n;
  double se = 0.0, sz = 0.0;
  for (int k = 0; k < n; ++k) {
    se += (err[k] - mean) * (err[k] - mean);
    sz += (err[k] - mean) * (err[k] - mean) / (sig[k] * sig[k]);
  }
  const double rms = std::sqrt(se / n), z = std::sqrt(sz / n);
  std::printf("seed %llu: error %.3f nT RMS about its mean %.3f nT (field %.1f nT RMS), error/sigma RMS %.3f over %d "
              "cells (scale %.2f)\n",
              static_cast<unsigned long long>(GetParam()), rms, mean, std::sqrt(st / n), z, n,
              r->report.interpolation_scale);
  EXPECT_LT(rms, 1.0);
  EXPECT_GT(z, 0.7);
  EXPECT_LT(z, 1.4);
}
INSTANTIATE_TEST_SUITE_P(Seeds, GriddingSeeds, ::testing::Values(5u, 6u, 7u));

// GIVEN a 12 km survey (lines 400 m, ties 4 km) over a 25 m field, levelled
// WHEN it is gridded to 100 m by magvis and by GMT blockmean + surface -T0
// THEN the two agree to ≤ 0.5 nT RMS inside the survey.
TEST(GriddingGmt, AgreesWithGmtSurface) {
  if (!test::gmtAvailable()) GTEST_SKIP() << "gmt not installed (scripts/setup.sh installs it)";
  const Map truth = test::surveyTruth(12000.0, 25.0, 5);
  test::SurveyPlan plan;
  plan.extent_m = 12000.0;
  plan.noise_nT = 0.1;
  test::Survey s = test::flySurvey(truth, plan, 3);
  GridOptions o;
  o.cell_m = 100.0;
  o.level = false;
  const auto t0 = std::chrono::steady_clock::now();
  auto r = gridSurvey(s.data, o);
  const double ours_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r) << r.error().message;
  const MapGrid& g = r->map.grid();
  std::vector<double> x, y;
  for (std::size_t k = 0; k < s.data.size(); ++k) {
    x.push_back((s.data.lon_rad[k] - g.lon0_rad) / g.dlon_rad * o.cell_m);
    y.push_back((s.data.lat_rad[k] - g.lat0_rad) / g.dlat_rad * o.cell_m);
  }
  const auto dir = std::filesystem::temp_directory_path() / ("magvis_gmt_grid_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  double gmt_s = 0.0;
  const std::vector<double> gmt = test::gmtSurface(x, y, s.data.value_nT, g.ny, g.nx, o.cell_m, dir.string(), &gmt_s);
  std::filesystem::remove_all(dir);
  ASSERT_EQ(gmt.size(), g.values_nT.size()) << "gmt surface failed";
  double sd = 0.0, st = 0.0;
  int n = 0;
  for (int i = 2; i < g.ny - 2; ++i)
    for (int j = 2; j < g.nx - 2; ++j) {
      const std::size_t q = static_cast<std::size_t>(i * g.nx + j);
      sd += (g.values_nT[q] - gmt[q]) * (g.values_nT[q] - gmt[q]);
      const MapSample t = truth.at(g.lat0_rad + i * g.dlat_rad, g.lon0_rad + j * g.dlon_rad);
      st += (gmt[q] - t.value_nT) * (gmt[q] - t.value_nT);
      ++n;
    }
  std::printf("magvis vs GMT surface: %.3f nT RMS over %d nodes (GMT vs the truth %.3f nT RMS); %.2f s vs %.2f s\n",
              std::sqrt(sd / n), n, std::sqrt(st / n), ours_s, gmt_s);
  EXPECT_LT(std::sqrt(sd / n), 0.5);
}

}  // namespace
}  // namespace magvis::mag
