#include "magvis/config/run_config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "magvis/config/filter_config.hpp"

namespace magvis::config {

namespace {

// ------------------------------------------------------------ comparison ---

/// Collects the names of the fields in which two configurations differ (or
/// of the fields in which they agree).
class Diff {
 public:
  explicit Diff(bool equal) : equal_(equal) {}
  template <typename T>
  void field(const std::string& name, const T& a, const T& b) {
    if ((a == b) == equal_) names_.push_back(name);
  }
  const std::vector<std::string>& names() const { return names_; }

 private:
  bool equal_;
  std::vector<std::string> names_;
};

/// Every field of a RunConfig, listed by hand (independent of the reader's
/// tables): those that differ, or with `equal` those that do not.
std::vector<std::string> differences(const RunConfig& a, const RunConfig& b, bool equal = false) {
  Diff d(equal);
  const auto &na = a.navigator, &nb = b.navigator;
  d.field("filter.imu.gyro_arw_deg_per_rt_hr", na.imu.gyro_arw_deg_per_rt_hr, nb.imu.gyro_arw_deg_per_rt_hr);
  d.field("filter.imu.accel_vrw_ft_per_s_per_rt_hr", na.imu.accel_vrw_ft_per_s_per_rt_hr,
          nb.imu.accel_vrw_ft_per_s_per_rt_hr);
  d.field("filter.imu.accel_bias_turn_on_ug", na.imu.accel_bias_turn_on_ug, nb.imu.accel_bias_turn_on_ug);
  d.field("filter.imu.accel_bias_fogm_sigma_ug", na.imu.accel_bias_fogm_sigma_ug, nb.imu.accel_bias_fogm_sigma_ug);
  d.field("filter.imu.accel_bias_tau_s", na.imu.accel_bias_tau_s, nb.imu.accel_bias_tau_s);
  d.field("filter.imu.gyro_bias_turn_on_deg_per_hr", na.imu.gyro_bias_turn_on_deg_per_hr,
          nb.imu.gyro_bias_turn_on_deg_per_hr);
  d.field("filter.imu.gyro_bias_fogm_sigma_deg_per_hr", na.imu.gyro_bias_fogm_sigma_deg_per_hr,
          nb.imu.gyro_bias_fogm_sigma_deg_per_hr);
  d.field("filter.imu.gyro_bias_tau_s", na.imu.gyro_bias_tau_s, nb.imu.gyro_bias_tau_s);
  d.field("filter.imu.accel_scale_factor_ppm", na.imu.accel_scale_factor_ppm, nb.imu.accel_scale_factor_ppm);
  d.field("filter.imu.gyro_scale_factor_ppm", na.imu.gyro_scale_factor_ppm, nb.imu.gyro_scale_factor_ppm);
  d.field("filter.imu.accel_misalignment_mrad", na.imu.accel_misalignment_mrad, nb.imu.accel_misalignment_mrad);
  d.field("filter.imu.gyro_misalignment_mrad", na.imu.gyro_misalignment_mrad, nb.imu.gyro_misalignment_mrad);
  d.field("filter.init_pos_sigma_m", na.init_pos_sigma_m, nb.init_pos_sigma_m);
  d.field("filter.init_vel_sigma_m_s", na.init_vel_sigma_m_s, nb.init_vel_sigma_m_s);
  d.field("filter.init_tilt_sigma_rad", na.init_tilt_sigma_rad, nb.init_tilt_sigma_rad);
  d.field("filter.init_heading_sigma_rad", na.init_heading_sigma_rad, nb.init_heading_sigma_rad);
  d.field("filter.mag_bias_sigma_nT", na.mag_bias_sigma_nT, nb.mag_bias_sigma_nT);
  d.field("filter.mag_bias_tau_s", na.mag_bias_tau_s, nb.mag_bias_tau_s);
  d.field("filter.mag_noise_nT", na.mag_noise_nT, nb.mag_noise_nT);
  d.field("filter.baro_bias_sigma_m", na.baro_bias_sigma_m, nb.baro_bias_sigma_m);
  d.field("filter.baro_bias_tau_s", na.baro_bias_tau_s, nb.baro_bias_tau_s);
  d.field("filter.baro_noise_m", na.baro_noise_m, nb.baro_noise_m);
  d.field("filter.gate_probability", na.gate_probability, nb.gate_probability);
  d.field("filter.year", na.year, nb.year);
  d.field("filter.mag_is_anomaly", na.mag_is_anomaly, nb.mag_is_anomaly);
  d.field("filter.covariance_propagation", na.propagation, nb.propagation);
  d.field("filter.gap_accel_sigma_m_s2", na.gap_accel_sigma_m_s2, nb.gap_accel_sigma_m_s2);
  d.field("filter.gap_rate_sigma_rad_s", na.gap_rate_sigma_rad_s, nb.gap_rate_sigma_rad_s);
  d.field("filter.loop", na.loop, nb.loop);

  const auto &ea = a.engine, &eb = b.engine;
  d.field("engine.use_mag", ea.use_mag, eb.use_mag);
  d.field("engine.use_fixes", ea.use_fixes, eb.use_fixes);
  d.field("engine.use_baro", ea.use_baro, eb.use_baro);
  d.field("engine.imu_period_s", ea.imu_period_s, eb.imu_period_s);
  d.field("engine.mag_timeout_s", ea.mag_timeout_s, eb.mag_timeout_s);
  d.field("engine.imu_timeout_s", ea.imu_timeout_s, eb.imu_timeout_s);
  d.field("engine.history_s", ea.history_s, eb.history_s);
  d.field("engine.history_entries", ea.history_entries, eb.history_entries);

  const auto &va = a.vision, &vb = b.vision;
  d.field("vision.detector.kind", va.detector.kind, vb.detector.kind);
  d.field("vision.detector.max_features", va.detector.max_features, vb.detector.max_features);
  d.field("vision.detector.tile_features", va.detector.tile_features, vb.detector.tile_features);
  d.field("vision.detector.orb_scale", va.detector.orb_scale, vb.detector.orb_scale);
  d.field("vision.detector.orb_levels", va.detector.orb_levels, vb.detector.orb_levels);
  d.field("vision.detector.orb_fast_threshold", va.detector.orb_fast_threshold, vb.detector.orb_fast_threshold);
  d.field("vision.detector.border_px", va.detector.border_px, vb.detector.border_px);
  d.field("vision.ratio", va.ratio, vb.ratio);
  d.field("vision.window_sigma", va.window_sigma, vb.window_sigma);
  d.field("vision.window_margin_m", va.window_margin_m, vb.window_margin_m);
  d.field("vision.max_window_m", va.max_window_m, vb.max_window_m);
  d.field("vision.max_agl_m", va.max_agl_m, vb.max_agl_m);
  d.field("vision.min_agl_m", va.min_agl_m, vb.min_agl_m);
  d.field("vision.max_window_landmarks", va.max_window_landmarks, vb.max_window_landmarks);
  d.field("vision.min_features", va.min_features, vb.min_features);
  d.field("vision.min_matches", va.min_matches, vb.min_matches);
  d.field("vision.min_inliers", va.min_inliers, vb.min_inliers);
  d.field("vision.ransac_px", va.ransac_px, vb.ransac_px);
  d.field("vision.ransac_iterations", va.ransac_iterations, vb.ransac_iterations);
  d.field("vision.ransac_confidence", va.ransac_confidence, vb.ransac_confidence);
  d.field("vision.max_rms_px", va.max_rms_px, vb.max_rms_px);
  d.field("vision.attitude_sigma", va.attitude_sigma, vb.attitude_sigma);
  d.field("vision.attitude_floor_deg", va.attitude_floor_deg, vb.attitude_floor_deg);
  d.field("vision.altitude_sigma", va.altitude_sigma, vb.altitude_sigma);
  d.field("vision.altitude_floor_m", va.altitude_floor_m, vb.altitude_floor_m);
  d.field("vision.georef_sigma_m", va.georef_sigma_m, vb.georef_sigma_m);
  d.field("vision.min_inlier_spread", va.min_inlier_spread, vb.min_inlier_spread);
  d.field("vision.use_attitude_prior", va.use_attitude_prior, vb.use_attitude_prior);
  d.field("vision.mount_sigma_deg", va.mount_sigma_deg, vb.mount_sigma_deg);
  d.field("vision.max_fix_sigma_m", va.max_fix_sigma_m, vb.max_fix_sigma_m);

  d.field("magnetic_model.name", a.main_field.name, b.main_field.name);
  d.field("magnetic_model.dir", a.main_field.dir, b.main_field.dir);
  d.field("magnetic_model.allow_dipole", a.main_field.allow_dipole, b.main_field.allow_dipole);
  return d.names();
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + " ";
  return s;
}

std::size_t lineCount(const std::string& s) {
  return s.empty() ? 0 : static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')) + 1;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// The error message of parsing `text` (empty if it parsed).
std::string errorOf(const std::string& text) {
  const auto r = parseRunConfig(text, "run.yaml");
  return r ? std::string() : r.error().message;
}

// The engine and vision sections with every key, none at its default.
constexpr const char* kEngineAndVision = R"(
engine:
  history_s: 3.5
  history_entries: 5000
  mag_timeout_s: 12
  imu_timeout_s: 0.2
vision:
  detector:
    kind: akaze
    max_features: 1500
    tile_features: 4000
    orb_scale: 1.5
    orb_levels: 6
    orb_fast_threshold: 20
    border_px: 16
  ratio: 0.7
  window_sigma: 2.5
  window_margin_m: 40
  max_window_m: 2500
  max_agl_m: 1200
  min_agl_m: 80
  max_window_landmarks: 5000
  min_features: 40
  min_matches: 15
  min_inliers: 12
  ransac_px: 2.5
  ransac_iterations: 300
  ransac_confidence: 0.99
  max_rms_px: 1.5
  attitude_sigma: 3
  attitude_floor_deg: 0.5
  altitude_sigma: 5
  altitude_floor_m: 10
  georef_sigma_m: 0.25
  min_inlier_spread: 0.2
  use_attitude_prior: false
  mount_sigma_deg: 0.05
  max_fix_sigma_m: 8
)";

}  // namespace

// ------------------------------------------------------------------ tests ---

TEST(RunConfigTest, AbsentSectionsAndKeysKeepTheirDefaults) {
  const RunConfig defaults;
  for (const char* text : {"", "filter:\nengine: {}\nvision:\nmagnetic_model: {}\n"}) {
    const auto r = parseRunConfig(text, "run.yaml");
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_TRUE(differences(*r, defaults).empty()) << joined(differences(*r, defaults));
  }
}

TEST(RunConfigTest, EveryEngineAndVisionKeyIsRead) {
  const auto r = parseRunConfig(kEngineAndVision, "run.yaml");
  ASSERT_TRUE(r) << r.error().message;
  const engine::EngineOptions& e = r->engine;
  EXPECT_EQ(e.history_s, 3.5);
  EXPECT_EQ(e.history_entries, 5000u);
  EXPECT_EQ(e.mag_timeout_s, 12.0);
  EXPECT_EQ(e.imu_timeout_s, 0.2);
  const vision::FixOptions& v = r->vision;
  EXPECT_EQ(v.detector.kind, vision::DetectorKind::kAkaze);
  EXPECT_EQ(v.detector.max_features, 1500);
  EXPECT_EQ(v.detector.tile_features, 4000);
  EXPECT_EQ(v.detector.orb_scale, 1.5f);
  EXPECT_EQ(v.detector.orb_levels, 6);
  EXPECT_EQ(v.detector.orb_fast_threshold, 20);
  EXPECT_EQ(v.detector.border_px, 16);
  EXPECT_EQ(v.ratio, 0.7);
  EXPECT_EQ(v.window_sigma, 2.5);
  EXPECT_EQ(v.window_margin_m, 40.0);
  EXPECT_EQ(v.max_window_m, 2500.0);
  EXPECT_EQ(v.max_agl_m, 1200.0);
  EXPECT_EQ(v.min_agl_m, 80.0);
  EXPECT_EQ(v.max_window_landmarks, 5000);
  EXPECT_EQ(v.min_features, 40);
  EXPECT_EQ(v.min_matches, 15);
  EXPECT_EQ(v.min_inliers, 12);
  EXPECT_EQ(v.ransac_px, 2.5);
  EXPECT_EQ(v.ransac_iterations, 300);
  EXPECT_EQ(v.ransac_confidence, 0.99);
  EXPECT_EQ(v.max_rms_px, 1.5);
  EXPECT_EQ(v.attitude_sigma, 3.0);
  EXPECT_EQ(v.attitude_floor_deg, 0.5);
  EXPECT_EQ(v.altitude_sigma, 5.0);
  EXPECT_EQ(v.altitude_floor_m, 10.0);
  EXPECT_EQ(v.georef_sigma_m, 0.25);
  EXPECT_EQ(v.min_inlier_spread, 0.2);
  EXPECT_FALSE(v.use_attitude_prior);
  EXPECT_EQ(v.mount_sigma_deg, 0.05);
  EXPECT_EQ(v.max_fix_sigma_m, 8.0);
  // Only the sections given changed.
  const RunConfig defaults;
  for (const auto& name : differences(*r, defaults)) {
    EXPECT_TRUE(name.rfind("engine.", 0) == 0 || name.rfind("vision.", 0) == 0) << name;
  }
  EXPECT_EQ(differences(*r, defaults).size(), 4u + 30u);
}

TEST(RunConfigTest, FilterAndMagneticModelSections) {
  const auto r = parseRunConfig(
      "filter:\n  imu: {gyro_arw_deg_per_rt_hr: 0.5}\n  imu_grade: tactical\n  mag_noise_nT: 0.7\n"
      "  gap_accel_sigma_m_s2: 2\n  gap_rate_sigma_rad_s: 0.02\n  covariance_propagation: every_imu\n"
      "magnetic_model:\n  name: wmm2020\n  dir: /opt/magnetic\n  allow_dipole: true\n",
      "run.yaml");
  ASSERT_TRUE(r) << r.error().message;
  // The grade's preset first, then the `imu` override, whatever their order.
  EXPECT_EQ(r->navigator.imu.gyro_arw_deg_per_rt_hr, 0.5);
  EXPECT_EQ(r->navigator.imu.gyro_bias_turn_on_deg_per_hr, ins::tactical().gyro_bias_turn_on_deg_per_hr);
  EXPECT_EQ(r->navigator.mag_noise_nT, 0.7);
  EXPECT_EQ(r->navigator.gap_accel_sigma_m_s2, 2.0);
  EXPECT_EQ(r->navigator.gap_rate_sigma_rad_s, 0.02);
  EXPECT_EQ(r->navigator.propagation, engine::CovariancePropagation::kEveryImu);
  EXPECT_EQ(r->main_field.name, "wmm2020");
  EXPECT_EQ(r->main_field.dir, "/opt/magnetic");
  EXPECT_TRUE(r->main_field.allow_dipole);
  // The engine's copy of the navigator follows the filter section.
  EXPECT_EQ(r->engine.navigator.mag_noise_nT, 0.7);
  EXPECT_EQ(r->engineOptions().navigator.propagation, engine::CovariancePropagation::kEveryImu);
}

TEST(RunConfigTest, RangeErrorsNameTheFileKeyAndValue) {
  EXPECT_EQ(errorOf("engine:\n  history_s: -1\n"), "run.yaml: engine.history_s: must be in [0, 60] (got -1)");
  EXPECT_EQ(errorOf("vision:\n  ratio: 1.2\n"), "run.yaml: vision.ratio: must be in (0, 1] (got 1.2)");
  EXPECT_EQ(errorOf("vision:\n  detector:\n    orb_scale: 1\n"),
            "run.yaml: vision.detector.orb_scale: must be in (1, 2] (got 1)");
  EXPECT_EQ(errorOf("vision:\n  min_agl_m: 2000\n"),
            "run.yaml: vision.min_agl_m: must be below max_agl_m (got 2000 >= 1500)");
  EXPECT_EQ(errorOf("engine:\n  history_entries: -5\n"),
            "run.yaml: engine.history_entries: '-5' is not an unsigned 64-bit integer");
}

TEST(RunConfigTest, UnknownKeysAndSectionsAreErrors) {
  EXPECT_EQ(
      errorOf("vision:\n  reprojection_gate_px: 2\n"),
      "run.yaml: vision.reprojection_gate_px: unknown key (expected detector, correlation, matcher, ratio, window_sigma, "
      "window_margin_m, max_window_m, max_agl_m, min_agl_m, max_window_landmarks, min_features, min_matches, "
      "min_inliers, ransac_px, ransac_iterations, ransac_confidence, max_rms_px, attitude_sigma, "
      "attitude_floor_deg, altitude_sigma, altitude_floor_m, georef_sigma_m, georef_length_m, min_inlier_spread, "
      "use_attitude_prior, mount_sigma_deg, max_fix_sigma_m)");
  EXPECT_EQ(
      errorOf("engine:\n  imu_period_s: 0.01\n"),
      "run.yaml: engine.imu_period_s: unknown key (expected history_s, history_entries, max_lead_s, mag_timeout_s, "
      "imu_timeout_s)");
  EXPECT_EQ(errorOf("scenario:\n  seed: 1\n"),
            "run.yaml: scenario: unknown key (expected filter, engine, vision, magnetic_model)");
  EXPECT_EQ(errorOf("- filter\n"),
            "run.yaml: the document is not a mapping of sections (filter, engine, vision, magnetic_model; got "
            "'[filter]')");
}

// Seven mistakes in five places: one Error, seven lines, each naming the key.
TEST(RunConfigTest, EveryProblemIsReportedTogether) {
  const std::string e = errorOf(R"(
filter:
  mag_noise_nT: -1
  imu_grade: superb
engine:
  imu_timeout_s: 0
vision:
  ransac_confidence: 1
  detector: {kind: surf}
magnetic_model:
  name: ""
extra: 1
)");
  EXPECT_EQ(lineCount(e), 7u) << e;
  EXPECT_TRUE(contains(e, "run.yaml: filter.mag_noise_nT: must be in (0, 1e+05] (got -1)\n")) << e;
  EXPECT_TRUE(contains(e, "run.yaml: filter.imu_grade: unknown grade 'superb' (expected one of consumer, tactical, "
                          "navigation, perfect)\n"))
      << e;
  EXPECT_TRUE(contains(e, "run.yaml: engine.imu_timeout_s: must be > 0 (got 0)\n")) << e;
  EXPECT_TRUE(contains(e, "run.yaml: vision.ransac_confidence: must be in (0, 1) (got 1)\n")) << e;
  EXPECT_TRUE(contains(e, "run.yaml: vision.detector.kind: 'surf' is not one of orb, akaze, sift\n")) << e;
  EXPECT_TRUE(contains(e, "run.yaml: magnetic_model.name: must not be empty\n")) << e;
  EXPECT_TRUE(contains(e, "run.yaml: extra: unknown key (expected filter, engine, vision, magnetic_model)")) << e;
}

// Every field set away from its default: written, read back, equal, and the
// text written again is the same text.
TEST(RunConfigTest, FullRunConfigRoundTripIsExact) {
  const double third = 1.0 / 3.0;
  RunConfig c;
  auto& n = c.navigator;
  double k = 1.0;
  for (double* x : {&n.imu.gyro_arw_deg_per_rt_hr, &n.imu.accel_vrw_ft_per_s_per_rt_hr, &n.imu.accel_bias_turn_on_ug,
                    &n.imu.accel_bias_fogm_sigma_ug, &n.imu.accel_bias_tau_s, &n.imu.gyro_bias_turn_on_deg_per_hr,
                    &n.imu.gyro_bias_fogm_sigma_deg_per_hr, &n.imu.gyro_bias_tau_s, &n.imu.accel_scale_factor_ppm,
                    &n.imu.gyro_scale_factor_ppm, &n.imu.accel_misalignment_mrad, &n.imu.gyro_misalignment_mrad}) {
    *x = (k += 1.0) * third;
  }
  n.init_pos_sigma_m = 10.0 * third;
  n.init_vel_sigma_m_s = 0.1 * third;
  n.init_tilt_sigma_rad = 1e-3 * third;
  n.init_heading_sigma_rad = 1e-2 * third;
  n.mag_bias_sigma_nT = 31.0 * third;
  n.mag_bias_tau_s = 900.0 * third;
  n.mag_noise_nT = third;
  n.baro_bias_sigma_m = 7.0 * third;
  n.baro_bias_tau_s = 1e3 * third;
  n.baro_noise_m = 2.0 * third;
  n.gate_probability = 0.9999999999999999;
  n.gap_accel_sigma_m_s2 = 0.0;
  n.gap_rate_sigma_rad_s = 0.1 * third;
  n.propagation = engine::CovariancePropagation::kEveryImu;
  auto& e = c.engine;
  e.history_s = 60.0;
  e.history_entries = 10000000;
  e.mag_timeout_s = 10.0 * third;
  e.imu_timeout_s = 0.1 * third;
  auto& v = c.vision;
  v.detector.kind = vision::DetectorKind::kSift;
  v.detector.max_features = 1;
  v.detector.tile_features = 12345;
  v.detector.orb_scale = 1.3f;
  v.detector.orb_levels = 16;
  v.detector.orb_fast_threshold = 255;
  v.detector.border_px = 0;
  v.ratio = 1.0;
  v.window_sigma = 4.0 * third;
  v.window_margin_m = 0.0;
  v.max_window_m = 3e3 * third;
  v.max_agl_m = 4e3 * third;
  v.min_agl_m = 0.0;
  v.max_window_landmarks = 1;
  v.min_features = 0;
  v.min_matches = 7;
  v.min_inliers = 9;
  v.ransac_px = 4.0 * third;
  v.ransac_iterations = 1;
  v.ransac_confidence = third;
  v.max_rms_px = 5.0 * third;
  v.attitude_sigma = 6.0 * third;
  v.attitude_floor_deg = 90.0;
  v.altitude_sigma = 7.0 * third;
  v.altitude_floor_m = 8.0 * third;
  v.georef_sigma_m = 0.0;
  v.min_inlier_spread = 1.0;
  v.use_attitude_prior = false;
  v.mount_sigma_deg = third;
  v.max_fix_sigma_m = 1e-3 * third;
  c.main_field.name = "emm2017";
  c.main_field.dir = "/data/odd \"magnetic\": dir";
  c.main_field.allow_dipole = true;
  c.engine.navigator = c.navigator;

  // Every field is away from its default but those a run sets from its data
  // and its command line, which the file does not hold.
  EXPECT_EQ(differences(c, RunConfig{}, true),
            (std::vector<std::string>{"filter.year", "filter.mag_is_anomaly", "filter.loop", "engine.use_mag",
                                      "engine.use_fixes", "engine.use_baro", "engine.imu_period_s"}));

  const std::string text = runConfigToYaml(c);
  const auto r = parseRunConfig(text, "full.yaml");
  ASSERT_TRUE(r) << r.error().message << "\n" << text;
  const auto diff = differences(*r, c);
  EXPECT_TRUE(diff.empty()) << joined(diff) << "\n" << text;
  EXPECT_EQ(runConfigToYaml(*r), text);
  EXPECT_TRUE(contains(text, "  detector:\n    kind: sift\n")) << text;
  EXPECT_TRUE(contains(text, "  covariance_propagation: every_imu\n")) << text;
}

class RunConfigFileTest : public ::testing::Test {
 protected:
  std::string path_ = (std::filesystem::temp_directory_path() /
                       ("magvis_run_config_test_" + std::to_string(::getpid()) + ".yaml"))
                          .string();
  void write(const std::string& text) { std::ofstream(path_) << text; }
  void TearDown() override { std::remove(path_.c_str()); }
};

TEST_F(RunConfigFileTest, ReadsAFileAndNamesItInErrors) {
  write(kEngineAndVision);
  const auto r = readRunConfig(path_);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->engine.history_s, 3.5);
  write("engine:\n  mag_timeout_s: soon\n");
  const auto bad = readRunConfig(path_);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message, path_ + ": engine.mag_timeout_s: 'soon' is not a number");
  const auto missing = readRunConfig(path_ + ".missing");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().message,
            path_ + ".missing: cannot open the run configuration file (No such file or directory)");
}

// A run configuration file is a filter configuration file: readFilterConfig
// applies its filter section, checks the others and refuses other sections.
TEST_F(RunConfigFileTest, ReadFilterConfigAcceptsARunConfiguration) {
  RunConfig c;
  c.navigator.mag_noise_nT = 0.9;
  c.vision.ratio = 0.5;
  write(runConfigToYaml(c));
  engine::NavigatorOptions o;
  o.mag_noise_nT = 5.0;
  auto r = readFilterConfig(path_, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(o.mag_noise_nT, 0.9);

  write("filter:\n  mag_noise_nT: 1\nvision:\n  ratio: 2\nscenario: {}\n");
  o = engine::NavigatorOptions{};
  r = readFilterConfig(path_, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(lineCount(r.error().message), 2u) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, path_ + ": vision.ratio: must be in (0, 1] (got 2)\n")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, path_ + ": scenario: unknown key")) << r.error().message;
  EXPECT_EQ(o.mag_noise_nT, engine::NavigatorOptions{}.mag_noise_nT);  // unchanged on error
}

}  // namespace magvis::config
