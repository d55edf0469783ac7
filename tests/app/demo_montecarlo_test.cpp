// `magvis demo --runs N`: the Monte Carlo acceptance of the navigator on the
// default scenario (issue acceptance: mag only DRMS ≤ 1.25 × CRLB and ≤ 1/10
// of the free INS; mag + fixes DRMS ≤ 5 m; average NEES against its χ² bounds).
// The full 20-seed hour is the `slow` test; the smoke version flies 2 seeds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "support/run_magvis.hpp"

namespace magvis {

namespace {

namespace fs = std::filesystem;

// "lane": {... "key": value ...} in montecarlo.json; NaN when absent.
double laneValue(const std::string& json, const std::string& lane, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + lane + "\": \\{[^}]*\"" + key + "\": ([-0-9.e+]+)")))
    return std::nan("");
  return std::stod(m[1]);
}

struct MonteCarlo {
  std::string json;
  double lo = std::nan(""), hi = std::nan("");
};

MonteCarlo fly(int runs, const std::string& extra) {
  const std::string dir =
      (fs::temp_directory_path() / ("magvis_mc_" + std::to_string(::getpid()) + "_" + std::to_string(runs))).string();
  const auto r = test::runMagvis("demo --no-report --fixes stand-in --runs " + std::to_string(runs) + " " + extra + " -o '" + dir + "'");
  EXPECT_EQ(r.status, 0) << r.output;
  std::printf("%s\n", r.output.substr(r.output.find("Monte Carlo") == std::string::npos ? 0 : r.output.find("Monte Carlo")).c_str());
  MonteCarlo mc;
  mc.json = test::slurp(dir + "/montecarlo.json");
  std::smatch m;
  if (std::regex_search(mc.json, m, std::regex("\"anees_bounds\": \\[([-0-9.e+]+), ([-0-9.e+]+)\\]"))) {
    mc.lo = std::stod(m[1]);
    mc.hi = std::stod(m[2]);
  }
  fs::remove_all(dir);
  return mc;
}

}  // namespace

#ifdef MAGVIS_MONTE_CARLO_SLOW
// GIVEN the default scenario flown with 20 seeds (1 h, IMU 100 Hz)
// THEN mag only: DRMS ≤ 1.25 × CRLB DRMS and ≤ 1/10 of the free INS; the
// average NEES over the runs lies inside its 95 % χ² bounds; mag + fixes DRMS ≤ 5 m.
TEST(DemoMonteCarlo, TwentySeedsMeetTheAcceptance) {
  const MonteCarlo mc = fly(20, "");
  const double drms = laneValue(mc.json, "mag_only", "drms_m"), crlb = laneValue(mc.json, "mag_only", "crlb_drms_m");
  const double ins = laneValue(mc.json, "ins_only", "drms_m");
  EXPECT_LE(drms, 1.25 * crlb);
  EXPECT_LE(drms, ins / 10.0);
  EXPECT_LE(laneValue(mc.json, "mag_fixes", "drms_m"), 5.0);
  // Over the lake (no fixes) the magnetometer keeps the error bounded.
  EXPECT_LE(laneValue(mc.json, "mag_fixes", "over_water_max_err_m"), 10.0);
  const double anees = laneValue(mc.json, "mag_only", "anees_mean");
  EXPECT_GE(anees, mc.lo);
  EXPECT_LE(anees, mc.hi);
}
#else
// GIVEN two seeds of the first 1500 s THEN the Monte Carlo summary has every
// lane with finite figures, the ANEES bounds of 2 runs (χ²(18) / 2), and the
// aided lanes beat the INS alone.
TEST(DemoMonteCarlo, SmokeTwoSeeds) {
  const MonteCarlo mc = fly(2, "--duration 1500");
  EXPECT_NEAR(mc.lo, 8.231 / 2.0, 1e-3);
  EXPECT_NEAR(mc.hi, 31.526 / 2.0, 1e-3);
  for (const char* lane : {"mag_fixes", "mag_only", "ins_only"}) {
    EXPECT_TRUE(std::isfinite(laneValue(mc.json, lane, "drms_m"))) << lane;
    EXPECT_TRUE(std::isfinite(laneValue(mc.json, lane, "anees_mean"))) << lane;
    EXPECT_NEAR(laneValue(mc.json, lane, "epochs"), 782.0, 2.0) << lane;
  }
  EXPECT_LT(laneValue(mc.json, "mag_fixes", "drms_m"), 5.0);
  EXPECT_LE(laneValue(mc.json, "mag_fixes", "over_water_max_err_m"), 10.0);
  EXPECT_LT(laneValue(mc.json, "mag_only", "drms_m"), laneValue(mc.json, "ins_only", "drms_m"));
  EXPECT_TRUE(std::isfinite(laneValue(mc.json, "mag_only", "crlb_drms_m")));
}
#endif

}  // namespace magvis
