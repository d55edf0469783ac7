// session/compensation_tools: the Tolles-Lawson fit on a calibration box of a
// flight file and the streaming compensation of the whole flight, as library
// calls, on a seeded calibration box followed (after a 10 s gap) by a
// validation box with one non-finite fluxgate sample; the refusals.
#include "magvis/session/compensation_tools.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "magvis/io/flat_flight.hpp"
#include "magvis/mag/main_field.hpp"
#include "magvis/sim/calibration_flight.hpp"
#include "support/tl_flight.hpp"

namespace magvis::session {

namespace {

namespace fs = std::filesystem;

class CompensationTools : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_);
    const test::TlFlight fl = test::tlFlight();
    const io::FlatColumns& f = fl.columns;
    nc_ = fl.calibration_rows;
    truth_ = f["truth_aircraft"];
    segment_ = "0:" + std::to_string(f.tt[nc_ - 1]);
    ASSERT_TRUE(io::writeFlatColumns(flight_, f).ok());
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  std::string dir_ = (fs::temp_directory_path() / ("magvis_compensation_tools_" + std::to_string(::getpid()))).string();
  std::string flight_ = dir_ + "/flight.h5";
  Eigen::Index nc_ = 0;
  VecX truth_;
  std::string segment_;
};

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

// GIVEN the flight WHEN the coefficients are fitted on the calibration box and
// applied to the whole flight THEN the fit improves the band-passed scalar more
// than 100 times, the coefficient file reads back, and over the validation box
// the estimated aircraft field follows the truth within 1 nT RMS (about its
// mean); the NaN sample is the one NaN output, the gap one restart.
TEST_F(CompensationTools, CalibratesOnTheBoxAndCompensatesTheValidationBox) {
  CalibrationRequest q;
  q.flight = flight_;
  q.out = dir_ + "/coeffs.yaml";
  q.segment = segment_;
  q.created_utc = "2026-01-02T03:04:05Z";
  auto cal = calibrateFlight(q);
  ASSERT_TRUE(cal.ok()) << cal.error().message;
  EXPECT_EQ(cal->file.fit.samples, static_cast<std::size_t>(nc_));
  EXPECT_GT(cal->file.fit.improvement_ratio, 100.0);
  EXPECT_NEAR(cal->file.rate_Hz, 10.0, 1e-9);
  EXPECT_TRUE(contains(text(*cal), "improvement    ")) << text(*cal);
  auto back = config::readTlCoefficients(q.out);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->created_utc, q.created_utc);
  EXPECT_EQ(back->fit.coef, cal->file.fit.coef);

  CompensationRequest c;
  c.flight = flight_;
  c.coeffs = q.out;
  c.out = dir_ + "/out.h5";
  auto comp = compensateFlight(c);
  ASSERT_TRUE(comp.ok()) << comp.error().message;
  EXPECT_EQ(comp->base, "mag_1");
  EXPECT_EQ(comp->series.rejected_non_finite, 1u);
  EXPECT_EQ(comp->series.restarts, 1u);
  EXPECT_EQ(comp->valid, static_cast<std::size_t>(truth_.size() - 1));
  EXPECT_TRUE(std::isnan(comp->series.aircraft_nT[nc_ + 500]));
  EXPECT_TRUE(contains(text(*comp), "rejected       1 non-finite, 0 time reversal")) << text(*comp);

  auto out = io::readFlatColumns(c.out, {"mag_1_tl", "mag_1_c"});
  ASSERT_TRUE(out.ok()) << out.error().message;
  const VecX& e = (*out)["mag_1_tl"];
  double sum = 0.0, sum2 = 0.0;
  int k = 0;
  for (Eigen::Index i = nc_; i < e.size(); ++i) {
    if (!std::isfinite(e[i])) continue;
    const double d = e[i] - truth_[i];
    sum += d;
    sum2 += d * d;
    ++k;
  }
  ASSERT_GT(k, 1000);
  const double mean = sum / k;
  EXPECT_LT(std::sqrt(sum2 / k - mean * mean), 1.0);
}

