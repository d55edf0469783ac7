// The simulated magnetic world (sim/magnetic_world.hpp): the ideal world
// (the map is the truth), a finer truth, and a map made by a survey of it.
#include "magvis/sim/magnetic_world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "magvis/mag/synthetic_map.hpp"

namespace magvis::sim {
namespace {

Scenario small() {
  Scenario s;
  s.map.synthetic.extent_north_m = s.map.synthetic.extent_east_m = 8000.0;
  s.map.synthetic.envelope_scale_m = 3000.0;
  s.trajectory.start_lat_deg = 39.02;
  s.trajectory.start_lon_deg = -95.47;
  PlanItem w;
  w.to.north_m = 3000.0;
  w.to.east_m = 2000.0;
  w.alt_m = 400.0;
  s.trajectory.items.push_back(w);
  return s;
}

// RMS of map − truth over the map's valid cells at the map altitude, about
// its mean (the datum a levelled survey cannot know).
double mapError(const MagneticWorld& w, double* mean_out = nullptr) {
  const mag::MapGrid& g = w.map.grid();
  std::vector<double> e;
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) {
      if (!w.map.cellValid(i, j)) continue;
      const double t = w.truth->at(g.lat0_rad + i * g.dlat_rad, g.lon0_rad + j * g.dlon_rad, g.alt_m);
      if (std::isfinite(t)) e.push_back(w.map.value(i, j) - t);
    }
  double mean = 0.0, ss = 0.0;
  for (double x : e) mean += x / static_cast<double>(e.size());
  for (double x : e) ss += (x - mean) * (x - mean);
  if (mean_out) *mean_out = mean;
  return std::sqrt(ss / static_cast<double>(e.size()));
}

TEST(MagneticWorld, IdealWorldIsTheSynthesizedMap) {
  const Scenario s = small();
  auto w = buildMagneticWorld(s);
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_EQ(w->truth, nullptr);
  EXPECT_FALSE(w->survey);
  auto m = mag::synthesizeMap(s.map.synthetic);
  ASSERT_TRUE(m);
  EXPECT_EQ(w->map.grid().values_nT, m->grid().values_nT);
}

TEST(MagneticWorld, AFinerTruthSampledOnTheMapGrid) {
  Scenario s = small();
  s.map.truth_spacing_m = 25.0;
  auto w = buildMagneticWorld(s);
  ASSERT_TRUE(w) << w.error().message;
  ASSERT_NE(w->truth, nullptr);
  // At the nodes the map is the truth; between them the 100 m grid misses
  // what the 25 m field holds (bilinear, at the cell centres).
  const mag::MapGrid& g = w->map.grid();
  double node = 0.0, centre = 0.0;
  int n = 0;
  for (int i = 1; i + 2 < g.ny; i += 3)
    for (int j = 1; j + 2 < g.nx; j += 3, ++n) {
      const double lat = g.lat0_rad + i * g.dlat_rad, lon = g.lon0_rad + j * g.dlon_rad;
      node = std::max(node, std::abs(w->map.value(i, j) - w->truth->at(lat, lon, g.alt_m)));
      const double e = w->map.at(lat + 0.5 * g.dlat_rad, lon + 0.5 * g.dlon_rad).value_nT -
                       w->truth->at(lat + 0.5 * g.dlat_rad, lon + 0.5 * g.dlon_rad, g.alt_m);
      centre += e * e;
    }
  centre = std::sqrt(centre / n);
  std::printf("map - truth: %.2e nT at the nodes, %.3f nT RMS at the cell centres\n", node, centre);
  EXPECT_LT(node, 1e-9);
  EXPECT_GT(centre, 0.05);
  EXPECT_LT(centre, 1.0);
}

TEST(MagneticWorld, ASurveyMakesTheMapWithItsSigma) {
  Scenario s = small();
  s.map.truth_spacing_m = 25.0;
  s.map.survey.enabled = true;
  auto w = buildMagneticWorld(s);
  ASSERT_TRUE(w) << w.error().message;
  ASSERT_TRUE(w->survey);
  ASSERT_TRUE(w->map.hasSigma());
  std::printf("%s\n%s", w->source.c_str(), mag::text(*w->survey).c_str());
  double mean = 0.0;
  const double rms = mapError(*w, &mean);
  const mag::MapSummary sum = w->map.summary();
  std::printf("survey map - truth: %.3f nT RMS about its mean %.3f nT; 1 sigma mean %.3f nT\n", rms, mean,
              sum.sigma_mean_nT);
  // Line offsets (3 nT), heading error (1.5 nT), a 1 nT temporal residual
  // and 0.1 nT noise, lines 400 m apart: levelled and gridded, the map is off
  // the truth by several tenths of a nT, not by the raw survey's errors.
  EXPECT_GT(rms, 0.2);
  EXPECT_LT(rms, 3.0);
  EXPECT_GT(sum.sigma_mean_nT, 0.3 * rms);
  EXPECT_LT(sum.sigma_mean_nT, 3.0 * rms);
  EXPECT_GT(w->survey->levelling->rms_before_nT, 3.0);
}

TEST(MagneticWorld, ASurveyNeedsAFinerTruth) {
  Scenario s = small();
  s.map.survey.enabled = true;
  auto w = buildMagneticWorld(s);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("map.survey.enabled: a survey needs a truth finer than the map"), std::string::npos)
      << w.error().message;
  s.map.truth_spacing_m = 200.0;
  w = buildMagneticWorld(s);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("map.truth_spacing_m = 200"), std::string::npos) << w.error().message;
}

}  // namespace
}  // namespace magvis::sim
