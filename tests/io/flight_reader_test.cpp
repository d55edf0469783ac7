// The magvis-flight reader (io/flight_reader.hpp) on files made here: a file
// written by FlightFileWriter (session/flight_writers.hpp) streams back to
// the same samples, scenario and map, read two rows at a time; the streams
// are interleaved in time with the canonical tie order (sample/sample.hpp);
// files that are not magvis-flight, or miss a stream, or hold one of the
// wrong shape, or a time that is not one, are refused naming the file, the
// dataset and the row. Also the position fixes' has_height dataset: round
// trip, old files without it, and its refusals.
#include "magvis/io/flight_reader.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include "magvis/config/scenario_file.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/session/flight_writers.hpp"
#include "magvis/sim/calibration_flight.hpp"

namespace magvis::io {
namespace {

using session::FlightFileWriter;

/// Everything a FlightReader gives, gathered (the tests' files are small).
struct Collected {
  std::string path;
  std::vector<ImuSample> imu;
  std::vector<ScalarMagSample> scalar_mag;
  std::vector<VectorMagSample> vector_mag;
  std::vector<BaroSample> baro;
  std::vector<PositionFix> fixes;
  std::vector<TruthSample> truth;
  sim::Scenario scenario;
  std::optional<mag::Map> map;
  std::vector<SampleKey> order;  ///< the key of every item, as they came
};

Result<Collected> readFlight(const std::string& p, std::size_t chunk_rows = 2) {
  auto r = FlightReader::open(p, chunk_rows);
  if (!r) return r.error();
  Collected c;
  c.path = (*r)->header().path;
  c.map = (*r)->header().map;
  auto sc = config::parseScenario((*r)->header().scenario_yaml, p + " /scenario");
  if (!sc) return sc.error();
  c.scenario = *sc;
  for (;;) {
    auto n = (*r)->next();
    if (!n) return n.error();
    if (!*n) break;
    const FlightItem& item = **n;
    c.order.push_back(keyOf(item));
    if (const auto* t = std::get_if<TruthSample>(&item)) {
      c.truth.push_back(*t);
      continue;
    }
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, ImuSample>) c.imu.push_back(x);
          if constexpr (std::is_same_v<T, ScalarMagSample>) c.scalar_mag.push_back(x);
          if constexpr (std::is_same_v<T, VectorMagSample>) c.vector_mag.push_back(x);
          if constexpr (std::is_same_v<T, BaroSample>) c.baro.push_back(x);
          if constexpr (std::is_same_v<T, PositionFix>) c.fixes.push_back(x);
        },
        std::get<Sample>(item));
  }
  return c;
}

namespace fs = std::filesystem;

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

class FlightReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("magvis_flight_reader_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

/// A scenario that parses (one plan item), recognisable by its name and seed.
sim::Scenario scenario() {
  sim::Scenario s;
  s.name = "reader-test";
  s.seed = 77;
  sim::PlanItem w;
  w.to.north_m = 4000.0;
  s.trajectory.items.push_back(w);
  return s;
}

/// A 3 × 4 map with a mask.
mag::Map smallMap() {
  mag::MapGrid g;
  g.ny = 3;
  g.nx = 4;
  g.lat0_rad = 0.68;
  g.lon0_rad = -1.66;
  g.dlat_rad = 1e-5;
  g.dlon_rad = 2e-5;
  g.alt_m = 350.0;
  for (int i = 0; i < 12; ++i) g.values_nT.push_back(10.0 * i - 33.25);
  g.mask.assign(12, 1);
  g.mask[5] = 0;
  auto m = mag::Map::create(std::move(g));
  EXPECT_TRUE(m) << m.error().message;
  return *m;
}

Time ms(std::int64_t v) { return milliseconds(v); }

PositionFix fixAt(std::int64_t t_ms, double lat, bool has_height) {
  PositionFix f;
  f.t = ms(t_ms);
  f.available = ms(t_ms + 300);
  f.lat_rad = lat;
  f.lon_rad = -1.6601;
  f.h_m = 402.5;
  f.cov_ned_m2 = Vec3(4.0, 5.0, 9.0).asDiagonal();
  f.has_height = has_height;
  return f;
}

/// Writes a flight of known samples through the FlightFileWriter's sink calls.
void writeFlight(const std::string& p) {
  const sim::Scenario s = scenario();
  auto terrain = std::make_shared<const sim::TerrainMap>(sim::RouteFrame::at(geo::Lla{0.68, -1.66, 0.0}), 0.0, 0.0,
                                                         500.0, 500.0, sim::TerrainOptions{100.0});
  sim::SimulationWorld w{sim::Route{},
                         mag::MainField::dipoleFallback(),
                         nullptr,
                         terrain,
                         sim::AircraftFieldModel{},
                         sim::exampleTlCoefficients(),
                         "test map",
                         nullptr,
                         nullptr};
  auto writer = FlightFileWriter::create(p, s, w, smallMap());
  ASSERT_TRUE(writer) << writer.error().message;
  FlightFileWriter& f = **writer;
  for (int i = 1; i <= 3; ++i)
    f.imu(ImuSample{ms(10 * i), ms(10), Vec3(1e-4 * i, -2e-4, 3e-4), Vec3(0.01, 0.02 * i, -0.0981)});
  TruthSample t;
  t.t = ms(20);
  t.lat_rad = 0.68001;
  t.lon_rad = -1.66002;
  t.h_m = 401.0;
  t.v_eb_n = Vec3(60.0, -1.0, 0.5);
  t.q_n_b = Quat(0.9, 0.1, -0.2, 0.3).normalized();
  t.f_ib_b = Vec3(0.1, 0.2, -9.8);
  t.w_ib_b = Vec3(1e-3, -2e-3, 3e-3);
  f.truth(t, Vec3(0.1, 0.2, 0.3), ins::NavState{}, 2);
  f.scalarMag(ScalarMagSample{ms(20), 51234.5, 1}, sim::ScalarMagTerms{});
  f.vectorMag(VectorMagSample{ms(20), Vec3(20000.0, -1500.0, 45000.0), 1}, Vec3::Zero(), Vec3::Zero());
  f.baro(BaroSample{ms(20), 399.25}, 401.0, -1.75);
  f.fix(fixAt(10, 0.68003, true));
  f.fix(fixAt(20, 0.68004, false));
  f.fix(fixAt(30, 0.68005, true));
  ASSERT_TRUE(f.finish());
}

TEST_F(FlightReaderTest, AWrittenFlightReadsBackToTheSameSamples) {
  const std::string p = path("flight.h5");
  writeFlight(p);
  if (HasFatalFailure()) return;
  auto r = readFlight(p);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->path, p);
  ASSERT_EQ(r->imu.size(), 3u);
  for (int i = 1; i <= 3; ++i) {
    const ImuSample& m = r->imu[static_cast<std::size_t>(i - 1)];
    EXPECT_EQ(m.t, ms(10 * i));  // ns-exact through double seconds
    EXPECT_EQ(m.dt, ms(10));
    EXPECT_EQ(m.dtheta_b, Vec3(1e-4 * i, -2e-4, 3e-4));
    EXPECT_EQ(m.dv_b, Vec3(0.01, 0.02 * i, -0.0981));
  }
  ASSERT_EQ(r->scalar_mag.size(), 1u);
  EXPECT_EQ(r->scalar_mag[0].t, ms(20));
  EXPECT_EQ(r->scalar_mag[0].value_nT, 51234.5);
  ASSERT_EQ(r->vector_mag.size(), 1u);
  EXPECT_EQ(r->vector_mag[0].B_b_nT, Vec3(20000.0, -1500.0, 45000.0));
  ASSERT_EQ(r->baro.size(), 1u);
  EXPECT_EQ(r->baro[0].alt_m, 399.25);
  ASSERT_EQ(r->fixes.size(), 3u);
  const PositionFix& f = r->fixes[1];
  EXPECT_EQ(f.t, ms(20));
  EXPECT_EQ(f.available, ms(320));
  EXPECT_EQ(f.lat_rad, 0.68004);
  EXPECT_EQ(f.lon_rad, -1.6601);
  EXPECT_EQ(f.h_m, 402.5);
  EXPECT_EQ(f.cov_ned_m2, Mat3(Vec3(4.0, 5.0, 9.0).asDiagonal()));
  ASSERT_EQ(r->truth.size(), 1u);
  const TruthSample& t = r->truth[0];
  EXPECT_EQ(t.t, ms(20));
  EXPECT_EQ(t.lat_rad, 0.68001);
  EXPECT_EQ(t.h_m, 401.0);
  EXPECT_EQ(t.v_eb_n, Vec3(60.0, -1.0, 0.5));
  EXPECT_EQ(t.q_n_b.coeffs(), Quat(0.9, 0.1, -0.2, 0.3).normalized().coeffs());
  EXPECT_EQ(t.f_ib_b, Vec3(0.1, 0.2, -9.8));
  EXPECT_EQ(t.w_ib_b, Vec3(1e-3, -2e-3, 3e-3));
  EXPECT_EQ(r->scenario.name, "reader-test");
  EXPECT_EQ(r->scenario.seed, 77u);
  EXPECT_EQ(config::scenarioToYaml(r->scenario), config::scenarioToYaml(scenario()));
  ASSERT_TRUE(r->map.has_value());
  const mag::MapGrid& g = r->map->grid();
  const mag::Map expected_map = smallMap();
  const mag::MapGrid& e = expected_map.grid();
  EXPECT_EQ(g.ny, 3);
  EXPECT_EQ(g.nx, 4);
  EXPECT_EQ(g.values_nT, e.values_nT);
  EXPECT_EQ(g.mask, e.mask);
  EXPECT_EQ(g.alt_m, 350.0);
  // Through degrees and back: a few ulp.
  EXPECT_NEAR(g.lat0_rad, e.lat0_rad, 1e-15);
  EXPECT_NEAR(g.dlon_rad, e.dlon_rad, 1e-15);
}

