#include "magvis/config/filter_config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace magvis::config {

class FilterConfigTest : public ::testing::Test {
 protected:
  std::string path_ = (std::filesystem::temp_directory_path() /
                       ("magvis_filter_config_" + std::to_string(::getpid()) + ".yaml"))
                          .string();
  void TearDown() override { std::remove(path_.c_str()); }
  Result<void> read(const std::string& yaml, engine::NavigatorOptions& o) {
    std::ofstream(path_) << yaml;
    return readFilterConfig(path_, o);
  }
};

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST_F(FilterConfigTest, SetsTheGivenKeysAndKeepsTheOthers) {
  engine::NavigatorOptions o;
  const double keep = o.baro_noise_m;
  auto r = read("filter:\n  imu_grade: tactical\n  mag_noise_nT: 0.7\n  gate_probability: 0\n"
                "  covariance_propagation: every_imu\n  mag_bias_tau_s: 120\n",
                o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(o.imu.gyro_arw_deg_per_rt_hr, ins::tactical().gyro_arw_deg_per_rt_hr);
  EXPECT_EQ(o.mag_noise_nT, 0.7);
  EXPECT_EQ(o.gate_probability, 0.0);
  EXPECT_EQ(o.mag_bias_tau_s, 120.0);
  EXPECT_EQ(o.propagation, engine::CovariancePropagation::kEveryImu);
  EXPECT_EQ(o.baro_noise_m, keep);
}

// Every problem is reported at once, each with the file and the key.
TEST_F(FilterConfigTest, ReportsEveryBadKeyWithFileAndKey) {
  engine::NavigatorOptions o;
  const engine::NavigatorOptions before = o;
  auto r = read("filter:\n  mag_noise: 0.7\n  baro_noise_m: loud\n  mag_bias_sigma_nT: -3\n  gate_probability: 1.5\n"
                "  imu_grade: superb\n  covariance_propagation: sometimes\n",
                o);
  ASSERT_FALSE(r.ok());
  const std::string& m = r.error().message;
  EXPECT_TRUE(contains(m, path_ + ": filter.mag_noise: unknown key")) << m;
  EXPECT_TRUE(contains(m, "filter.baro_noise_m: 'loud' is not a number")) << m;
  EXPECT_TRUE(contains(m, path_ + ": filter.mag_bias_sigma_nT: must be in (0, 1e+05] (got -3)")) << m;
  EXPECT_TRUE(contains(m, path_ + ": filter.gate_probability: must be in [0, 1) (got 1.5)")) << m;
  EXPECT_TRUE(contains(m, "filter.imu_grade: unknown grade 'superb'")) << m;
  EXPECT_TRUE(contains(m, "filter.covariance_propagation: 'sometimes'")) << m;
  EXPECT_EQ(o.baro_noise_m, before.baro_noise_m);
}

// GIVEN values that are numbers but not sigmas a filter can square and
// invert (1e300 m/s squares to infinity and the covariance to NaN) THEN each
// is refused with its key and its range; the largest value of each range runs.
TEST_F(FilterConfigTest, RefusesSigmasAndTimesBeyondTheirRange) {
  engine::NavigatorOptions o;
  auto r = read("filter:\n  init_vel_sigma_m_s: 1e300\n  init_pos_sigma_m: 1e7\n  init_heading_sigma_rad: 7\n"
                "  mag_noise_nT: 1e6\n  mag_bias_tau_s: 1e300\n  imu:\n    gyro_arw_deg_per_rt_hr: 1e300\n"
                "    accel_bias_turn_on_ug: 1e7\n",
                o);
  ASSERT_FALSE(r.ok());
  const std::string& m = r.error().message;
  EXPECT_TRUE(contains(m, path_ + ": filter.init_vel_sigma_m_s: must be in (0, 1000] (got 1e+300)")) << m;
  EXPECT_TRUE(contains(m, path_ + ": filter.init_pos_sigma_m: must be in (0, 1e+06] (got 1e+07)")) << m;
  EXPECT_TRUE(contains(m, "filter.init_heading_sigma_rad: must be in (0, 3.141592653589793] (got 7)")) << m;
  EXPECT_TRUE(contains(m, "filter.mag_noise_nT: must be in (0, 1e+05] (got 1e+06)")) << m;
  EXPECT_TRUE(contains(m, "filter.mag_bias_tau_s: must be in (0, 1e+09] (got 1e+300)")) << m;
  EXPECT_TRUE(contains(m, "filter.imu.gyro_arw_deg_per_rt_hr: must be in [0, 100] (got 1e+300)")) << m;
  EXPECT_TRUE(contains(m, "filter.imu.accel_bias_turn_on_ug: must be in [0, 1e+06] (got 1e+07)")) << m;
  engine::NavigatorOptions top;
  auto ok = read("filter:\n  init_vel_sigma_m_s: 1000\n  init_pos_sigma_m: 1e6\n  mag_noise_nT: 1e5\n", top);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(top.init_vel_sigma_m_s, 1000.0);
}

TEST_F(FilterConfigTest, NeedsTheFilterSection) {
  engine::NavigatorOptions o;
  auto r = read("filters:\n  mag_noise_nT: 1\n", o);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, "no 'filter' section")) << r.error().message;
  auto m = readFilterConfig(path_ + ".missing", o);
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(contains(m.error().message, path_ + ".missing")) << m.error().message;
}

}  // namespace magvis::config
