#include "magvis/config/scenario_file.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <unistd.h>
#include <vector>

namespace magvis::config {

namespace {

// ------------------------------------------------------------ comparison ---

/// Every double field of ins::ImuErrorModel (the model is all doubles; the
/// ImuFieldListIsComplete test catches a field added to it but not here).
struct ImuField {
  const char* name;
  double ins::ImuErrorModel::*member;
};
const std::vector<ImuField>& imuFieldList() {
  using M = ins::ImuErrorModel;
  static const std::vector<ImuField> f{
      {"gyro_arw_deg_per_rt_hr", &M::gyro_arw_deg_per_rt_hr},
      {"accel_vrw_ft_per_s_per_rt_hr", &M::accel_vrw_ft_per_s_per_rt_hr},
      {"accel_bias_turn_on_ug", &M::accel_bias_turn_on_ug},
      {"accel_bias_fogm_sigma_ug", &M::accel_bias_fogm_sigma_ug},
      {"accel_bias_tau_s", &M::accel_bias_tau_s},
      {"gyro_bias_turn_on_deg_per_hr", &M::gyro_bias_turn_on_deg_per_hr},
      {"gyro_bias_fogm_sigma_deg_per_hr", &M::gyro_bias_fogm_sigma_deg_per_hr},
      {"gyro_bias_tau_s", &M::gyro_bias_tau_s},
      {"accel_scale_factor_ppm", &M::accel_scale_factor_ppm},
      {"gyro_scale_factor_ppm", &M::gyro_scale_factor_ppm},
      {"accel_misalignment_mrad", &M::accel_misalignment_mrad},
      {"gyro_misalignment_mrad", &M::gyro_misalignment_mrad},
  };
  return f;
}

/// Collects the names of the fields in which two scenarios differ.
class Diff {
 public:
  template <typename T>
  void field(const std::string& name, const T& a, const T& b) {
    if (!(a == b)) names_.push_back(name);
  }
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_;
};

std::vector<std::string> differences(const sim::Scenario& a, const sim::Scenario& b) {
  Diff d;
  d.field("name", a.name, b.name);
  d.field("seed", a.seed, b.seed);
  d.field("year", a.year, b.year);
  d.field("duration_s", a.duration_s, b.duration_s);
  d.field("truth_rate_Hz", a.truth_rate_Hz, b.truth_rate_Hz);

  d.field("main_field.name", a.main_field.name, b.main_field.name);
  d.field("main_field.dir", a.main_field.dir, b.main_field.dir);
  d.field("main_field.allow_dipole", a.main_field.allow_dipole, b.main_field.allow_dipole);

  const auto &ta = a.trajectory, &tb = b.trajectory;
  d.field("trajectory.rate_Hz", ta.rate_Hz, tb.rate_Hz);
  d.field("trajectory.start_lat_deg", ta.start_lat_deg, tb.start_lat_deg);
  d.field("trajectory.start_lon_deg", ta.start_lon_deg, tb.start_lon_deg);
  d.field("trajectory.start_alt_m", ta.start_alt_m, tb.start_alt_m);
  d.field("trajectory.start_heading_deg", ta.start_heading_deg, tb.start_heading_deg);
  d.field("trajectory.start_speed_m_s", ta.start_speed_m_s, tb.start_speed_m_s);
  d.field("trajectory.max_bank_deg", ta.max_bank_deg, tb.max_bank_deg);
  d.field("trajectory.roll_time_constant_s", ta.roll_time_constant_s, tb.roll_time_constant_s);
  d.field("trajectory.max_flight_path_deg", ta.max_flight_path_deg, tb.max_flight_path_deg);
  d.field("trajectory.max_accel_m_s2", ta.max_accel_m_s2, tb.max_accel_m_s2);
  d.field("trajectory.items.size", ta.items.size(), tb.items.size());
  for (std::size_t i = 0; i < std::min(ta.items.size(), tb.items.size()); ++i) {
    const sim::PlanItem &x = ta.items[i], &y = tb.items[i];
    const std::string p = "trajectory.items[" + std::to_string(i) + "].";
    d.field(p + "type", x.type, y.type);
    d.field(p + "to.absolute", x.to.absolute, y.to.absolute);
    d.field(p + "to.lat_deg", x.to.lat_deg, y.to.lat_deg);
    d.field(p + "to.lon_deg", x.to.lon_deg, y.to.lon_deg);
    d.field(p + "to.north_m", x.to.north_m, y.to.north_m);
    d.field(p + "to.east_m", x.to.east_m, y.to.east_m);
    d.field(p + "alt_m", x.alt_m, y.alt_m);
    d.field(p + "speed_m_s", x.speed_m_s, y.speed_m_s);
    d.field(p + "duration_s", x.duration_s, y.duration_s);
    d.field(p + "heading_deg", x.heading_deg, y.heading_deg);
    d.field(p + "length_m", x.length_m, y.length_m);
    d.field(p + "width_m", x.width_m, y.width_m);
    d.field(p + "line_spacing_m", x.line_spacing_m, y.line_spacing_m);
    d.field(p + "laps", x.laps, y.laps);
    d.field(p + "pitch_deg", x.pitch_deg, y.pitch_deg);
    d.field(p + "roll_deg", x.roll_deg, y.roll_deg);
    d.field(p + "yaw_deg", x.yaw_deg, y.yaw_deg);
    d.field(p + "period_s", x.period_s, y.period_s);
    d.field(p + "cycles", x.cycles, y.cycles);
  }

  d.field("imu.grade", a.imu.grade, b.imu.grade);
  for (const auto& f : imuFieldList()) {
    d.field(std::string("imu.") + f.name, a.imu.errors.*f.member, b.imu.errors.*f.member);
  }

  d.field("map.file", a.map.file, b.map.file);
  d.field("map.levels_m", a.map.levels_m, b.map.levels_m);
  const auto &ma = a.map.synthetic, &mb = b.map.synthetic;
  d.field("map.synthetic.lat0_deg", ma.lat0_deg, mb.lat0_deg);
  d.field("map.synthetic.lon0_deg", ma.lon0_deg, mb.lon0_deg);
  d.field("map.synthetic.extent_north_m", ma.extent_north_m, mb.extent_north_m);
  d.field("map.synthetic.extent_east_m", ma.extent_east_m, mb.extent_east_m);
  d.field("map.synthetic.spacing_m", ma.spacing_m, mb.spacing_m);
  d.field("map.synthetic.alt_m", ma.alt_m, mb.alt_m);
  d.field("map.synthetic.source_depth_m", ma.source_depth_m, mb.source_depth_m);
  d.field("map.synthetic.spectral_exponent", ma.spectral_exponent, mb.spectral_exponent);
  d.field("map.synthetic.rms_nT", ma.rms_nT, mb.rms_nT);
  d.field("map.synthetic.low_activity", ma.low_activity, mb.low_activity);
  d.field("map.synthetic.envelope_scale_m", ma.envelope_scale_m, mb.envelope_scale_m);
  d.field("map.synthetic.dipoles", ma.dipoles, mb.dipoles);
  d.field("map.synthetic.dipole_depth_m", ma.dipole_depth_m, mb.dipole_depth_m);
  d.field("map.synthetic.seed", ma.seed, mb.seed);

  const auto &sa = a.scalar_mag, &sb = b.scalar_mag;
  d.field("scalar_mag.rate_Hz", sa.rate_Hz, sb.rate_Hz);
  d.field("scalar_mag.noise_nT", sa.noise_nT, sb.noise_nT);
  d.field("scalar_mag.temporal_fogm_sigma_nT", sa.temporal_fogm_sigma_nT, sb.temporal_fogm_sigma_nT);
  d.field("scalar_mag.temporal_fogm_tau_s", sa.temporal_fogm_tau_s, sb.temporal_fogm_tau_s);
  d.field("scalar_mag.diurnal_amplitude_nT", sa.diurnal_amplitude_nT, sb.diurnal_amplitude_nT);
  d.field("scalar_mag.diurnal_period_s", sa.diurnal_period_s, sb.diurnal_period_s);
  d.field("scalar_mag.diurnal_phase_deg", sa.diurnal_phase_deg, sb.diurnal_phase_deg);
  d.field("scalar_mag.aircraft_permanent_nT", sa.aircraft_permanent_nT, sb.aircraft_permanent_nT);
  d.field("scalar_mag.aircraft_induced", sa.aircraft_induced, sb.aircraft_induced);
  d.field("scalar_mag.aircraft_eddy_s", sa.aircraft_eddy_s, sb.aircraft_eddy_s);

  d.field("fluxgate.noise_nT", a.fluxgate.noise_nT, b.fluxgate.noise_nT);
  d.field("fluxgate.bias_nT", a.fluxgate.bias_nT, b.fluxgate.bias_nT);

  d.field("baro.rate_Hz", a.baro.rate_Hz, b.baro.rate_Hz);
  d.field("baro.noise_m", a.baro.noise_m, b.baro.noise_m);
  d.field("baro.fogm_sigma_m", a.baro.fogm_sigma_m, b.baro.fogm_sigma_m);
  d.field("baro.fogm_tau_s", a.baro.fogm_tau_s, b.baro.fogm_tau_s);

  const auto &ra = a.terrain, &rb = b.terrain;
  d.field("terrain.cell_m", ra.cell_m, rb.cell_m);
  d.field("terrain.forest_fraction", ra.forest_fraction, rb.forest_fraction);
  d.field("terrain.lake_north_m", ra.lake_north_m, rb.lake_north_m);
  d.field("terrain.lake_east_m", ra.lake_east_m, rb.lake_east_m);
  d.field("terrain.lake_radius_m", ra.lake_radius_m, rb.lake_radius_m);
  d.field("terrain.cloud_fraction", ra.cloud_fraction, rb.cloud_fraction);
  d.field("terrain.seed", ra.seed, rb.seed);

  const auto &pa = a.position_fix, &pb = b.position_fix;
  d.field("position_fix.enabled", pa.enabled, pb.enabled);
  d.field("position_fix.rate_Hz", pa.rate_Hz, pb.rate_Hz);
  d.field("position_fix.sigma_m", pa.sigma_m, pb.sigma_m);
  d.field("position_fix.sigma_vertical_m", pa.sigma_vertical_m, pb.sigma_vertical_m);
  d.field("position_fix.latency_s", pa.latency_s, pb.latency_s);
  d.field("position_fix.outage_over_water", pa.outage_over_water, pb.outage_over_water);
  d.field("position_fix.outage_over_forest", pa.outage_over_forest, pb.outage_over_forest);
  d.field("position_fix.outage_under_cloud", pa.outage_under_cloud, pb.outage_under_cloud);

  const auto &ca = a.camera, &cb = b.camera;
  d.field("camera.enabled", ca.enabled, cb.enabled);
  d.field("camera.rate_Hz", ca.rate_Hz, cb.rate_Hz);
  d.field("camera.width", ca.width, cb.width);
  d.field("camera.height", ca.height, cb.height);
  d.field("camera.hfov_deg", ca.hfov_deg, cb.hfov_deg);
  d.field("camera.distortion", ca.distortion, cb.distortion);
  d.field("camera.calibration_file", ca.calibration_file, cb.calibration_file);
  d.field("camera.lever_arm_m", ca.lever_arm_m, cb.lever_arm_m);
  d.field("camera.mount_roll_deg", ca.mount_roll_deg, cb.mount_roll_deg);
  d.field("camera.mount_pitch_deg", ca.mount_pitch_deg, cb.mount_pitch_deg);
  d.field("camera.mount_yaw_deg", ca.mount_yaw_deg, cb.mount_yaw_deg);
  d.field("camera.noise_dn", ca.noise_dn, cb.noise_dn);
  d.field("camera.blur_px", ca.blur_px, cb.blur_px);
  d.field("camera.gain_sigma", ca.gain_sigma, cb.gain_sigma);
  d.field("camera.latency_s", ca.latency_s, cb.latency_s);
  d.field("camera.reference_gsd_m", ca.reference_gsd_m, cb.reference_gsd_m);
  d.field("camera.tile_px", ca.tile_px, cb.tile_px);
  d.field("camera.terrain_h_m", ca.terrain_h_m, cb.terrain_h_m);
  d.field("camera.reference_seed", ca.reference_seed, cb.reference_seed);
  return d.names();
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + " ";
  return s;
}

// --------------------------------------------------------------- helpers ---

sim::PlanItem offsetItem(sim::PlanItemType type, double north_m, double east_m) {
  sim::PlanItem item;
  item.type = type;
  item.to.north_m = north_m;
  item.to.east_m = east_m;
  return item;
}

sim::PlanItem absoluteItem(sim::PlanItemType type, double lat_deg, double lon_deg) {
  sim::PlanItem item;
  item.type = type;
  item.to.absolute = true;
  item.to.lat_deg = lat_deg;
  item.to.lon_deg = lon_deg;
  return item;
}

/// The default scenario with one plan item of each type.
sim::Scenario defaultsWithEveryItemType() {
  using T = sim::PlanItemType;
  sim::Scenario s;
  s.trajectory.items.push_back(absoluteItem(T::kWaypoint, 39.1, -95.4));
  sim::PlanItem straight;
  straight.type = T::kStraight;
  s.trajectory.items.push_back(straight);
  s.trajectory.items.push_back(offsetItem(T::kRacetrack, 0.0, 0.0));
  s.trajectory.items.push_back(offsetItem(T::kSurvey, -1000.0, 2000.0));
  s.trajectory.items.push_back(absoluteItem(T::kCalibrationBox, 39.0, -95.5));
  return s;
}

std::size_t lineCount(const std::string& s) {
  return s.empty() ? 0 : static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')) + 1;
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

/// The error message of parsing `text` (empty if it parsed).
std::string errorOf(const std::string& text, const std::string& source = "x.yaml") {
  const auto r = parseScenario(text, source);
  return r ? std::string() : r.error().message;
}

constexpr const char* kOneWaypoint = "trajectory:\n"
                                     "  items:\n"
                                     "    - {type: waypoint, north_m: 1000, east_m: 0}\n";

// A scenario with every section. The imu override comes before `grade`.
constexpr const char* kFullScenario = R"(
name: survey-north
seed: 18446744073709551615
year: 2027.25
duration_s: 1800
truth_rate_Hz: 20
main_field:
  name: wmm2020
  dir: /opt/magnetic
  allow_dipole: true
trajectory:
  rate_Hz: 200
  start_lat_deg: 45.5
  start_lon_deg: -73.25
  start_alt_m: 1200
  start_heading_deg: 90
  start_speed_m_s: 70
  max_bank_deg: 30
  roll_time_constant_s: 0.5
  max_flight_path_deg: 4
  max_accel_m_s2: 0.75
  items:
    - type: waypoint
      lat_deg: 45.6
      lon_deg: -73.1
      alt_m: 1500
    - {type: straight, duration_s: 120, speed_m_s: 80}
    - type: racetrack
      north_m: 2000
      east_m: -500
      heading_deg: 45
      length_m: 8000
      width_m: 3000
      laps: 3
    - type: survey
      north_m: -1000
      east_m: 250
      length_m: 10000
      width_m: 4000
      line_spacing_m: 500
    - type: calibration_box
      lat_deg: 45.4
      lon_deg: -73.3
      pitch_deg: 4
      roll_deg: 12
      yaw_deg: 3
      period_s: 8
      cycles: 2
imu:
  gyro_arw_deg_per_rt_hr: 0.2
  grade: consumer
map:
  file: maps/north.h5
  levels_m: [300, 600.5]
  synthetic:
    rms_nT: 150
    dipoles: 6
    seed: 99
scalar_mag:
  rate_Hz: 10
  noise_nT: 0.1
  aircraft_permanent_nT: [1, 2, 3]
fluxgate:
  noise_nT: 2
  bias_nT: [-1, 0, 1.5]
baro:
  rate_Hz: 5
  fogm_tau_s: 900
terrain:
  forest_fraction: 0.3
  lake_radius_m: 0
  seed: 11
position_fix:
  enabled: false
  rate_Hz: 2
  latency_s: 0.1
  outage_under_cloud: false
)";

}  // namespace

// ------------------------------------------------------------------ tests ---

TEST(ScenarioFileTest, FullScenarioParsesToTheGivenValues) {
  const auto r = parseScenario(kFullScenario, "full.yaml");
  ASSERT_TRUE(r) << r.error().message;
  const sim::Scenario& s = *r;
  EXPECT_EQ(s.name, "survey-north");
  EXPECT_EQ(s.seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(s.year, 2027.25);
  EXPECT_EQ(s.duration_s, 1800.0);
  EXPECT_EQ(s.truth_rate_Hz, 20.0);
  EXPECT_EQ(s.main_field.name, "wmm2020");
  EXPECT_EQ(s.main_field.dir, "/opt/magnetic");
  EXPECT_TRUE(s.main_field.allow_dipole);
  EXPECT_EQ(s.trajectory.rate_Hz, 200.0);
  EXPECT_EQ(s.trajectory.start_lon_deg, -73.25);
  EXPECT_EQ(s.trajectory.max_accel_m_s2, 0.75);

  ASSERT_EQ(s.trajectory.items.size(), 5u);
  const auto& wp = s.trajectory.items[0];
  EXPECT_EQ(wp.type, sim::PlanItemType::kWaypoint);
  EXPECT_TRUE(wp.to.absolute);
  EXPECT_EQ(wp.to.lat_deg, 45.6);
  EXPECT_EQ(wp.to.lon_deg, -73.1);
  EXPECT_EQ(wp.alt_m, 1500.0);
  EXPECT_EQ(wp.speed_m_s, 60.0);  // default
  const auto& straight = s.trajectory.items[1];
  EXPECT_EQ(straight.type, sim::PlanItemType::kStraight);
  EXPECT_EQ(straight.duration_s, 120.0);
  EXPECT_EQ(straight.speed_m_s, 80.0);
  const auto& rt = s.trajectory.items[2];
  EXPECT_EQ(rt.type, sim::PlanItemType::kRacetrack);
  EXPECT_FALSE(rt.to.absolute);
  EXPECT_EQ(rt.to.north_m, 2000.0);
  EXPECT_EQ(rt.to.east_m, -500.0);
  EXPECT_EQ(rt.laps, 3);
  EXPECT_EQ(rt.width_m, 3000.0);
  EXPECT_EQ(s.trajectory.items[3].type, sim::PlanItemType::kSurvey);
  EXPECT_EQ(s.trajectory.items[3].line_spacing_m, 500.0);
  const auto& box = s.trajectory.items[4];
  EXPECT_EQ(box.type, sim::PlanItemType::kCalibrationBox);
  EXPECT_TRUE(box.to.absolute);
  EXPECT_EQ(box.roll_deg, 12.0);
  EXPECT_EQ(box.cycles, 2);

  // Consumer preset, with the ARW override that precedes `grade` in the file.
  const ins::ImuErrorModel consumer = ins::consumerMems();
  EXPECT_EQ(s.imu.grade, "consumer");
  EXPECT_EQ(s.imu.errors.gyro_arw_deg_per_rt_hr, 0.2);
  EXPECT_EQ(s.imu.errors.gyro_bias_turn_on_deg_per_hr, consumer.gyro_bias_turn_on_deg_per_hr);
  EXPECT_EQ(s.imu.errors.accel_bias_tau_s, 300.0);
  EXPECT_NE(consumer.gyro_arw_deg_per_rt_hr, 0.2);

  EXPECT_EQ(s.map.file, "maps/north.h5");
  EXPECT_EQ(s.map.levels_m, (std::vector<double>{300.0, 600.5}));
  EXPECT_EQ(s.map.synthetic.rms_nT, 150.0);
  EXPECT_EQ(s.map.synthetic.dipoles, 6);
  EXPECT_EQ(s.map.synthetic.seed, 99u);
  EXPECT_EQ(s.scalar_mag.noise_nT, 0.1);
  EXPECT_EQ(s.scalar_mag.aircraft_permanent_nT, (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(s.scalar_mag.aircraft_induced, sim::ScalarMagOptions{}.aircraft_induced);
  EXPECT_EQ(s.fluxgate.noise_nT, 2.0);
  EXPECT_EQ(s.fluxgate.bias_nT, (std::vector<double>{-1.0, 0.0, 1.5}));
  EXPECT_EQ(s.baro.rate_Hz, 5.0);
  EXPECT_EQ(s.baro.fogm_tau_s, 900.0);
  EXPECT_EQ(s.baro.noise_m, 0.5);  // default
  EXPECT_EQ(s.terrain.forest_fraction, 0.3);
  EXPECT_EQ(s.terrain.lake_radius_m, 0.0);
  EXPECT_EQ(s.terrain.seed, 11u);
  EXPECT_FALSE(s.position_fix.enabled);
  EXPECT_EQ(s.position_fix.rate_Hz, 2.0);
  EXPECT_EQ(s.position_fix.latency_s, 0.1);
  EXPECT_FALSE(s.position_fix.outage_under_cloud);
  EXPECT_TRUE(s.position_fix.outage_over_water);
}

TEST(ScenarioFileTest, AlmostEmptyFileGivesTheStructDefaults) {
  const auto r = parseScenario(kOneWaypoint, "min.yaml");
  ASSERT_TRUE(r) << r.error().message;
  sim::Scenario expected;
  expected.trajectory.items.push_back(offsetItem(sim::PlanItemType::kWaypoint, 1000.0, 0.0));
  const auto diff = differences(*r, expected);
  EXPECT_TRUE(diff.empty()) << joined(diff);
  // Spot checks against literal values, in case the defaults and the parser agree wrongly.
  EXPECT_EQ(r->imu.grade, "navigation");
  EXPECT_EQ(r->imu.errors.gyro_arw_deg_per_rt_hr, 0.002);
  EXPECT_EQ(r->trajectory.rate_Hz, 400.0);
  EXPECT_EQ(r->main_field.name, "wmm2025");
  EXPECT_EQ(r->scalar_mag.aircraft_induced.size(), 9u);
  EXPECT_TRUE(r->map.levels_m.empty());
  EXPECT_FALSE(r->trajectory.items[0].to.absolute);
  EXPECT_EQ(r->trajectory.items[0].to.north_m, 1000.0);
}

TEST(ScenarioFileTest, RoundTripOfTheDefaultsWithEveryItemType) {
  const sim::Scenario s = defaultsWithEveryItemType();
  const std::string text = scenarioToYaml(s);
  const auto r = parseScenario(text, "roundtrip.yaml");
  ASSERT_TRUE(r) << r.error().message << "\n" << text;
  const auto diff = differences(*r, s);
  EXPECT_TRUE(diff.empty()) << joined(diff) << "\n" << text;
  EXPECT_TRUE(contains(text, "gyro_arw_deg_per_rt_hr: 0.002")) << text;
  EXPECT_TRUE(contains(text, "    - type: calibration_box\n")) << text;
}

TEST(ScenarioFileTest, RoundTripOfOddValuesIsExact) {
  using T = sim::PlanItemType;
  sim::Scenario s;
  const double third = 1.0 / 3.0;
  s.name = "odd \"quoted\" name: with # and \\ and\ttab";
  s.seed = std::numeric_limits<std::uint64_t>::max() - 12345;
  s.year = 2025.0 + third;
  s.duration_s = 1e5 * third;
  s.truth_rate_Hz = 400.0 / 3.0;
  s.main_field = {"emm2017", "/a b/c: d", true};
  auto& t = s.trajectory;
  t.rate_Hz = 400.0;
  t.start_lat_deg = -third * 100.0;
  t.start_lon_deg = 179.99999999999997;
  t.start_alt_m = -12.000000000000002;
  t.start_heading_deg = 359.9 + 1e-12;
  t.start_speed_m_s = 2.0 / 3.0;
  t.max_bank_deg = 60.0;
  t.roll_time_constant_s = 1e-7;
  t.max_flight_path_deg = 30.0 * third;
  t.max_accel_m_s2 = 5e-324;  // the smallest subnormal
  sim::PlanItem wp = absoluteItem(T::kWaypoint, third, -third);
  wp.alt_m = 1234.5678901234567;
  wp.speed_m_s = 55.5 + third;
  sim::PlanItem straight;
  straight.type = T::kStraight;
  straight.duration_s = 0.1 + 0.2;
  straight.alt_m = -third;
  sim::PlanItem rt = offsetItem(T::kRacetrack, 1e-300, -1e300);
  rt.heading_deg = -third;
  rt.length_m = 7000.0 + third;
  rt.width_m = 1999.9999999999998;
  rt.laps = 7;
  sim::PlanItem survey = offsetItem(T::kSurvey, third, 2.0 * third);
  survey.length_m = 1e4 * third;
  survey.width_m = 3000.0 + third;
  survey.line_spacing_m = 100.0 * third;
  sim::PlanItem box = absoluteItem(T::kCalibrationBox, -85.0, 180.0);
  box.heading_deg = 12.0 * third;
  box.length_m = 4000.0 * third;
  box.pitch_deg = third;
  box.roll_deg = 0.0;
  box.yaw_deg = 2.0 * third;
  box.period_s = 7.0 * third;
  box.cycles = 0;
  t.items = {wp, straight, rt, survey, box};

  s.imu.grade = "tactical";
  double k = 1.0;
  for (const auto& f : imuFieldList()) s.imu.errors.*f.member = (k += 1.0) * third;

  s.map.file = "maps/odd map.h5";
  s.map.levels_m = {third, 2.0 * third, 1e9 * third};
  auto& m = s.map.synthetic;
  m.lat0_deg = 84.99999999999999;
  m.lon0_deg = -180.0;
  m.extent_north_m = 1e4 * third;
  m.extent_east_m = 2e4 * third;
  m.spacing_m = 10.0 * third;
  m.alt_m = -third;
  m.source_depth_m = 0.0;
  m.spectral_exponent = -third;
  m.rms_nT = 1e-3 * third;
  m.low_activity = third;
  m.envelope_scale_m = 5e3 * third;
  m.dipoles = 0;
  m.dipole_depth_m = 1e3 * third;
  m.seed = 0;

  auto& sm = s.scalar_mag;
  sm.rate_Hz = 400.0 / 7.0;
  sm.noise_nT = 0.0;
  sm.temporal_fogm_sigma_nT = third;
  sm.temporal_fogm_tau_s = 600.0 * third;
  sm.diurnal_amplitude_nT = 10.0 * third;
  sm.diurnal_period_s = 86400.0 * third;
  sm.diurnal_phase_deg = -720.0 * third;
  sm.aircraft_permanent_nT = {third, -third, 1e-320};
  for (double& x : sm.aircraft_induced) x *= third;
  for (double& x : sm.aircraft_eddy_s) x *= -third;
  s.fluxgate.noise_nT = 3.0 * third;
  s.fluxgate.bias_nT = {-0.0, third, -2.0 * third};
  s.baro = {400.0, third, 0.0, 1800.0 * third};
  auto& tr = s.terrain;
  tr.cell_m = 50.0 * third;
  tr.forest_fraction = 1.0;
  tr.lake_north_m = -6000.0 * third;
  tr.lake_east_m = 14000.0 * third;
  tr.lake_radius_m = 2500.0 * third;
  tr.cloud_fraction = third;
  tr.seed = 1ull << 63;
  auto& pf = s.position_fix;
  pf.enabled = false;
  pf.rate_Hz = 0.5;
  pf.sigma_m = third;
  pf.sigma_vertical_m = 2.0 * third;
  pf.latency_s = 0.0;
  pf.outage_over_water = false;
  pf.outage_over_forest = true;
  pf.outage_under_cloud = false;
  auto& cam = s.camera;
  cam.enabled = true;
  cam.rate_Hz = 400.0 / 3.0;
  cam.width = 1;
  cam.height = 7;
  cam.hfov_deg = 100.0 * third;
  cam.distortion = {-third, third, 1e-9 * third, -0.0, 5e-324};
  cam.calibration_file = "calib/odd cam: \"x\".yaml";
  cam.lever_arm_m = {third, -2.0 * third, 0.0};
  cam.mount_roll_deg = -third;
  cam.mount_pitch_deg = 1e3 * third;
  cam.mount_yaw_deg = -720.0;
  cam.noise_dn = 0.0;
  cam.blur_px = third;
  cam.gain_sigma = 1e-3 * third;
  cam.latency_s = 0.0;
  cam.reference_gsd_m = 0.1 * third;
  cam.tile_px = 16;
  cam.terrain_h_m = -third;
  cam.reference_seed = std::numeric_limits<std::uint64_t>::max();

  const std::string text = scenarioToYaml(s);
  const auto r = parseScenario(text, "odd.yaml");
  ASSERT_TRUE(r) << r.error().message << "\n" << text;
  const auto diff = differences(*r, s);
  EXPECT_TRUE(diff.empty()) << joined(diff) << "\n" << text;
  EXPECT_TRUE(contains(text, "truth_rate_Hz: 133.33333333333334\n")) << text;
  // Written text reads back to the same text.
  EXPECT_EQ(scenarioToYaml(*r), text);
}

TEST(ScenarioFileTest, ComparisonHelperSeesEveryChange) {
  // The round-trip tests rely on differences(); it must not be blind.
  const sim::Scenario a = defaultsWithEveryItemType();
  sim::Scenario b = a;
  b.imu.errors.gyro_bias_tau_s += 1.0;
  b.trajectory.items[4].cycles += 1;
  b.fluxgate.bias_nT[2] = 0.0;
  const auto diff = differences(a, b);
  EXPECT_EQ(diff, (std::vector<std::string>{"trajectory.items[4].cycles", "imu.gyro_bias_tau_s", "fluxgate.bias_nT"}));
}

TEST(ScenarioFileTest, ImuFieldListIsComplete) {
  // ins::ImuErrorModel is a plain struct of doubles; a field added to it must
  // be added to imuFieldList() here and to the reader's table.
  EXPECT_EQ(sizeof(ins::ImuErrorModel), imuFieldList().size() * sizeof(double));
  ins::ImuErrorModel m = ins::perfect();
  for (const auto& f : imuFieldList()) {
    m.*f.member = 1.5;
    const std::string text = std::string(kOneWaypoint) + "imu:\n  grade: perfect\n  " + f.name + ": 1.5\n";
    const auto r = parseScenario(text, "imu.yaml");
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->imu.errors.*f.member, 1.5) << f.name;
  }
}

TEST(ScenarioFileTest, FiveMistakesGiveOneErrorWithFiveLines) {
  const std::string text = R"(
trajectory:
  items:
    - {type: waypoint, north_m: 0, east_m: 0}
    - {type: waypoint, alt_m: 500}
    - {type: waypoint, lat_deg: 39, lon_deg: -95, laps: 2}
    - {type: straight, speed_m_s: -3}
map:
  synthetic:
    rms_nt: 100
imu:
  gyro_arw_deg_per_rt_hr: fast
)";
  const std::string e = errorOf(text, "scenarios/x.yaml");
  EXPECT_EQ(lineCount(e), 5u) << e;
  EXPECT_TRUE(contains(e, "scenarios/x.yaml: trajectory.items[1]: a waypoint needs a position: lat_deg + lon_deg or "
                          "north_m + east_m\n"))
      << e;
  EXPECT_TRUE(contains(e, "scenarios/x.yaml: trajectory.items[2].laps: does not apply to a waypoint item (a waypoint "
                          "takes type, lat_deg, lon_deg, north_m, east_m, alt_m, speed_m_s)\n"))
      << e;
  EXPECT_TRUE(contains(e, "scenarios/x.yaml: trajectory.items[3].speed_m_s: must be > 0 (got -3)\n")) << e;
  EXPECT_TRUE(contains(e, "scenarios/x.yaml: map.synthetic.rms_nt: unknown key (expected lat0_deg, lon0_deg, "
                          "extent_north_m, extent_east_m, spacing_m, alt_m, source_depth_m, spectral_exponent, rms_nT, "
                          "low_activity, envelope_scale_m, dipoles, dipole_depth_m, seed)\n"))
      << e;
  EXPECT_TRUE(contains(e, "scenarios/x.yaml: imu.gyro_arw_deg_per_rt_hr: 'fast' is not a number")) << e;
}

TEST(ScenarioFileTest, UnknownKeyInAnItemListsThatTypesKeys) {
  const std::string e = errorOf("trajectory:\n  items:\n    - {type: straight}\n    - {type: straight}\n"
                                "    - {type: survey, north_m: 0, east_m: 0, lenght_m: 5}\n");
  EXPECT_EQ(e, "x.yaml: trajectory.items[2].lenght_m: unknown key (expected type, lat_deg, lon_deg, north_m, east_m, "
               "alt_m, speed_m_s, heading_deg, length_m, width_m, line_spacing_m)");
}

TEST(ScenarioFileTest, UnknownGradeIsRefused) {
  const std::string e = errorOf(std::string(kOneWaypoint) + "imu:\n  grade: superb\n");
  EXPECT_EQ(e, "x.yaml: imu.grade: unknown grade 'superb' (expected one of consumer, tactical, navigation, perfect)");
}

TEST(ScenarioFileTest, ItemWithoutTypeIsRefused) {
  const std::string e = errorOf("trajectory:\n  items:\n    - {north_m: 0, east_m: 0}\n");
  EXPECT_EQ(e, "x.yaml: trajectory.items[0].type: required key is missing (expected one of waypoint, straight, "
               "racetrack, survey, calibration_box)");
  EXPECT_TRUE(contains(errorOf("trajectory:\n  items:\n    - {type: circle, north_m: 0, east_m: 0}\n"),
                       "trajectory.items[0].type: unknown item type 'circle' (expected one of waypoint,"));
}

TEST(ScenarioFileTest, BothPositionPairsAreRefused) {
  const std::string e = errorOf(
      "trajectory:\n  items:\n    - {type: racetrack, lat_deg: 39, lon_deg: -95, north_m: 0, east_m: 0}\n");
  EXPECT_EQ(e, "x.yaml: trajectory.items[0]: the position is lat_deg + lon_deg or north_m + east_m, not both");
  EXPECT_EQ(errorOf("trajectory:\n  items:\n    - {type: waypoint, lat_deg: 39}\n"),
            "x.yaml: trajectory.items[0]: incomplete position: lat_deg + lon_deg are given together (lon_deg is "
            "missing)");
  EXPECT_EQ(errorOf("trajectory:\n  items:\n    - {type: straight, north_m: 5}\n"),
            "x.yaml: trajectory.items[0].north_m: does not apply to a straight item (a straight takes type, alt_m, "
            "speed_m_s, duration_s)");
}

TEST(ScenarioFileTest, RatesMustDivideTheImuRate) {
  const std::string e = errorOf(std::string(kOneWaypoint) +
                                "baro:\n  rate_Hz: 7\nscalar_mag:\n  rate_Hz: 800\nposition_fix:\n  rate_Hz: 0\n");
  EXPECT_EQ(lineCount(e), 3u) << e;
  EXPECT_TRUE(contains(e, "x.yaml: baro.rate_Hz: must divide trajectory.rate_Hz into a whole number of IMU samples "
                          "(got 400 / 7 = 57.142857142857146)"))
      << e;
  EXPECT_TRUE(contains(e, "x.yaml: scalar_mag.rate_Hz: must not exceed trajectory.rate_Hz (got 800 > 400)")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: position_fix.rate_Hz: must be in [0.001, 10000] (got 0)")) << e;
  // 400 / 3 Hz: exactly 3 IMU samples apart, within 1e-9.
  EXPECT_EQ(errorOf(std::string(kOneWaypoint) + "truth_rate_Hz: 133.33333333333334\n"), "");
}

TEST(ScenarioFileTest, RangesListsAndTypesAreChecked) {
  const std::string text = std::string(kOneWaypoint) + R"(
seed: -1
duration_s: -1
trajectory:
  max_bank_deg: 75
  start_lat_deg: 86
scalar_mag:
  aircraft_induced: [1, 2, 3]
fluxgate:
  bias_nT: [1, x, 3]
terrain:
  forest_fraction: 1.5
position_fix:
  enabled: perhaps
)";
  // `trajectory` twice: the second is a duplicate key.
  const std::string e = errorOf(text);
  EXPECT_TRUE(contains(e, "x.yaml: trajectory: duplicate key")) << e;
  const std::string fixed = std::string(R"(
seed: -1
duration_s: -1
trajectory:
  max_bank_deg: 75
  start_lat_deg: 86
  items:
    - {type: survey, lat_deg: 39, lon_deg: -181, width_m: 500, line_spacing_m: 1000, laps: 2}
scalar_mag:
  aircraft_induced: [1, 2, 3]
fluxgate:
  bias_nT: [1, x, 3]
terrain:
  forest_fraction: 1.5
position_fix:
  enabled: perhaps
)");
  const std::string f = errorOf(fixed);
  EXPECT_TRUE(contains(f, "x.yaml: seed: '-1' is not an unsigned 64-bit integer\n")) << f;
  EXPECT_TRUE(contains(f, "x.yaml: duration_s: must be >= 0 (got -1)\n")) << f;
  EXPECT_TRUE(contains(f, "x.yaml: trajectory.max_bank_deg: must be in (0, 60] (got 75)\n")) << f;
  EXPECT_TRUE(contains(f, "x.yaml: trajectory.start_lat_deg: must be in [-85, 85] (got 86)\n")) << f;
  EXPECT_TRUE(contains(f, "x.yaml: trajectory.items[0].lon_deg: must be in [-180, 180] (got -181)\n")) << f;
  EXPECT_TRUE(contains(f, "x.yaml: trajectory.items[0].laps: does not apply to a survey item")) << f;
  EXPECT_TRUE(contains(f, "x.yaml: trajectory.items[0].width_m: a survey needs width_m >= line_spacing_m (got 500 < "
                          "1000)"))
      << f;
  EXPECT_TRUE(contains(f, "x.yaml: scalar_mag.aircraft_induced: must have 9 entries (got 3)\n")) << f;
  EXPECT_TRUE(contains(f, "x.yaml: fluxgate.bias_nT[1]: 'x' is not a number\n")) << f;
  EXPECT_TRUE(contains(f, "x.yaml: terrain.forest_fraction: must be in [0, 1] (got 1.5)\n")) << f;
  EXPECT_TRUE(contains(f, "x.yaml: position_fix.enabled: 'perhaps' is not true or false")) << f;
  EXPECT_EQ(lineCount(f), 11u) << f;
}

// GIVEN an IMU error, a sensor rate and a latency that are numbers but not
// ones a run can use (1e300 deg/h squares to infinity; 1e-300 Hz is a period
// of 1e300 s, 1e300 s a latency, neither a time in int64 nanoseconds) THEN
// each is refused with its key and its range.
TEST(ScenarioFileTest, ImuErrorsRatesAndLatenciesAreBounded) {
  const std::string e = errorOf(std::string(kOneWaypoint) +
                                "imu:\n  gyro_bias_turn_on_deg_per_hr: 1e300\n  accel_misalignment_mrad: 1000\n"
                                "baro:\n  rate_Hz: 1e-300\nposition_fix:\n  latency_s: 1e300\n"
                                "camera:\n  latency_s: 61\ntruth_rate_Hz: 1e300\n");
  EXPECT_TRUE(contains(e, "x.yaml: imu.gyro_bias_turn_on_deg_per_hr: must be in [0, 1e+05] (got 1e+300)")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: imu.accel_misalignment_mrad: must be in [0, 100] (got 1000)")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: baro.rate_Hz: must be in [0.001, 10000] (got 1e-300)")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: position_fix.latency_s: must be in [0, 60] (got 1e+300)")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.latency_s: must be in [0, 60] (got 61)")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: truth_rate_Hz: must be in [0.001, 10000] (got 1e+300)")) << e;
}

TEST(ScenarioFileTest, CameraSection) {
  const auto r = parseScenario(std::string(kOneWaypoint) + R"(
camera:
  enabled: true
  rate_Hz: 2
  width: 800
  height: 600
  hfov_deg: 45
  distortion: [-0.1, 0.02, 0.001, -0.002, 0.0]
  lever_arm_m: [2, 0.1, 0.6]
  mount_pitch_deg: -2.5
  noise_dn: 1.5
  blur_px: 0
  tile_px: 256
  reference_seed: 99
)",
                               "x.yaml");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->camera.enabled);
  EXPECT_EQ(r->camera.rate_Hz, 2.0);
  EXPECT_EQ(r->camera.width, 800);
  EXPECT_EQ(r->camera.height, 600);
  EXPECT_EQ(r->camera.hfov_deg, 45.0);
  EXPECT_EQ(r->camera.distortion, (std::vector<double>{-0.1, 0.02, 0.001, -0.002, 0.0}));
  EXPECT_EQ(r->camera.lever_arm_m, (std::vector<double>{2.0, 0.1, 0.6}));
  EXPECT_EQ(r->camera.mount_pitch_deg, -2.5);
  EXPECT_EQ(r->camera.noise_dn, 1.5);
  EXPECT_EQ(r->camera.blur_px, 0.0);
  EXPECT_EQ(r->camera.tile_px, 256);
  EXPECT_EQ(r->camera.reference_seed, 99u);
  EXPECT_EQ(r->camera.gain_sigma, sim::CameraOptions{}.gain_sigma);  // unset keys keep their defaults

  const std::string e = errorOf(std::string(kOneWaypoint) + R"(
camera:
  enabled: yes please
  rate_Hz: 3
  width: 0
  height: 480.5
  hfov_deg: 170
  distortion: [0.1, 0.0]
  lever_arm_m: [1, 2, z]
  noise_dn: -1
  reference_gsd_m: 0
  tile_px: 8
  zoom: 2
)");
  EXPECT_TRUE(contains(e, "x.yaml: camera.enabled: 'yes please' is not true or false\n")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.rate_Hz: must divide trajectory.rate_Hz into a whole number of IMU samples "
                          "(got 400 / 3 = 133.33333333333334)"))
      << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.width: must be >= 1 (got 0)\n")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.height: '480.5' is not an integer\n")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.hfov_deg: must be in (1, 170) (got 170)\n")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.distortion: must have 5 entries (got 2)\n")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.lever_arm_m[2]: 'z' is not a number\n")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.noise_dn: must be >= 0 (got -1)\n")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.reference_gsd_m: must be > 0 (got 0)\n")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.tile_px: must be in [16, 8192] (got 8)\n")) << e;
  EXPECT_TRUE(contains(e, "x.yaml: camera.zoom: unknown key (expected enabled, rate_Hz, width, height")) << e;
  EXPECT_EQ(lineCount(e), 11u) << e;
}