TEST_F(FlightReaderTest, HasHeightOfEveryFixRoundTrips) {
  const std::string p = path("flight.h5");
  writeFlight(p);
  if (HasFatalFailure()) return;
  auto r = readFlight(p);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->fixes.size(), 3u);
  EXPECT_TRUE(r->fixes[0].has_height);
  EXPECT_FALSE(r->fixes[1].has_height);
  EXPECT_TRUE(r->fixes[2].has_height);
  auto file = H5File::open(p);
  ASSERT_TRUE(file);
  auto col = file->read("/position_fix_has_height");
  ASSERT_TRUE(col);
  EXPECT_EQ(col->dims, (std::vector<std::size_t>{3, 1}));
  EXPECT_EQ(col->data, (std::vector<double>{1.0, 0.0, 1.0}));
  auto names = file->readStringAttribute("/position_fix_has_height", "columns");
  ASSERT_TRUE(names);
  EXPECT_EQ(*names, "has_height");
}

TEST_F(FlightReaderTest, TheHeaderHoldsTheFirstAndLastRowsAndTheHighestTruth) {
  const std::string p = path("flight.h5");
  writeFlight(p);
  if (HasFatalFailure()) return;
  auto h = readFlightHeader(p);
  ASSERT_TRUE(h) << h.error().message;
  EXPECT_EQ(h->imu_rows, 3u);
  EXPECT_EQ(h->fix_rows, 3u);
  EXPECT_EQ(h->truth_rows, 1u);
  ASSERT_TRUE(h->first_imu && h->last_imu && h->first_truth && h->last_truth);
  EXPECT_EQ(h->first_imu->t, ms(10));
  EXPECT_EQ(h->last_imu->t, ms(30));
  EXPECT_EQ(h->first_truth->t, ms(20));
  EXPECT_EQ(h->max_truth_h_m, 401.0);
  EXPECT_EQ(config::parseScenario(h->scenario_yaml, "x")->name, "reader-test");
}

