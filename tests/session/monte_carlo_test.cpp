// session::monteCarlo: the Monte Carlo acceptance of the navigator on the
// default scenario (mag only DRMS ≤ 1.25 × CRLB and ≤ 1/10 of the free INS;
// mag + fixes DRMS ≤ 5 m; average NEES against its χ² bounds), called as a
// library function. The full 20-seed hour is the `slow` test; the smoke
// version flies 2 seeds of the first 1500 s.
#include "magvis/session/run_scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "magvis/config/scenario_file.hpp"

namespace magvis::session {

namespace {

MonteCarloResult fly(int runs, double duration_s) {
  auto sc = config::readScenario(std::string(MAGVIS_SOURCE_DIR) + "/scenarios/default.yaml");
  EXPECT_TRUE(sc.ok()) << sc.error().message;
  sim::Scenario s = *sc;
  s.trajectory.rate_Hz = 100.0;  // as `magvis demo`
  s.truth_rate_Hz = std::min(s.truth_rate_Hz, 100.0);
  if (duration_s > 0.0) s.duration_s = duration_s;
  ScenarioRunOptions o;
  o.fixes = Fixes::kStandIn;
  auto mc = monteCarlo(s, o, runs);
  EXPECT_TRUE(mc.ok()) << mc.error().message;
  std::printf("%s", monteCarloText(*mc).c_str());
  return std::move(*mc);
}

const MonteCarloLane& lane(const MonteCarloResult& m, const std::string& key) {
  for (const MonteCarloLane& l : m.lanes)
    if (l.key == key) return l;
  ADD_FAILURE() << "no lane " << key;
  return m.lanes.front();
}

// A run of one lane with these epoch NEES values (9 dof) and this many
// epochs whose covariance was not positive definite.
RunResult syntheticRun(std::uint64_t seed, const std::vector<double>& nees, std::size_t cov_not_pd) {
  RunResult r;
  r.seed = seed;
  LaneResult l;
  l.name = l.key = "mag_only";
  for (double v : nees) {
    l.nees.push_back(v);
    l.eval.nees.add(v);
    l.eval.errors.add(static_cast<double>(seed), 0.0);
  }
  l.cov_not_pd = cov_not_pd;
  r.lanes.push_back(std::move(l));
  return r;
}

}  // namespace

// GIVEN four runs: consistent, one epoch's NEES just above 100 × χ²(9, 0.975),
// one NaN NEES, one epoch with a covariance not positive definite
// THEN three divergences, each counted under its cause, the threshold is
// 100 × 19.023, and the per-run figures are those runs'.
TEST(MonteCarloStatistics, CountsDivergencesByCause) {
  const double threshold = 100.0 * 19.0228;
  std::vector<RunResult> runs;
  runs.push_back(syntheticRun(1, {9.0, 8.0, 10.0}, 0));
  runs.push_back(syntheticRun(2, {9.0, threshold * 1.001, 10.0}, 0));
  runs.push_back(syntheticRun(3, {9.0, std::nan(""), 10.0}, 0));
  runs.push_back(syntheticRun(4, {9.0, 9.0, 9.0}, 1));
  const MonteCarloResult m = monteCarloStatistics(std::move(runs));
  EXPECT_NEAR(m.nees_divergence, threshold, 0.01);
  const MonteCarloLane& l = lane(m, "mag_only");
  EXPECT_EQ(l.divergences, 3u);
  EXPECT_EQ(l.nees_over_runs, 2u);
  EXPECT_EQ(l.cov_not_pd_runs, 1u);
  ASSERT_EQ(l.nees_mean_per_seed.size(), 4u);
  EXPECT_NEAR(l.nees_mean_per_seed[0], 9.0, 1e-12);
  EXPECT_NEAR(l.nees_max_per_seed[1], threshold * 1.001, 1e-9);
  EXPECT_NEAR(l.drms_per_seed_m[3], 4.0, 1e-12);
  // A run just below the threshold is not a divergence.
  std::vector<RunResult> below;
  below.push_back(syntheticRun(5, {threshold * 0.999}, 0));
  EXPECT_EQ(lane(monteCarloStatistics(std::move(below)), "mag_only").divergences, 0u);
}

#ifdef MAGVIS_MONTE_CARLO_SLOW
// GIVEN the default scenario flown with 20 seeds (1 h, IMU 100 Hz)
// THEN mag only: DRMS ≤ 1.25 × CRLB DRMS and ≤ 1/10 of the free INS; the
// average NEES over the runs lies inside its 95 % χ² bounds; the NIS of the
// magnetometer updates the gate let through lies in [0.7, 1.3]; mag + fixes
// DRMS ≤ 5 m.
TEST(MonteCarlo, TwentySeedsMeetTheAcceptance) {
  const MonteCarloResult mc = fly(20, 0.0);
  const MonteCarloLane& m = lane(mc, "mag_only");
  std::printf("mag only: DRMS %.2f m, CRLB %.2f m, ANEES %.2f (%.2f .. %.2f), NIS %.3f (accepted %.3f)\n", m.drms_m,
              m.crlb_drms_m, m.anees, mc.anees_lo, mc.anees_hi, m.nis_mean, m.nis_accepted_mean);
  EXPECT_GE(m.nis_accepted_mean, 0.7);
  EXPECT_LE(m.nis_accepted_mean, 1.3);
  EXPECT_LE(m.drms_m, 1.25 * m.crlb_drms_m);
  EXPECT_LE(m.drms_m, lane(mc, "ins_only").drms_m / 10.0);
  EXPECT_LE(lane(mc, "mag_fixes").drms_m, 5.0);
  // Over the lake (no fixes) the magnetometer keeps the error bounded.
  EXPECT_LE(lane(mc, "mag_fixes").over_water_max_err_m, 10.0);
  EXPECT_GE(m.anees, mc.anees_lo);
  EXPECT_LE(m.anees, mc.anees_hi);
  for (const MonteCarloLane& l : mc.lanes) EXPECT_EQ(l.divergences, 0u) << l.key;
}
#else
// GIVEN two seeds of the first 1500 s THEN every lane has finite figures over
// the same ~782 epochs after the GNSS loss, the ANEES bounds are those of 2
// runs (χ²(18) quantiles / 2), each run's seed is its own, and the aided lanes
// beat the INS alone.
TEST(MonteCarlo, SmokeTwoSeeds) {
  const MonteCarloResult mc = fly(2, 1500.0);
  ASSERT_EQ(mc.runs.size(), 2u);
  EXPECT_EQ(mc.runs[0].seed + 1, mc.runs[1].seed);
  EXPECT_NE(mc.runs[0].lanes[1].eval.errors.drms(), mc.runs[1].lanes[1].eval.errors.drms());
  EXPECT_NEAR(mc.anees_lo, 8.231 / 2.0, 1e-3);
  EXPECT_NEAR(mc.anees_hi, 31.526 / 2.0, 1e-3);
  for (const char* key : {"mag_fixes", "mag_only", "ins_only"}) {
    const MonteCarloLane& l = lane(mc, key);
    EXPECT_TRUE(std::isfinite(l.drms_m)) << key;
    EXPECT_TRUE(std::isfinite(l.anees)) << key;
    EXPECT_NEAR(static_cast<double>(l.epochs), 782.0, 2.0) << key;
    ASSERT_EQ(l.drms_per_seed_m.size(), 2u) << key;
    // The lane's DRMS is the RMS over the seeds.
    EXPECT_NEAR(
        l.drms_m,
        std::sqrt(0.5 * (l.drms_per_seed_m[0] * l.drms_per_seed_m[0] + l.drms_per_seed_m[1] * l.drms_per_seed_m[1])),
        1e-12)
        << key;
  }
  for (const MonteCarloLane& l : mc.lanes) {
    EXPECT_EQ(l.divergences, 0u) << l.key;
    ASSERT_EQ(l.nees_max_per_seed.size(), 2u) << l.key;
    EXPECT_GE(l.nees_max_per_seed[0], l.nees_mean_per_seed[0]) << l.key;
  }
  EXPECT_LT(lane(mc, "mag_fixes").drms_m, 5.0);
  EXPECT_LE(lane(mc, "mag_fixes").over_water_max_err_m, 10.0);
  EXPECT_LT(lane(mc, "mag_only").drms_m, lane(mc, "ins_only").drms_m);
  EXPECT_TRUE(std::isfinite(lane(mc, "mag_only").crlb_drms_m));
  EXPECT_FALSE(std::isfinite(lane(mc, "ins_only").crlb_drms_m));  // the INS alone carries no bound
}
#endif

}  // namespace magvis::session
