// `magvis calibrate` measures the level of the compensated scalar over the
// map, and `run --tl` starts the magnetometer bias from it. Without it the
// bias started at 0 nT while the compensated scalar sat about 200 nT below
// main field + map on the default flight: every scalar sample failed the
// innovation gate (serve's soak fused 1405 of 36 053).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "magvis/config/tl_coefficients.hpp"
#include "support/run_magvis.hpp"

namespace {

namespace fs = std::filesystem;
using magvis::test::runMagvis;

struct ScalarCounts {
  long fused = -1, gated = 0;
};

// "scalar_mag    fused N[, chi2_gate M]..." of run's report.
ScalarCounts scalarCounts(const std::string& out) {
  ScalarCounts c;
  std::smatch m;
  if (std::regex_search(out, m, std::regex("scalar_mag +fused ([0-9]+)"))) c.fused = std::stol(m[1].str());
  if (std::regex_search(out, m, std::regex("scalar_mag [^\\n]*chi2_gate ([0-9]+)"))) c.gated = std::stol(m[1].str());
  return c;
}

TEST(CalibrateLevel, IsMeasuredOverTheMapAndSeedsTheMagnetometerBias) {
  const std::string dir = (fs::temp_directory_path() / ("magvis_level_" + std::to_string(::getpid()))).string();
  fs::create_directories(dir);
  const std::string flight = dir + "/flight.h5";
  auto sim = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/default.yaml -o '" + flight + "' --duration 800");
  ASSERT_EQ(sim.status, 0) << sim.output;
  std::smatch box;
  ASSERT_TRUE(std::regex_search(sim.output, box, std::regex("calibration_box: ([0-9.]+) \\.\\. ([0-9.]+) s")))
      << sim.output;
  const std::string segment = box[1].str() + ":" + box[2].str();

  // The level of the coefficient file, with the real-time path's backward
  // differences, is the one the in-flight calibration measures (from the
  // navigator's positions instead of the truth's): within 0.5 nT.
  auto cal = runMagvis("calibrate '" + flight + "' --segment " + segment + " --derivative backward -o '" + dir +
                       "/tl.yaml'");
  ASSERT_EQ(cal.status, 0) << cal.output;
  auto tl = magvis::config::readTlCoefficients(dir + "/tl.yaml");
  ASSERT_TRUE(tl) << tl.error().message;
  ASSERT_TRUE(tl->level.has_value());
  EXPECT_GT(tl->level->samples, 4000u);
  EXPECT_EQ(tl->level->map, flight + " /map");
  EXPECT_NE(cal.output.find("level          "), std::string::npos) << cal.output;
  auto inflight = runMagvis("run '" + flight + "' --calibrate " + segment + " --mag-from " + box[2].str() +
                            " --no-fixes -o '" + dir + "/cal'");
  ASSERT_EQ(inflight.status, 0) << inflight.output;
  std::smatch lv;
  ASSERT_TRUE(std::regex_search(inflight.output, lv, std::regex("level (-?[0-9.]+) nT"))) << inflight.output;
  EXPECT_NEAR(tl->level->offset_nT, std::stod(lv[1].str()), 0.5);
  EXPECT_GT(std::abs(tl->level->offset_nT), 50.0);  // the default aircraft's level is far outside the gate

  // With the level, the scalar is fused from the start; also when it starts
  // late (--mag-from), the bias being seeded at its first sample.
  for (const std::string& extra : {std::string(), " --mag-from " + box[2].str()}) {
    auto run = runMagvis("run '" + flight + "' --tl '" + dir + "/tl.yaml'" + extra + " -o '" + dir + "/tl_run'");
    ASSERT_EQ(run.status, 0) << run.output;
    const ScalarCounts c = scalarCounts(run.output);
    ASSERT_GT(c.fused, 0) << run.output;
    EXPECT_LT(c.gated, c.fused / 100) << extra << "\n" << run.output;
    EXPECT_NE(run.output.find("(level "), std::string::npos) << run.output;
  }

  // The same coefficients without the level: the bias starts at 0 and,
  // without bias steps (filter.mag_step_count 0), the gate refuses nearly
  // everything (the defect), and the report says so. With them (the default)
  // the first readings are taken as a step of the bias and the rest is fused.
  tl->level.reset();
  ASSERT_TRUE(magvis::config::writeTlCoefficients(dir + "/tl0.yaml", *tl));
  {
    std::ofstream cfg(dir + "/no_steps.yaml");
    cfg << "filter:\n  mag_step_count: 0\n";
  }
  auto run0 = runMagvis("run '" + flight + "' --tl '" + dir + "/tl0.yaml' --config '" + dir + "/no_steps.yaml' -o '" +
                        dir + "/tl0_run'");
  ASSERT_EQ(run0.status, 0) << run0.output;
  const ScalarCounts c0 = scalarCounts(run0.output);
  EXPECT_GT(c0.gated, 10 * std::max(c0.fused, 1L)) << run0.output;
  EXPECT_NE(run0.output.find("no level: the magnetometer bias starts at 0 nT"), std::string::npos) << run0.output;
  auto run1 = runMagvis("run '" + flight + "' --tl '" + dir + "/tl0.yaml' -o '" + dir + "/tl1_run'");
  ASSERT_EQ(run1.status, 0) << run1.output;
  const ScalarCounts c1 = scalarCounts(run1.output);
  EXPECT_LT(c1.gated, c1.fused / 100) << run1.output;
  EXPECT_NE(run1.output.find("bias steps"), std::string::npos) << run1.output;

  std::error_code ec;
  fs::remove_all(dir, ec);
}

}  // namespace