// --- the canonical order ------------------------------------------------------

/// Writes the streams given (rows of t_s first) in a file the reader takes.
void writeStreams(const std::string& p, const std::vector<std::vector<double>>& imu,
                  const std::vector<std::vector<double>>& truth, const std::vector<std::vector<double>>& baro,
                  const std::vector<std::vector<double>>& scalar, const std::vector<std::vector<double>>& vector,
                  const std::vector<std::vector<double>>& fix) {
  auto f = H5File::open(p, H5File::Mode::kTruncate);
  ASSERT_TRUE(f);
  ASSERT_TRUE(f->writeStringAttribute("/", "format", "magvis-flight"));
  ASSERT_TRUE(f->writeString("/scenario", config::scenarioToYaml(scenario())));
  auto put = [&](const char* name, const std::vector<std::vector<double>>& rows, std::size_t cols) {
    std::vector<double> v;
    for (const auto& r : rows) {
      std::vector<double> row(cols, 0.0);
      std::copy(r.begin(), r.end(), row.begin());
      v.insert(v.end(), row.begin(), row.end());
    }
    ASSERT_TRUE(f->write(name, H5Array{{rows.size(), cols}, v})) << name;
  };
  put("/imu", imu, 8);
  if (!truth.empty()) put("/truth", truth, 21);
  put("/baro", baro, 2);
  put("/scalar_mag", scalar, 2);
  put("/vector_mag", vector, 4);
  put("/position_fix", fix, 8);
}

TEST_F(FlightReaderTest, InterleavesByTimeWithTheCanonicalTieOrder) {
  const std::string p = path("order.h5");
  // IMU at 10, 20, 30 ms (dt 10 ms); everything else at 20 ms, a second
  // scalar at 25 ms, a fix before the first IMU sample and one at 20 ms.
  writeStreams(p, {{0.01, 0.01}, {0.02, 0.01}, {0.03, 0.01}}, {{0.02, 0.68, -1.66, 400.0, 0, 0, 0, 1.0}}, {{0.02, 1.0}},
               {{0.02, 1.0}, {0.025, 2.0}}, {{0.02}}, {{0.005, 0.305, 0.68}, {0.02, 0.32, 0.68}});
  if (HasFatalFailure()) return;
  for (std::size_t chunk : {1, 2, 4096}) {
    auto r = readFlight(p, chunk);
    ASSERT_TRUE(r) << r.error().message;
    const std::vector<std::pair<std::int64_t, std::uint8_t>> expected{
        {5, canonicalRank<PositionFix>()},      {10, canonicalRank<ImuSample>()},
        {20, canonicalRank<ImuSample>()},       {20, canonicalRank<TruthSample>()},
        {20, canonicalRank<BaroSample>()},      {20, canonicalRank<ScalarMagSample>()},
        {20, canonicalRank<VectorMagSample>()}, {20, canonicalRank<PositionFix>()},
        {25, canonicalRank<ScalarMagSample>()}, {30, canonicalRank<ImuSample>()}};
    ASSERT_EQ(r->order.size(), expected.size()) << "chunk " << chunk;
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(r->order[i].t, ms(expected[i].first)) << "item " << i << ", chunk " << chunk;
      EXPECT_EQ(r->order[i].rank, expected[i].second) << "item " << i << ", chunk " << chunk;
    }
  }
}

TEST_F(FlightReaderTest, RowsOutOfOrderArePassedOnAsTheyAreNotSorted) {
  const std::string p = path("reversed.h5");
  writeStreams(p, {{0.03, 0.01}, {0.01, 0.01}, {0.02, 0.01}}, {}, {}, {}, {}, {});
  if (HasFatalFailure()) return;
  auto r = readFlight(p);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->imu.size(), 3u);
  EXPECT_EQ(r->imu[0].t, ms(30));
  EXPECT_EQ(r->imu[1].t, ms(10));
  EXPECT_EQ(r->imu[2].t, ms(20));
}

