// Survey lines in flat flight files (io/survey_file.hpp) and the map maker
// behind `magvis map grid` (session::gridMapFile).
#include "magvis/io/survey_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "magvis/core/constants.hpp"
#include "magvis/io/flat_table.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/session/map_tools.hpp"
#include "support/survey.hpp"

namespace magvis::io {
namespace {

namespace c = magvis::constants;

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("magvis_survey_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(SurveyFile, RoundTripsThroughHdf5) {
  mag::SurveyData d;
  for (int i = 0; i < 5; ++i) {
    d.line.push_back(1001.0 + (i / 3));
    d.lat_rad.push_back((39.0 + 1e-3 * i) * c::kDegToRad);
    d.lon_rad.push_back((-95.5 + 2e-3 * i) * c::kDegToRad);
    d.alt_m.push_back(300.0 + i);
    d.value_nT.push_back(12.5 * i - 3.0);
    d.t_s.push_back(0.1 * i);
  }
  const std::string p = tmp("rt.h5");
  ASSERT_TRUE(writeSurvey(p, d));
  auto r = readSurvey(p);
  std::filesystem::remove(p);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->rows, 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(r->data.line[i], d.line[i]);
    EXPECT_NEAR(r->data.lat_rad[i], d.lat_rad[i], 1e-15);
    EXPECT_NEAR(r->data.lon_rad[i], d.lon_rad[i], 1e-15);
    EXPECT_EQ(r->data.alt_m[i], d.alt_m[i]);
    EXPECT_EQ(r->data.value_nT[i], d.value_nT[i]);
    EXPECT_EQ(r->data.t_s[i], d.t_s[i]);
  }
}

void writeCsv(const std::string& p, const std::string& body) { std::ofstream(p) << body; }

TEST(SurveyFile, ErrorsNameTheFileTheColumnAndTheRow) {
  const std::string p = tmp("bad.csv");
  writeCsv(p, "line,lat,lon,alt\n1001,39,-95,300\n");
  auto r = readSurvey(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no column 'mag_1_igrf'"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("--field"), std::string::npos) << r.error().message;

  writeCsv(p, "line,lat,lon,alt,mag_1_igrf\n1001,39,-95,300,1\n1001,39.001,-95,300,NaN\n1001,39.002,-95,300,3\n");
  r = readSurvey(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("row 1: column 'mag_1_igrf' = nan"), std::string::npos) << r.error().message;
  SurveyReadOptions o;
  o.drop_missing = true;
  r = readSurvey(p, o);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->rows, 3u);
  EXPECT_EQ(r->dropped, 1u);
  EXPECT_EQ(r->data.size(), 2u);
  EXPECT_EQ(r->data.value_nT[1], 3.0);

  writeCsv(p, "line,lat,lon,alt,mag\n1001,91,-95,300,1\n");
  o.field = "mag";
  r = readSurvey(p, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("row 0: column 'lat' = 91 deg: outside -90 .. 90 deg"), std::string::npos)
      << r.error().message;
  std::filesystem::remove(p);
}

// GIVEN a survey file of a 6 km area (lines 400 m, ties 4 km, 3 nT line offsets)
// WHEN `magvis map grid` makes a 100 m map of it (session::gridMapFile)
// THEN the map file holds the values and the 1σ, and matches the field to < 1 nT RMS about its mean.
TEST(SurveyFile, GridMapFileWritesTheMapWithItsSigma) {
  const mag::Map truth = test::surveyTruth(6000.0, 25.0, 4);
  test::SurveyPlan plan;
  plan.line_offset_nT = 3.0;
  plan.noise_nT = 0.1;
  const test::Survey s = test::flySurvey(truth, plan, 9);
  const std::string in = tmp("lines.h5"), out = tmp("map.h5");
  ASSERT_TRUE(writeSurvey(in, s.data));
  session::GridRequest r;
  r.in = in;
  r.out = out;
  auto t = session::gridMapFile(r);
  ASSERT_TRUE(t) << t.error().message;
  std::printf("%s", t->c_str());
  EXPECT_NE(t->find("levelling"), std::string::npos);
  auto m = readMap(out);
  std::filesystem::remove(in);
  std::filesystem::remove(out);
  ASSERT_TRUE(m) << m.error().message;
  ASSERT_TRUE(m->hasSigma());
  const mag::MapGrid& g = m->grid();
  EXPECT_NEAR(g.alt_m, 300.0, 1e-9);
  EXPECT_NEAR(m->dxMetres(), 100.0, 0.5);  // adjusted to fit the extent in whole cells
  EXPECT_NEAR(m->dyMetres(), 100.0, 0.5);
  std::vector<double> e;
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j)
      if (m->cellValid(i, j)) {
        const mag::MapSample f = truth.at(g.lat0_rad + i * g.dlat_rad, g.lon0_rad + j * g.dlon_rad);
        if (f.valid) e.push_back(g.values_nT[static_cast<std::size_t>(i * g.nx + j)] - f.value_nT);
      }
  ASSERT_GT(e.size(), 3000u);
  double mean = 0.0, ss = 0.0;
  for (double x : e) mean += x / static_cast<double>(e.size());
  for (double x : e) ss += (x - mean) * (x - mean);
  EXPECT_LT(std::sqrt(ss / static_cast<double>(e.size())), 1.0);
}

}  // namespace
}  // namespace magvis::io
