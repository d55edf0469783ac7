#include "magvis/config/tl_coefficients.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace magvis::config {

namespace {

TlCoefficientFile sample() {
  TlCoefficientFile c;
  c.created_utc = "2026-12-12T10:00:00Z";
  c.source_file = "flight 1.h5";
  c.segment_start_s = 46000.1;
  c.segment_end_s = 47000.3;
  c.vector_sensor = "flux_b";
  c.scalar_sensor = "mag_4_uc";
  c.use_scalar_as_bt = true;
  c.model.terms = mag::TlTerms{true, 5, 8, false, true};
  c.model.derivative = mag::TlDerivative::kBackward;
  c.rate_Hz = 10.0;
  c.lambda = 0.025;
  c.band = mag::BandOptions{0.1, 0.9, 10.0, 4};
  c.trim = 20;
  c.fit.samples = 10001;
  c.fit.samples_fitted = 9961;
  c.fit.condition_number = 12345.678;
  c.fit.condition_number_excited = 321.5;
  c.fit.residual_std_nT = 0.1;
  c.fit.std_before_nT = 12.0;
  c.fit.std_after_nT = 0.1;
  c.fit.improvement_ratio = 120.0;
  c.fit.coef = VecX::LinSpaced(17, -1.0 / 3.0, 1e5 / 7.0);
  return c;
}

}  // namespace

class TlCoefficientsTest : public ::testing::Test {
 protected:
  std::string path_ = (std::filesystem::temp_directory_path() /
                       ("magvis_tl_coef_test_" + std::to_string(::getpid()) + ".yaml"))
                          .string();
  std::string text() {
    std::ifstream in(path_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  void write(const std::string& t) { std::ofstream(path_) << t; }
  void replace(const std::string& from, const std::string& to) {
    std::string t = text();
    const auto at = t.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    write(t);
  }
  void expectError(const std::string& what) {
    auto r = readTlCoefficients(path_);
    ASSERT_FALSE(r.ok()) << "expected an error about " << what;
    EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
  }
  void TearDown() override { std::remove(path_.c_str()); }
};

TEST_F(TlCoefficientsTest, RoundTripIsExact) {
  const TlCoefficientFile c = sample();
  ASSERT_TRUE(writeTlCoefficients(path_, c).ok());
  auto r = readTlCoefficients(path_);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->created_utc, c.created_utc);
  EXPECT_EQ(r->source_file, c.source_file);
  EXPECT_EQ(r->segment_start_s, c.segment_start_s);
  EXPECT_EQ(r->segment_end_s, c.segment_end_s);
  EXPECT_EQ(r->vector_sensor, "flux_b");
  EXPECT_EQ(r->scalar_sensor, "mag_4_uc");
  EXPECT_TRUE(r->use_scalar_as_bt);
  EXPECT_TRUE(r->model.terms == c.model.terms);
  EXPECT_EQ(r->model.derivative, mag::TlDerivative::kBackward);
  EXPECT_EQ(r->lambda, 0.025);
  EXPECT_EQ(r->band.pass1_Hz, 0.1);
  EXPECT_EQ(r->band.fs_Hz, 10.0);
  EXPECT_EQ(r->trim, 20);
  EXPECT_EQ(r->fit.samples, 10001u);
  EXPECT_EQ(r->fit.condition_number_excited, 321.5);
  EXPECT_EQ(r->fit.improvement_ratio, 120.0);
  ASSERT_EQ(r->fit.coef.size(), 17);
  EXPECT_EQ((r->fit.coef - c.fit.coef).cwiseAbs().maxCoeff(), 0.0);  // 17 digits: bit-exact
  EXPECT_NE(text().find("- {column: \"Bz_hat*dBy\", value: "), std::string::npos);
  EXPECT_FALSE(r->level.has_value());  // written without one: read without one

  // The level over the map round-trips too.
  TlCoefficientFile l = c;
  l.level = TlLevel{-204.625, 4341, "flight.h5 /map"};
  ASSERT_TRUE(writeTlCoefficients(path_, l).ok());
  auto rl = readTlCoefficients(path_);
  ASSERT_TRUE(rl.ok()) << rl.error().message;
  ASSERT_TRUE(rl->level.has_value());
  EXPECT_EQ(rl->level->offset_nT, l.level->offset_nT);
  EXPECT_EQ(rl->level->samples, 4341u);
  EXPECT_EQ(rl->level->map, "flight.h5 /map");
  replace("  offset_nT: -204.625", "  offset_nT: .nan");
  expectError(path_ + ": level.offset_nT");
}

TEST_F(TlCoefficientsTest, ErrorsNameTheKeyAndValue) {
  ASSERT_TRUE(writeTlCoefficients(path_, sample()).ok());
  replace("version: 1", "version: 2");
  expectError(path_ + ": version: 2 is not supported");

  ASSERT_TRUE(writeTlCoefficients(path_, sample()).ok());
  replace("  lambda:", "  lamda: 1\n  lambda:");
  expectError(path_ + ": fit.lamda: unknown key");

  ASSERT_TRUE(writeTlCoefficients(path_, sample()).ok());
  replace("column: \"By_hat\"", "column: \"Bx_hat\"");
  expectError("coefficients[1].column: 'Bx_hat', expected 'By_hat'");

  ASSERT_TRUE(writeTlCoefficients(path_, sample()).ok());
  replace("[permanent, induced5, eddy8, bias]", "[permanent, induced, eddy8, bias]");
  expectError("coefficients: 17 entries, but the terms give 18 columns");

  ASSERT_TRUE(writeTlCoefficients(path_, sample()).ok());
  replace("derivative: backward", "derivative: forward");
  expectError("model.derivative: Tolles-Lawson derivative: unknown scheme 'forward'");

  ASSERT_TRUE(writeTlCoefficients(path_, sample()).ok());
  replace("format: magvis-tolles-lawson", "format: something-else");
  expectError("format: 'something-else' is not magvis-tolles-lawson");

  ASSERT_TRUE(writeTlCoefficients(path_, sample()).ok());
  replace("  rate_Hz: 10", "  rate_Hz: -10");
  expectError(path_ + ": model.rate_Hz: must be > 0 (got -10)");

  ASSERT_TRUE(writeTlCoefficients(path_, sample()).ok());
  replace("  poles: 4\n", "");
  expectError(path_ + ": fit.poles: required key is missing");

  write("format: [\n");
  expectError(path_ + ": invalid YAML at line ");
}

TEST_F(TlCoefficientsTest, WriterRefusesACountMismatch) {
  TlCoefficientFile c = sample();
  c.fit.coef = VecX::Zero(3);
  auto r = writeTlCoefficients(path_, c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("3 coefficients for 17 columns"), std::string::npos);
}

}  // namespace magvis::config