TEST_F(FlightReaderTest, RefusesATimeThatIsNotOneNamingTheDatasetAndRow) {
  const std::string p = path("nan.h5");
  writeStreams(p, {{0.01, 0.01}, {0.02, 0.01}, {std::nan(""), 0.01}, {0.04, 0.01}}, {}, {}, {}, {}, {});
  if (HasFatalFailure()) return;
  auto fr = FlightReader::open(p, 2);
  ASSERT_TRUE(fr) << fr.error().message;
  // The samples before the bad row come out, then the error.
  std::size_t items = 0;
  std::string error;
  for (;;) {
    auto n = (*fr)->next();
    if (!n) {
      error = n.error().message;
      break;
    }
    if (!*n) break;
    ++items;
  }
  EXPECT_EQ(items, 2u);
  EXPECT_TRUE(contains(error, p + ": dataset '/imu' row 2: t_s = nan is not a time")) << error;
  // The barometer's 1e30 s: refused as its head row is read at open.
  const std::string q = path("huge.h5");
  writeStreams(q, {{0.01, 0.01}}, {}, {{1e30, 1.0}}, {}, {}, {});
  if (HasFatalFailure()) return;
  auto b = FlightReader::open(q);
  ASSERT_FALSE(b);
  EXPECT_TRUE(contains(b.error().message, q + ": dataset '/baro' row 0: t_s = 1e+30 is not a time"))
      << b.error().message;
}

// GIVEN an IMU row whose dt_s is not an interval, or whose interval
// (t_s - dt_s .. t_s) starts more than half an interval before the end of the
// row before it (10 ns after it, with dt_s 10 ms) THEN the reader refuses it
// naming the file, the dataset, the row and the values; a duplicated row and
// a row out of order are passed on for the engine to count, as before.
TEST_F(FlightReaderTest, RefusesAnImuRowThatIsNotAnIntervalAfterThePrevious) {
  const auto errorOf = [&](const std::string& name, const std::vector<std::vector<double>>& imu) {
    const std::string p = path(name);
    writeStreams(p, imu, {}, {}, {}, {}, {});
    auto r = readFlight(p);
    return r ? std::string() : r.error().message;
  };
  std::string e = errorOf("zero_dt.h5", {{0.01, 0.01}, {0.02, 0.0}, {0.03, 0.01}});
  EXPECT_TRUE(contains(e, path("zero_dt.h5") + ": dataset '/imu' row 1: dt_s = 0 s is not an interval (> 0)")) << e;
  e = errorOf("overlap.h5", {{0.01, 0.01}, {0.01000001, 0.01}, {0.02, 0.01}, {0.03, 0.01}});
  EXPECT_TRUE(contains(e, path("overlap.h5") +
                              ": dataset '/imu' row 1: t_s = 0.01000001 s is 1e-08 s after row 0 (t_s = 0.01 s) but "
                              "dt_s = 0.01 s: the intervals overlap"))
      << e;
  EXPECT_EQ(errorOf("dup.h5", {{0.01, 0.01}, {0.01, 0.01}, {0.02, 0.01}}), "");
  EXPECT_EQ(errorOf("swap.h5", {{0.01, 0.01}, {0.03, 0.01}, {0.02, 0.01}, {0.04, 0.01}}), "");
  // Jitter within half an interval is data, not an error.
  EXPECT_EQ(errorOf("jitter.h5", {{0.01, 0.01}, {0.0196, 0.01}, {0.03, 0.01}}), "");
}

// --- refusals ----------------------------------------------------------------

struct Streams {
  bool format = true;
  std::vector<std::size_t> imu{2, 8}, scalar{1, 2}, vector{1, 4}, baro{1, 2}, fix{2, 8};
  bool has_fix = true;
};

