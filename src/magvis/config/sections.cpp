#include "magvis/config/sections.hpp"

#include <type_traits>
#include <vector>

#include "magvis/core/constants.hpp"

namespace magvis::config {

// history_entries is a std::size_t; the schema reads std::uint64_t members.
static_assert(std::is_same_v<std::size_t, std::uint64_t>, "EngineOptions::history_entries needs a uint64 field");

// Upper bounds: far beyond any IMU (a consumer MEMS part is 0.3 deg/sqrt(h),
// 36 deg/h, 10 mg), low enough that the filter's squares stay finite (1e300
// squares to infinity and the covariance to NaN).
constexpr Range kTau_s{0.0, 1e9, true, false};  // (0, 1e9] s: beyond it a Gauss-Markov process is a constant

const Fields<ins::ImuErrorModel>& imuErrorFields() {
  using S = ins::ImuErrorModel;
  static const Fields<S> f{
      {"gyro_arw_deg_per_rt_hr", &S::gyro_arw_deg_per_rt_hr, closed(0.0, 100.0)},
      {"accel_vrw_ft_per_s_per_rt_hr", &S::accel_vrw_ft_per_s_per_rt_hr, closed(0.0, 100.0)},
      {"accel_bias_turn_on_ug", &S::accel_bias_turn_on_ug, closed(0.0, 1e6)},
      {"accel_bias_fogm_sigma_ug", &S::accel_bias_fogm_sigma_ug, closed(0.0, 1e6)},
      {"accel_bias_tau_s", &S::accel_bias_tau_s, kTau_s},
      {"gyro_bias_turn_on_deg_per_hr", &S::gyro_bias_turn_on_deg_per_hr, closed(0.0, 1e5)},
      {"gyro_bias_fogm_sigma_deg_per_hr", &S::gyro_bias_fogm_sigma_deg_per_hr, closed(0.0, 1e5)},
      {"gyro_bias_tau_s", &S::gyro_bias_tau_s, kTau_s},
      {"accel_scale_factor_ppm", &S::accel_scale_factor_ppm, closed(0.0, 1e5)},
      {"gyro_scale_factor_ppm", &S::gyro_scale_factor_ppm, closed(0.0, 1e5)},
      {"accel_misalignment_mrad", &S::accel_misalignment_mrad, closed(0.0, 100.0)},
      {"gyro_misalignment_mrad", &S::gyro_misalignment_mrad, closed(0.0, 100.0)},
  };
  return f;
}

const Fields<mag::MainFieldOptions>& mainFieldFields() {
  using S = mag::MainFieldOptions;
  static const Fields<S> f{{"name", &S::name}, {"dir", &S::dir}, {"allow_dipole", &S::allow_dipole}};
  return f;
}

// (0, hi]: a sigma or a noise; hi keeps its square and the covariance finite.
constexpr Range upTo(double hi) { return Range{0.0, hi, true, false}; }

const Fields<engine::NavigatorOptions>& filterFields() {
  using S = engine::NavigatorOptions;
  using engine::CovariancePropagation;
  static const Fields<S> f{
      {"init_pos_sigma_m", &S::init_pos_sigma_m, upTo(1e6)},
      {"init_vel_sigma_m_s", &S::init_vel_sigma_m_s, upTo(1e3)},
      {"init_tilt_sigma_rad", &S::init_tilt_sigma_rad, upTo(constants::kPi)},
      {"init_heading_sigma_rad", &S::init_heading_sigma_rad, upTo(constants::kPi)},
      {"mag_bias_sigma_nT", &S::mag_bias_sigma_nT, upTo(1e5)},
      {"mag_bias_tau_s", &S::mag_bias_tau_s, kTau_s},
      {"mag_bias_attitude_sigma_nT", &S::mag_bias_attitude_sigma_nT, closed(0.0, 1e5)},
      {"mag_noise_nT", &S::mag_noise_nT, upTo(1e5)},
      {"map_error_sigma_nT", &S::map_error_sigma_nT, closed(0.0, 1e5)},
      {"use_map_sigma", &S::use_map_sigma},
      {"map_error_length_m", &S::map_error_length_m, upTo(1e7)},
      {"mag_update_iterations", &S::mag_update_iterations, closed(1.0, 20.0)},
      {"mag_step_count", &S::mag_step_count, closed(0.0, 64.0)},
      {"mag_vertical_gradient", &S::mag_vertical_gradient},
      choice<S, engine::MagLinearization>(
          "mag_linearization", &S::mag_linearization,
          {{engine::MagLinearization::kLocal, "local"}, {engine::MagLinearization::kStatistical, "statistical"}}),
      {"baro_bias_sigma_m", &S::baro_bias_sigma_m, upTo(1e4)},
      {"baro_bias_tau_s", &S::baro_bias_tau_s, kTau_s},
      {"baro_noise_m", &S::baro_noise_m, upTo(1e4)},
      {"gate_probability", &S::gate_probability, Range{0.0, 1.0, false, true}},
      {"gap_accel_sigma_m_s2", &S::gap_accel_sigma_m_s2, closed(0.0, 1e3)},
      {"gap_rate_sigma_rad_s", &S::gap_rate_sigma_rad_s, closed(0.0, 10.0)},
      choice<S, CovariancePropagation>(
          "covariance_propagation", &S::propagation,
          {{CovariancePropagation::kAccumulated, "accumulated"}, {CovariancePropagation::kEveryImu, "every_imu"}}),
  };
  return f;
}

const Fields<engine::EngineOptions>& engineFields() {
  using S = engine::EngineOptions;
  static const Fields<S> f{
      {"history_s", &S::history_s, closed(kMinHistoryS, kMaxHistoryS)},
      {"history_entries", &S::history_entries, closed(0.0, 1e7)},
      {"max_lead_s", &S::max_lead_s, closed(0.0, 86400.0)},
      {"mag_timeout_s", &S::mag_timeout_s, kPositive},
      {"imu_timeout_s", &S::imu_timeout_s, kPositive},
  };
  return f;
}

const Fields<vision::FixOptions>& visionFields() {
  using S = vision::FixOptions;
  using vision::Matcher;
  static const Fields<S> f{
      choice<S, Matcher>("matcher", &S::matcher,
                         {{Matcher::kFeatures, vision::toString(Matcher::kFeatures)},
                          {Matcher::kCorrelation, vision::toString(Matcher::kCorrelation)},
                          {Matcher::kCombined, vision::toString(Matcher::kCombined)}}),
      {"ratio", &S::ratio, Range{0.0, 1.0, true, false}},
      {"window_sigma", &S::window_sigma, kPositive},
      {"window_margin_m", &S::window_margin_m, kNonNegative},
      {"max_window_m", &S::max_window_m, kPositive},
      {"max_agl_m", &S::max_agl_m, kPositive},
      {"min_agl_m", &S::min_agl_m, kNonNegative},
      {"max_window_landmarks", &S::max_window_landmarks, kAtLeastOne},
      {"min_features", &S::min_features, kNonNegative},
      {"min_matches", &S::min_matches, kNonNegative},
      {"min_inliers", &S::min_inliers, kNonNegative},
      {"ransac_px", &S::ransac_px, kPositive},
      {"ransac_iterations", &S::ransac_iterations, kAtLeastOne},
      {"ransac_confidence", &S::ransac_confidence, Range{0.0, 1.0, true, true}},
      {"max_rms_px", &S::max_rms_px, kPositive},
      {"attitude_sigma", &S::attitude_sigma, kPositive},
      {"attitude_floor_deg", &S::attitude_floor_deg, closed(0.0, 90.0)},
      {"altitude_sigma", &S::altitude_sigma, kPositive},
      {"altitude_floor_m", &S::altitude_floor_m, kNonNegative},
      {"georef_sigma_m", &S::georef_sigma_m, kNonNegative},
      {"georef_length_m", &S::georef_length_m, kNonNegative},
      {"min_inlier_spread", &S::min_inlier_spread, kFraction},
      {"use_attitude_prior", &S::use_attitude_prior},
      {"mount_sigma_deg", &S::mount_sigma_deg, closed(0.0, 90.0)},
      {"max_fix_sigma_m", &S::max_fix_sigma_m, kPositive},
  };
  return f;
}

const Fields<vision::AreaFixOptions>& areaFixFields() {
  using S = vision::AreaFixOptions;
  static const Fields<S> f{
      {"max_ortho_px", &S::max_ortho_px, closed(16.0, 4096.0)},
      {"min_valid", &S::min_valid, kFraction},
      {"resampling_sigma_px", &S::resampling_sigma_px, kNonNegative},
      {"terrain_sigma_m", &S::terrain_sigma_m, kNonNegative},
  };
  return f;
}

const Fields<vision::CorrelationOptions>& correlatorFields() {
  using S = vision::CorrelationOptions;
  static const Fields<S> f{
      {"blur_sigma_px", &S::blur_sigma_px, closed(0.0, 20.0)},
      {"epsilon", &S::epsilon, kNonNegative},
      {"min_psr", &S::min_psr, kNonNegative},
      {"min_peak", &S::min_peak, closed(0.0, 1.0)},
      {"max_second_ratio", &S::max_second_ratio, closed(0.0, 1.0)},
      {"min_structure", &S::min_structure, kFraction},
      {"exclusion_px", &S::exclusion_px, closed(1.0, 256.0)},
      {"covariance_scale", &S::covariance_scale, kPositive},
  };
  return f;
}

const Fields<vision::DetectorOptions>& detectorFields() {
  using S = vision::DetectorOptions;
  using vision::DetectorKind;
  static const Fields<S> f{
      choice<S, DetectorKind>("kind", &S::kind,
                              {{DetectorKind::kOrb, vision::toString(DetectorKind::kOrb)},
                               {DetectorKind::kAkaze, vision::toString(DetectorKind::kAkaze)},
                               {DetectorKind::kSift, vision::toString(DetectorKind::kSift)}}),
      {"max_features", &S::max_features, kAtLeastOne},
      {"tile_features", &S::tile_features, kAtLeastOne},
      {"orb_scale", &S::orb_scale, Range{1.0, 2.0, true, false}},
      {"orb_levels", &S::orb_levels, closed(1.0, 16.0)},
      {"orb_fast_threshold", &S::orb_fast_threshold, closed(1.0, 255.0)},
      {"border_px", &S::border_px, closed(0.0, 1024.0)},
  };
  return f;
}

// ---------------------------------------------------------------- readers ---

void readFilterSection(Reader& r, const YAML::Node& n, const std::string& path, engine::NavigatorOptions& o) {
  // The grade's preset first, so that `imu` overrides it in any order.
  const std::string grade_path = joinPath(path, "imu_grade");
  if (n.IsMap()) {
    const YAML::Node g = n["imu_grade"];
    std::string grade;
    if (g && r.readString(g, grade_path, grade)) {
      if (const auto preset = ins::gradePreset(grade)) {
        o.imu = *preset;
      } else {
        r.fail(grade_path, "unknown grade '" + grade + "' (expected one of " + ins::kGradeNames + ")");
      }
    }
  }
  std::vector<Reader::Key> keys;
  keys.push_back({"imu_grade", [](const YAML::Node&, const std::string&) {}});  // read above
  keys.push_back(r.section("imu", o.imu, imuErrorFields()));
  r.addFields(keys, o, filterFields());
  r.readMapping(n, path, keys);
}

void readEngineSection(Reader& r, const YAML::Node& n, const std::string& path, engine::EngineOptions& o) {
  r.readSection(n, path, o, engineFields());
}

void readVisionSection(Reader& r, const YAML::Node& n, const std::string& path, vision::FixOptions& o) {
  std::vector<Reader::Key> keys;
  keys.push_back(r.section("detector", o.detector, detectorFields()));
  keys.push_back({"correlation", [&r, &o](const YAML::Node& v, const std::string& p) {
                    std::vector<Reader::Key> ck;
                    r.addFields(ck, o.correlation, areaFixFields());
                    r.addFields(ck, o.correlation.correlation, correlatorFields());
                    r.readMapping(v, p, ck);
                  }});
  r.addFields(keys, o, visionFields());
  r.readMapping(n, path, keys);
  const std::string lo = joinPath(path, "min_agl_m"), hi = joinPath(path, "max_agl_m");
  if (r.good(lo) && r.good(hi) && !(o.min_agl_m < o.max_agl_m)) {
    r.problem(lo, "must be below max_agl_m (got " + shortNumber(o.min_agl_m) + " >= " + shortNumber(o.max_agl_m) + ")");
  }
}

void readMainFieldSection(Reader& r, const YAML::Node& n, const std::string& path, mag::MainFieldOptions& o) {
  r.readSection(n, path, o, mainFieldFields());
  const std::string name = joinPath(path, "name");
  if (o.name.empty() && r.good(name) && r.good(path)) r.problem(name, "must not be empty");
}

// ---------------------------------------------------------------- writers ---

void writeFilterSection(std::ostream& out, const engine::NavigatorOptions& o) {
  out << "filter:\n";
  writeSection(out, "  ", "imu", o.imu, imuErrorFields());
  writeFields(out, "  ", o, filterFields());
}

void writeEngineSection(std::ostream& out, const engine::EngineOptions& o) {
  writeSection(out, "", "engine", o, engineFields());
}

void writeVisionSection(std::ostream& out, const vision::FixOptions& o) {
  out << "vision:\n";
  writeSection(out, "  ", "detector", o.detector, detectorFields());
  writeSection(out, "  ", "correlation", o.correlation, areaFixFields());
  writeFields(out, "    ", o.correlation.correlation, correlatorFields());
  writeFields(out, "  ", o, visionFields());
}

void writeMainFieldSection(std::ostream& out, const char* name, const mag::MainFieldOptions& o) {
  writeSection(out, "", name, o, mainFieldFields());
}

}  // namespace magvis::config
