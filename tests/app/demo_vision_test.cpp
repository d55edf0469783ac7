// `magvis demo` with its camera: the hour of the default scenario with every
// camera frame rendered from the camera's world (another epoch of the
// reference, relief, buildings; docs/vision.md) and run through the vision
// pipeline (area correlation, then feature PnP). The acceptance, from
// OUT/summary.json: fixes for >= 80 % of the frames over textured land at
// 300-1000 m, none over water, forest or cloud, accepted-fix error <= 3 m
// (1 sigma per axis, horizontal) with a mean NEES(2) in [1, 3], wrong fixes
// (over 30 m or 5 sigma) at most 0.5 % of them, mag + vision DRMS <= 5 m
// over the hour, the filter's ANEES at most 20 (9 states); and every frame
// accounted for once.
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

// The first number after "key": following `after` in the text; NaN when absent.
double value(const std::string& json, const std::string& after, const std::string& key) {
  const std::size_t at = json.find(after);
  if (at == std::string::npos) return std::nan("");
  std::smatch m;
  const std::string rest = json.substr(at);
  if (!std::regex_search(rest, m, std::regex("\"" + key + "\": ([-0-9.e+]+)"))) return std::nan("");
  return std::stod(m[1]);
}

TEST(DemoVision, HourMeetsTheAcceptance) {
  const std::string dir = (fs::temp_directory_path() / ("magvis_demo_vision_" + std::to_string(::getpid()))).string();
  const auto r = test::runMagvis("demo --no-report -o '" + dir + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::size_t v = r.output.find("vision:");
  std::printf("%s\n", r.output.substr(v == std::string::npos ? 0 : v).c_str());
  const std::string j = test::slurp(dir + "/summary.json");
  ASSERT_NE(j.find("\"aiding\": \"mag + vision\""), std::string::npos) << j;

  const double frames = value(j, "\"vision\"", "frames");
  EXPECT_GE(frames, 3500.0);  // 1 Hz over the hour
  // Each frame ends in exactly one outcome.
  double outcomes = value(j, "\"vision\"", "accepted");
  const std::size_t rb = j.find("\"rejected\": {", j.find("\"vision\""));
  ASSERT_NE(rb, std::string::npos);
  const std::string rejected = j.substr(rb, j.find('}', rb) - rb);
  std::smatch m;
  for (auto it = rejected.cbegin(); std::regex_search(it, rejected.cend(), m, std::regex(": ([0-9]+)"));
       it = m[0].second)
    outcomes += std::stod(m[1]);
  EXPECT_EQ(outcomes, frames);

  const double land = value(j, "\"over_textured_land\"", "frames");
  EXPECT_GE(land, 1000.0);  // most of the survey
  EXPECT_GE(value(j, "\"over_textured_land\"", "availability"), 0.80);
  EXPECT_GE(value(j, "\"featureless\"", "frames"), 100.0);  // the lake, forest and cloud are flown over
  EXPECT_EQ(value(j, "\"featureless\"", "accepted"), 0.0);
  EXPECT_LE(value(j, "\"fix_error\"", "sigma_h_m"), 3.0);
  const double nees2 = value(j, "\"fix_error\"", "mean_nees2");
  EXPECT_GE(nees2, 1.0);
  EXPECT_LE(nees2, 3.0);
  // Wrong fixes (over 30 m or 5 sigma off) at most 0.5 % of those scored.
  EXPECT_LE(value(j, "\"fix_error\"", "wrong"), 0.005 * value(j, "\"fix_error\"", "fixes"));
  // Fixes above the band, up to the camera's 1500 m, counted apart (seed 1:
  // 49, one of them wrong, 9.5 m off, at 912 s: docs/vision.md, Limits).
  EXPECT_GE(value(j, "\"outside_band\"", "fixes"), 30.0);
  EXPECT_LE(value(j, "\"outside_band\"", "wrong"), 2.0);
  EXPECT_GE(value(j, "\"filter\"", "fused"), 1000.0);
  EXPECT_LE(value(j, "\"aiding\"", "drms_m"), 5.0);  // mag + vision over the hour after the GNSS loss
  // The filter's consistency with the fixes fused: its ANEES over the 9
  // position, velocity and attitude errors (9 when consistent). Fusing the
  // fixes as independent gave 77.7: their share of the reference's
  // georeferencing error (session::fusedFixCovariance) brings it to 12.8.
  EXPECT_LE(value(j, "\"aiding\"", "nees_mean"), 20.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace magvis