void writeRaw(const std::string& p, const Streams& s) {
  auto f = H5File::open(p, H5File::Mode::kTruncate);
  ASSERT_TRUE(f);
  if (s.format) {
    ASSERT_TRUE(f->writeStringAttribute("/", "format", "magvis-flight"));
  }
  ASSERT_TRUE(f->writeString("/scenario", config::scenarioToYaml(scenario())));
  auto put = [&](const char* name, const std::vector<std::size_t>& dims) {
    std::size_t n = 1;
    for (std::size_t d : dims) n *= d;
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = 0.01 * static_cast<double>(i);
    ASSERT_TRUE(f->write(name, H5Array{dims, v})) << name;
  };
  put("/imu", s.imu);
  put("/scalar_mag", s.scalar);
  put("/vector_mag", s.vector);
  put("/baro", s.baro);
  if (s.has_fix) put("/position_fix", s.fix);
}

TEST_F(FlightReaderTest, AHandMadeMinimalFileReads) {
  const std::string p = path("raw.h5");
  writeRaw(p, Streams{});
  auto r = readFlight(p);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->imu.size(), 2u);
  EXPECT_EQ(r->imu[1].t, ms(80));  // row 1 starts at value 0.08 s
  EXPECT_EQ(r->fixes.size(), 2u);
  EXPECT_TRUE(r->truth.empty());
  EXPECT_FALSE(r->map.has_value());
}

// Found by fuzz_flight_h5: a /map/mask value was converted to uint8 as it was
// (undefined for 1.9e214; 300 read as 44, a valid cell); a value other than
// 0 or 1 is refused naming the file, the dataset, the value's row, column and value.
TEST_F(FlightReaderTest, RefusesAMapMaskValueOtherThanZeroOrOne) {
  const std::string p = path("mask.h5");
  for (const double bad : {300.0, -1.0, 0.5, 1.9e214}) {
    {
      auto f = H5File::open(p, H5File::Mode::kTruncate);
      ASSERT_TRUE(f) << f.error().message;
      std::vector<double> values(12, 5.0), mask(12, 1.0);
      mask[7] = bad;
      ASSERT_TRUE(f->write("/map/map", H5Array{{3, 4}, values}));
      ASSERT_TRUE(f->write("/map/xx", H5Array{{4}, {-95.0, -94.9, -94.8, -94.7}}));
      ASSERT_TRUE(f->write("/map/yy", H5Array{{3}, {39.0, 39.1, 39.2}}));
      ASSERT_TRUE(f->write("/map/alt", H5Array{{}, {300.0}}));
      ASSERT_TRUE(f->write("/map/mask", H5Array{{3, 4}, mask}));
    }
    auto m = readFlightMap(p);
    ASSERT_FALSE(m) << bad;
    const std::string& e = m.error().message;
    EXPECT_NE(e.find(p), std::string::npos) << e;
    EXPECT_NE(e.find("mask"), std::string::npos) << e;
    EXPECT_NE(e.find("row 1, column 3 is "), std::string::npos) << e;  // value 7 of a 3 x 4 mask
    EXPECT_NE(e.find("a mask holds 0 (masked) or 1 (valid)"), std::string::npos) << e;
  }
}

TEST_F(FlightReaderTest, RefusesAFileThatIsNotAMagvisFlight) {
  const std::string p = path("other.h5");
  Streams s;
  s.format = false;
  writeRaw(p, s);
  auto r = readFlight(p);
  ASSERT_FALSE(r);
  EXPECT_TRUE(contains(r.error().message, p)) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "not a magvis-flight file (root attribute 'format' is absent)"))
      << r.error().message;
  auto missing = readFlight(path("does_not_exist.h5"));
  ASSERT_FALSE(missing);
  EXPECT_TRUE(contains(missing.error().message, path("does_not_exist.h5"))) << missing.error().message;
}

TEST_F(FlightReaderTest, RefusesAMissingStreamNamingFileAndDataset) {
  const std::string p = path("nofix.h5");
  Streams s;
  s.has_fix = false;
  writeRaw(p, s);
  auto r = readFlight(p);
  ASSERT_FALSE(r);
  EXPECT_TRUE(contains(r.error().message, p + ": dataset '/position_fix' not found")) << r.error().message;
}