// Refusals: a malformed segment, one too short for the filter and the terms,
// a missing dataset, a coefficient file of another data rate.
TEST_F(CompensationTools, RefusesWithTheReason) {
  auto seg = parseSegment("0-15");
  ASSERT_FALSE(seg.ok());
  EXPECT_EQ(seg.error().message, "--segment '0-15': expected t0:t1 in seconds of the file's tt");
  auto ok = parseSegment("1.5:20");
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok->first, 1.5);
  EXPECT_EQ(ok->second, 20.0);

  CalibrationRequest q;
  q.flight = flight_;
  q.out = dir_ + "/short.yaml";
  q.segment = "0:15";
  auto short_fit = calibrateFlight(q);
  ASSERT_FALSE(short_fit.ok());
  EXPECT_TRUE(contains(short_fit.error().message,
                       "(segment 0:15): Tolles-Lawson fit: the segment has 151 samples; 18 terms with trim 20 need at "
                       "least 220"))
      << short_fit.error().message;
  EXPECT_FALSE(fs::exists(q.out));
  q.segment = segment_;
  q.scalar = "mag_3_uc";
  auto missing = calibrateFlight(q);
  ASSERT_FALSE(missing.ok());
  EXPECT_TRUE(contains(missing.error().message, "flight.h5: no dataset 'mag_3_uc'")) << missing.error().message;

  q.scalar = "mag_1_uc";
  q.out = dir_ + "/coeffs.yaml";
  auto cal = calibrateFlight(q);
  ASSERT_TRUE(cal.ok()) << cal.error().message;
  config::TlCoefficientFile other = cal->file;
  other.rate_Hz = 20.0;
  const std::string at20 = dir_ + "/coeffs20.yaml";
  ASSERT_TRUE(config::writeTlCoefficients(at20, other).ok());
  auto rate = compensateFlight({flight_, at20, dir_ + "/out.h5", "", ""});
  ASSERT_FALSE(rate.ok());
  EXPECT_TRUE(contains(rate.error().message, "Hz differs from the 20.000000 Hz of " + at20)) << rate.error().message;
}

// GIVEN an output path that is one of the inputs (the flight itself, through
// another name for it too, or the coefficient file) THEN the compensation and
// the fit refuse before writing, and the input is left as it was.
TEST_F(CompensationTools, RefusesToWriteOverItsOwnInput) {
  CalibrationRequest q;
  q.flight = flight_;
  q.out = dir_ + "/coeffs.yaml";
  q.segment = segment_;
  auto cal = calibrateFlight(q);
  ASSERT_TRUE(cal.ok()) << cal.error().message;
  const auto size = fs::file_size(flight_);
  const std::string alias = dir_ + "/./flight.h5";
  fs::create_symlink(flight_, dir_ + "/link.h5");
  for (const std::string& out : {flight_, alias, dir_ + "/link.h5"}) {
    auto r = compensateFlight({flight_, q.out, out, "", ""});
    ASSERT_FALSE(r.ok()) << out;
    EXPECT_TRUE(
        contains(r.error().message, "-o " + out + " is the flight " + flight_ + ": refusing to write over an input"))
        << r.error().message;
  }
  auto c = compensateFlight({flight_, q.out, q.out, "", ""});
  ASSERT_FALSE(c.ok());
  EXPECT_TRUE(contains(c.error().message, "is the coefficient file")) << c.error().message;
  EXPECT_EQ(fs::file_size(flight_), size);
  auto coeffs = config::readTlCoefficients(q.out);
  EXPECT_TRUE(coeffs.ok()) << coeffs.error().message;
  auto flight = io::readFlatColumns(flight_, {"mag_1_uc"});
  EXPECT_TRUE(flight.ok()) << flight.error().message;
  // The fit's output over its flight is refused alike.
  q.out = flight_;
  auto over = calibrateFlight(q);
  ASSERT_FALSE(over.ok());
  EXPECT_TRUE(contains(over.error().message, "is the flight")) << over.error().message;
  EXPECT_EQ(fs::file_size(flight_), size);
}

}  // namespace magvis::session