TEST(ScenarioFileTest, TrajectoryNeedsAnItem) {
  EXPECT_EQ(errorOf(""), "x.yaml: trajectory.items: the trajectory needs at least one plan item");
  EXPECT_EQ(errorOf("trajectory:\n  items: []\n"),
            "x.yaml: trajectory.items: the trajectory needs at least one plan item");
  EXPECT_EQ(errorOf("- 1\n- 2\n"), "x.yaml: the document is not a mapping of scenario sections (got '[1, 2]')");
}

class ScenarioFileOnDiskTest : public ::testing::Test {
 protected:
  std::string path_ = (std::filesystem::temp_directory_path() /
                       ("magvis_scenario_file_test_" + std::to_string(::getpid()) + ".yaml"))
                          .string();
  void write(const std::string& text) { std::ofstream(path_) << text; }
  void TearDown() override { std::remove(path_.c_str()); }
};

TEST_F(ScenarioFileOnDiskTest, ReadsAFile) {
  write(kFullScenario);
  const auto r = readScenario(path_);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->name, "survey-north");
  EXPECT_EQ(r->trajectory.items.size(), 5u);
}

TEST_F(ScenarioFileOnDiskTest, ProblemsNameTheFile) {
  write(std::string(kOneWaypoint) + "baro:\n  noise_m: -1\n");
  const auto r = readScenario(path_);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, path_ + ": baro.noise_m: must be >= 0 (got -1)");
}

TEST_F(ScenarioFileOnDiskTest, MissingFileIsAnErrorNamingIt) {
  const auto r = readScenario("/nonexistent/magvis/scenario.yaml");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "/nonexistent/magvis/scenario.yaml: cannot open the scenario file (No such file or "
                               "directory)");
}

TEST_F(ScenarioFileOnDiskTest, InvalidYamlSyntaxIsAnErrorNamingIt) {
  write("trajectory:\n  items: [1, 2\n");
  const auto r = readScenario(path_);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message.rfind(path_ + ": invalid YAML at line ", 0), 0u) << r.error().message;
  EXPECT_EQ(lineCount(r.error().message), 1u);
}

}  // namespace magvis::config