TEST_F(FlightReaderTest, RefusesAnIllShapedStreamNamingFileAndDataset) {
  const std::string p = path("narrow.h5");
  Streams s;
  s.imu = {2, 5};  // 5 of the 8 columns
  writeRaw(p, s);
  auto r = readFlight(p);
  ASSERT_FALSE(r);
  EXPECT_TRUE(contains(r.error().message, p + ": dataset '/imu' is not a magvis-flight stream of at least 8 columns"))
      << r.error().message;
  const std::string q = path("flat.h5");
  Streams t;
  t.baro = {4};  // 1-D
  writeRaw(q, t);
  auto r2 = readFlight(q);
  ASSERT_FALSE(r2);
  EXPECT_TRUE(contains(r2.error().message, q + ": dataset '/baro' is not a magvis-flight stream"))
      << r2.error().message;
}

// --- has_height: old files and refusals --------------------------------------

TEST_F(FlightReaderTest, AFileWithoutHasHeightHasTheHeightInEveryFix) {
  const std::string p = path("old.h5");
  writeRaw(p, Streams{});
  auto r = readFlight(p);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->fixes.size(), 2u);
  EXPECT_TRUE(r->fixes[0].has_height);
  EXPECT_TRUE(r->fixes[1].has_height);
}

std::string hasHeightError(const std::string& p, const H5Array& a) {
  writeRaw(p, Streams{});  // two fixes
  {
    auto f = H5File::open(p, H5File::Mode::kReadWrite);
    EXPECT_TRUE(f);
    EXPECT_TRUE(f->write("/position_fix_has_height", a));
  }
  auto r = readFlight(p);
  EXPECT_FALSE(r);
  return r ? std::string() : r.error().message;
}

TEST_F(FlightReaderTest, RefusesAHasHeightOfTheWrongLengthShapeOrValue) {
  const std::string p = path("hh.h5");
  const std::string where = p + ": dataset '/position_fix_has_height'";
  std::string e = hasHeightError(p, H5Array{{3, 1}, {1.0, 0.0, 1.0}});
  EXPECT_TRUE(contains(e, where + " has 3 rows, /position_fix has 2")) << e;
  e = hasHeightError(p, H5Array{{2, 2}, {1.0, 0.0, 1.0, 0.0}});
  EXPECT_TRUE(contains(e, where + " has 2 columns; it must be one column")) << e;
  e = hasHeightError(p, H5Array{{2, 1}, {1.0, 2.0}});
  EXPECT_TRUE(contains(e, where + " row 1 is 2, not 0 or 1")) << e;
  e = hasHeightError(p, H5Array{{2}, {0.5, 1.0}});
  EXPECT_TRUE(contains(e, where + " row 0 is 0.5, not 0 or 1")) << e;
  // A 1-D dataset of 0/1 of the right length is accepted.
  writeRaw(p, Streams{});
  {
    auto f = H5File::open(p, H5File::Mode::kReadWrite);
    ASSERT_TRUE(f);
    ASSERT_TRUE(f->write("/position_fix_has_height", H5Array{{2}, {0.0, 1.0}}));
  }
  auto r = readFlight(p);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->fixes.size(), 2u);
  EXPECT_FALSE(r->fixes[0].has_height);
  EXPECT_TRUE(r->fixes[1].has_height);
}

}  // namespace
}  // namespace magvis::io

namespace magvis::io {
namespace {

// GIVEN a map with a per-cell 1σ (a survey's grid)
// WHEN a magvis-flight file carries it (/map) and it is read back
// THEN the 1σ comes back with it, cell for cell (the filter's map error model reads it).
TEST_F(FlightReaderTest, TheMapsSigmaRoundTrips) {
  mag::MapGrid g = smallMap().grid();
  for (int i = 0; i < 12; ++i) g.sigma_nT.push_back(0.25 + 0.01 * i);
  auto m = mag::Map::create(std::move(g));
  ASSERT_TRUE(m) << m.error().message;
  const std::string p = path("sigma.h5");
  {
    auto f = H5File::open(p, H5File::Mode::kTruncate);
    ASSERT_TRUE(f) << f.error().message;
    ASSERT_TRUE(writeFlightMap(*f, *m, "test"));
  }
  auto back = readFlightMap(p);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_TRUE(back->hasSigma());
  EXPECT_EQ(back->grid().sigma_nT, m->grid().sigma_nT);
}

// The base station record: readings back in order with their median as the
// datum and their median spacing; the variation interpolated between
// readings, the end readings held for one period beyond the ends, nothing
// farther or across a long gap; a file without one has none.
TEST_F(FlightReaderTest, ABaseStationRecordReadsAndInterpolates) {
  const std::string p = path("base.h5");
  {
    auto f = H5File::open(p, H5File::Mode::kTruncate);
    ASSERT_TRUE(f) << f.error().message;
    ASSERT_TRUE(f->write(kBaseStation, H5Array{{5, 3},
                                               {0.0, 100.0, 0.0, 1.0, 102.0, 0.0, 2.0, 101.0, 0.0,  //
                                                3.0, 104.0, 0.0, 20.0, 110.0, 0.0}}));
  }
  auto r = readBaseStation(p);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_TRUE(*r);
  const BaseStationRecord& b = **r;
  EXPECT_EQ(b.t_s.size(), 5u);
  EXPECT_EQ(b.datum_nT, 102.0);
  EXPECT_EQ(b.period_s, 1.0);
  EXPECT_NEAR(*baseStationVariation(b, 0.5, 10.0), 101.0 - 102.0, 1e-12);
  EXPECT_NEAR(*baseStationVariation(b, 2.25, 10.0), 101.75 - 102.0, 1e-12);
  EXPECT_NEAR(*baseStationVariation(b, -0.9, 10.0), -2.0, 1e-12);  // held: 0.9 s before the first reading
  EXPECT_FALSE(baseStationVariation(b, -1.1, 10.0));
  EXPECT_FALSE(baseStationVariation(b, 10.0, 10.0));  // inside the 17 s gap
  EXPECT_NEAR(*baseStationVariation(b, 10.0, 20.0), 104.0 + 7.0 / 17.0 * 6.0 - 102.0, 1e-12);
  EXPECT_NEAR(*baseStationVariation(b, 20.5, 20.0), 8.0, 1e-12);
  EXPECT_FALSE(baseStationVariation(b, std::nan(""), 10.0));

  const std::string none = path("none.h5");
  { ASSERT_TRUE(H5File::open(none, H5File::Mode::kTruncate)); }
  auto n = readBaseStation(none);
  ASSERT_TRUE(n) << n.error().message;
  EXPECT_FALSE(*n);
}

TEST_F(FlightReaderTest, RefusesABaseStationRecordNamingFileRowAndColumn) {
  struct Bad {
    H5Array a;
    const char* says;
  };
  const Bad cases[] = {
      {H5Array{{2, 2}, {0.0, 1.0, 0.0, std::nan("")}}, "row 1, value_nT = nan: not finite"},
      {H5Array{{2, 2}, {0.0, 1.0, HUGE_VAL, 2.0}}, "row 1, t_s = inf: not finite"},
      {H5Array{{3, 2}, {0.0, 1.0, 1.0, 2.0, 1.0, 3.0}}, "row 2, t_s = 1.000000 is not after the row before"},
      {H5Array{{1, 2}, {0.0, 1.0}}, "1 reading(s); at least 2"},
      {H5Array{{4}, {0.0, 1.0, 2.0, 3.0}}, "expected rows of t_s, value_nT"},
  };
  int k = 0;
  for (const Bad& c : cases) {
    const std::string p = path("bad" + std::to_string(k++) + ".h5");
    {
      auto f = H5File::open(p, H5File::Mode::kTruncate);
      ASSERT_TRUE(f);
      ASSERT_TRUE(f->write(kBaseStation, c.a));
    }
    auto r = readBaseStation(p);
    ASSERT_FALSE(r) << c.says;
    EXPECT_NE(r.error().message.find(p + ": /base_station"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(c.says), std::string::npos) << r.error().message;
  }
}

}  // namespace
}  // namespace magvis::io
