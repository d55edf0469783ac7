#include "magvis/config/scenario_file.hpp"

#include <cmath>
#include <optional>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

#include "magvis/config/schema.hpp"
#include "magvis/config/sections.hpp"

namespace magvis::config {

namespace {

using sim::PlanItemType;

constexpr Range kLatitude{-85.0, 85.0, false, false};
constexpr Range kLongitude{-180.0, 180.0, false, false};
constexpr Range kBank{0.0, 60.0, true, false};
constexpr Range kFlightPath{0.0, 30.0, true, false};
// Sensor rates and latencies become int64-nanosecond times (a period of
// 1 / 1e-300 Hz is not one); 10 kHz bounds the engine's history too.
constexpr Range kRate{1e-3, 1e4, false, false};
constexpr Range kLatency{0.0, 60.0, false, false};

// ---------------------------------------------------------- plan items ---

/// Bit of a plan item type in Field::variants.
constexpr unsigned typeBit(PlanItemType t) { return 1u << static_cast<unsigned>(t); }
constexpr unsigned kAllTypes = typeBit(PlanItemType::kWaypoint) | typeBit(PlanItemType::kStraight) |
                               typeBit(PlanItemType::kRacetrack) | typeBit(PlanItemType::kSurvey) |
                               typeBit(PlanItemType::kCalibrationBox);
constexpr unsigned kPositioned = kAllTypes & ~typeBit(PlanItemType::kStraight);
constexpr unsigned kOriented = typeBit(PlanItemType::kRacetrack) | typeBit(PlanItemType::kSurvey) |
                               typeBit(PlanItemType::kCalibrationBox);
constexpr unsigned kBox = typeBit(PlanItemType::kCalibrationBox);

struct TypeName {
  PlanItemType type;
  const char* name;
};
constexpr TypeName kTypeNames[] = {
    {PlanItemType::kWaypoint, "waypoint"},
    {PlanItemType::kStraight, "straight"},
    {PlanItemType::kRacetrack, "racetrack"},
    {PlanItemType::kSurvey, "survey"},
    {PlanItemType::kCalibrationBox, "calibration_box"},
};
constexpr const char* kTypeList = "waypoint, straight, racetrack, survey, calibration_box";

const char* typeName(PlanItemType t) {
  for (const auto& n : kTypeNames) {
    if (n.type == t) return n.name;
  }
  return "?";
}

std::optional<PlanItemType> typeFromName(const std::string& name) {
  for (const auto& n : kTypeNames) {
    if (name == n.name) return n.type;
  }
  return std::nullopt;
}

const Fields<sim::Scenario>& scenarioFields() {
  using S = sim::Scenario;
  static const Fields<S> f{
      {"name", &S::name},
      {"seed", &S::seed},
      {"year", &S::year},
      {"duration_s", &S::duration_s, kNonNegative},
      {"truth_rate_Hz", &S::truth_rate_Hz, kRate},
  };
  return f;
}

const Fields<sim::TrajectoryOptions>& trajectoryFields() {
  using S = sim::TrajectoryOptions;
  static const Fields<S> f{
      {"rate_Hz", &S::rate_Hz, kRate},
      {"start_lat_deg", &S::start_lat_deg, kLatitude},
      {"start_lon_deg", &S::start_lon_deg, kLongitude},
      {"start_alt_m", &S::start_alt_m},
      {"start_heading_deg", &S::start_heading_deg},
      {"start_speed_m_s", &S::start_speed_m_s, kPositive},
      {"max_bank_deg", &S::max_bank_deg, kBank},
      {"roll_time_constant_s", &S::roll_time_constant_s, kPositive},
      {"max_flight_path_deg", &S::max_flight_path_deg, kFlightPath},
      {"max_accel_m_s2", &S::max_accel_m_s2, kPositive},
  };
  return f;
}

/// The position keys of a plan item (its `to`, written inline).
const Fields<sim::PlanPoint>& pointFields() {
  using S = sim::PlanPoint;
  static const Fields<S> f{
      {"lat_deg", &S::lat_deg, kLatitude, 0, kPositioned},
      {"lon_deg", &S::lon_deg, kLongitude, 0, kPositioned},
      {"north_m", &S::north_m, kAny, 0, kPositioned},
      {"east_m", &S::east_m, kAny, 0, kPositioned},
  };
  return f;
}

const Fields<sim::PlanItem>& itemFields() {
  using S = sim::PlanItem;
  constexpr unsigned kRacetrack = typeBit(PlanItemType::kRacetrack);
  constexpr unsigned kSurvey = typeBit(PlanItemType::kSurvey);
  static const Fields<S> f{
      {"alt_m", &S::alt_m},
      {"speed_m_s", &S::speed_m_s, kPositive},
      {"duration_s", &S::duration_s, kNonNegative, 0, typeBit(PlanItemType::kStraight)},
      {"heading_deg", &S::heading_deg, kAny, 0, kOriented},
      {"length_m", &S::length_m, kPositive, 0, kOriented},
      {"width_m", &S::width_m, kPositive, 0, kRacetrack | kSurvey},
      {"line_spacing_m", &S::line_spacing_m, kPositive, 0, kSurvey},
      {"laps", &S::laps, kAtLeastOne, 0, kRacetrack},
      {"pitch_deg", &S::pitch_deg, kNonNegative, 0, kBox},
      {"roll_deg", &S::roll_deg, kNonNegative, 0, kBox},
      {"yaw_deg", &S::yaw_deg, kNonNegative, 0, kBox},
      {"period_s", &S::period_s, kPositive, 0, kBox},
      {"cycles", &S::cycles, kNonNegative, 0, kBox},
  };
  return f;
}

const Fields<sim::MapOptions>& mapFields() {
  using S = sim::MapOptions;
  static const Fields<S> f{
      {"file", &S::file}, {"levels_m", &S::levels_m}, {"truth_spacing_m", &S::truth_spacing_m, kNonNegative}};
  return f;
}

const Fields<sim::SurveyMapOptions>& surveyFields() {
  using S = sim::SurveyMapOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"line_spacing_m", &S::line_spacing_m, kPositive},
      {"tie_spacing_m", &S::tie_spacing_m, kPositive},
      {"alt_m", &S::alt_m},
      {"margin_m", &S::margin_m, kNonNegative},
      {"speed_m_s", &S::speed_m_s, kPositive},
      {"rate_Hz", &S::rate_Hz, kRate},
      {"noise_nT", &S::noise_nT, kNonNegative},
      {"heading_error_nT", &S::heading_error_nT},
      {"temporal_residual_nT", &S::temporal_residual_nT, kNonNegative},
      {"temporal_residual_tau_s", &S::temporal_residual_tau_s, kPositive},
      {"line_offset_nT", &S::line_offset_nT, kNonNegative},
      {"cell_m", &S::cell_m, kPositive},
  };
  return f;
}

const Fields<mag::SyntheticMapOptions>& syntheticFields() {
  using S = mag::SyntheticMapOptions;
  static const Fields<S> f{
      {"lat0_deg", &S::lat0_deg, kLatitude},
      {"lon0_deg", &S::lon0_deg, kLongitude},
      {"extent_north_m", &S::extent_north_m, kPositive},
      {"extent_east_m", &S::extent_east_m, kPositive},
      {"spacing_m", &S::spacing_m, kPositive},
      {"alt_m", &S::alt_m},
      {"source_depth_m", &S::source_depth_m, kNonNegative},
      {"spectral_exponent", &S::spectral_exponent},
      {"rms_nT", &S::rms_nT, kPositive},
      {"low_activity", &S::low_activity, kFraction},
      {"envelope_scale_m", &S::envelope_scale_m, kPositive},
      {"dipoles", &S::dipoles, kNonNegative},
      {"dipole_depth_m", &S::dipole_depth_m, kPositive},
      {"seed", &S::seed},
  };
  return f;
}

const Fields<sim::ScalarMagOptions>& scalarMagFields() {
  using S = sim::ScalarMagOptions;
  static const Fields<S> f{
      {"rate_Hz", &S::rate_Hz, kRate},
      {"noise_nT", &S::noise_nT, kNonNegative},
      {"temporal_fogm_sigma_nT", &S::temporal_fogm_sigma_nT, kNonNegative},
      {"temporal_fogm_tau_s", &S::temporal_fogm_tau_s, kPositive},
      {"diurnal_amplitude_nT", &S::diurnal_amplitude_nT, kNonNegative},
      {"diurnal_period_s", &S::diurnal_period_s, kPositive},
      {"diurnal_phase_deg", &S::diurnal_phase_deg},
      {"aircraft_permanent_nT", &S::aircraft_permanent_nT, kAny, 3},
      {"aircraft_induced", &S::aircraft_induced, kAny, 9},
      {"aircraft_eddy_s", &S::aircraft_eddy_s, kAny, 9},
  };
  return f;
}

const Fields<sim::AircraftExtraOptions>& aircraftExtraFields() {
  using S = sim::AircraftExtraOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"permanent_drift_nT_per_h", &S::permanent_drift_nT_per_h, kAny, 3},
      {"load_step_nT", &S::load_step_nT, kAny, 3},
      {"load_on_mean_s", &S::load_on_mean_s, kPositive},
      {"load_off_mean_s", &S::load_off_mean_s, kPositive},
      {"induced_quadratic", &S::induced_quadratic, kAny, 9},
      {"seed", &S::seed},
  };
  return f;
}

const Fields<sim::ClockOptions>& clockFields() {
  using S = sim::ClockOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"mag_offset_s", &S::mag_offset_s, kNonNegative},
      {"mag_jitter_s", &S::mag_jitter_s, kNonNegative},
      {"baro_offset_s", &S::baro_offset_s, kNonNegative},
      {"baro_jitter_s", &S::baro_jitter_s, kNonNegative},
      {"seed", &S::seed},
  };
  return f;
}

const Fields<sim::BaseStationOptions>& baseStationFields() {
  using S = sim::BaseStationOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"north_m", &S::north_m, kAny},
      {"east_m", &S::east_m, kAny},
      {"alt_m", &S::alt_m, kAny},
      {"rate_Hz", &S::rate_Hz, kPositive},
      {"noise_nT", &S::noise_nT, kNonNegative},
      {"site_ratio", &S::site_ratio, kNonNegative},
      {"site_sigma_nT", &S::site_sigma_nT, kNonNegative},
      {"site_tau_s", &S::site_tau_s, kPositive},
      {"seed", &S::seed},
  };
  return f;
}

const Fields<sim::FluxgateOptions>& fluxgateFields() {
  using S = sim::FluxgateOptions;
  static const Fields<S> f{{"noise_nT", &S::noise_nT, kNonNegative}, {"bias_nT", &S::bias_nT, kAny, 3}};
  return f;
}

const Fields<sim::BaroOptions>& baroFields() {
  using S = sim::BaroOptions;
  static const Fields<S> f{
      {"rate_Hz", &S::rate_Hz, kRate},
      {"noise_m", &S::noise_m, kNonNegative},
      {"fogm_sigma_m", &S::fogm_sigma_m, kNonNegative},
      {"fogm_tau_s", &S::fogm_tau_s, kPositive},
  };
  return f;
}

const Fields<sim::TerrainOptions>& terrainFields() {
  using S = sim::TerrainOptions;
  static const Fields<S> f{
      {"cell_m", &S::cell_m, kPositive},
      {"forest_fraction", &S::forest_fraction, kFraction},
      {"lake_north_m", &S::lake_north_m},
      {"lake_east_m", &S::lake_east_m},
      {"lake_radius_m", &S::lake_radius_m, kNonNegative},
      {"cloud_fraction", &S::cloud_fraction, kFraction},
      {"seed", &S::seed},
  };
  return f;
}

const Fields<sim::PositionFixOptions>& positionFixFields() {
  using S = sim::PositionFixOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"rate_Hz", &S::rate_Hz, kRate},
      {"sigma_m", &S::sigma_m, kNonNegative},
      {"sigma_vertical_m", &S::sigma_vertical_m, kNonNegative},
      {"latency_s", &S::latency_s, kLatency},
      {"outage_over_water", &S::outage_over_water},
      {"outage_over_forest", &S::outage_over_forest},
      {"outage_under_cloud", &S::outage_under_cloud},
  };
  return f;
}

constexpr Range kFieldOfView{1.0, 170.0, true, true};
constexpr Range kPositiveInt{1.0, kInf, false, false};

const Fields<sim::CameraOptions>& cameraFields() {
  using S = sim::CameraOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"rate_Hz", &S::rate_Hz, kRate},
      {"width", &S::width, kPositiveInt},
      {"height", &S::height, kPositiveInt},
      {"hfov_deg", &S::hfov_deg, kFieldOfView},
      {"distortion", &S::distortion, kAny, 5},
      {"calibration_file", &S::calibration_file},
      {"lever_arm_m", &S::lever_arm_m, kAny, 3},
      {"mount_roll_deg", &S::mount_roll_deg},
      {"mount_pitch_deg", &S::mount_pitch_deg},
      {"mount_yaw_deg", &S::mount_yaw_deg},
      {"noise_dn", &S::noise_dn, kNonNegative},
      {"blur_px", &S::blur_px, kNonNegative},
      {"gain_sigma", &S::gain_sigma, kNonNegative},
      {"latency_s", &S::latency_s, kLatency},
      {"reference_gsd_m", &S::reference_gsd_m, kPositive},
      {"tile_px", &S::tile_px, Range{16.0, 8192.0, false, false}},
      {"terrain_h_m", &S::terrain_h_m},
      {"reference_seed", &S::reference_seed},
  };
  return f;
}

// The camera's world against its reference (sim::ImageryWorldOptions).
constexpr Range kElevation{1.0, 90.0, true, true};
const Fields<sim::SeasonOptions>& seasonFields() {
  using S = sim::SeasonOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"seed", &S::seed},
      {"parcel_change", &S::parcel_change, kFraction},
  };
  return f;
}
const Fields<sim::SunOptions>& sunFields() {
  using S = sim::SunOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"reference_azimuth_deg", &S::reference_azimuth_deg},
      {"reference_elevation_deg", &S::reference_elevation_deg, kElevation},
      {"camera_azimuth_deg", &S::camera_azimuth_deg},
      {"camera_elevation_deg", &S::camera_elevation_deg, kElevation},
      {"building_height_m", &S::building_height_m, Range{0.0, 100.0, true, true}},
      {"tree_height_m", &S::tree_height_m, Range{0.0, 100.0, true, true}},
  };
  return f;
}
const Fields<sim::SensorOptions>& sensorFields() {
  using S = sim::SensorOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"gamma", &S::gamma, Range{0.1, 10.0, true, true}},
      {"invert", &S::invert},
      {"blur_px", &S::blur_px, Range{0.0, 10.0, true, true}},
      {"jpeg_quality", &S::jpeg_quality, Range{0.0, 100.0, true, true}},
      {"camera_gsd_m", &S::camera_gsd_m, kPositive},
  };
  return f;
}
const Fields<sim::ChangeOptions>& changeFields() {
  using S = sim::ChangeOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"seed", &S::seed},
      {"fraction", &S::fraction, kFraction},
      {"cell_m", &S::cell_m, Range{10.0, 5000.0, true, true}},
  };
  return f;
}
const Fields<sim::ReliefOptions>& reliefFields() {
  using S = sim::ReliefOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"seed", &S::seed},
      {"amplitude_m", &S::amplitude_m, Range{0.0, 5000.0, true, true}},
      {"scale_m", &S::scale_m, Range{100.0, 1e6, true, true}},
      {"buildings", &S::buildings},
  };
  return f;
}
const Fields<sim::GeorefErrorOptions>& georefErrorFields() {
  using S = sim::GeorefErrorOptions;
  static const Fields<S> f{
      {"enabled", &S::enabled},
      {"seed", &S::seed},
      {"sigma_m", &S::sigma_m, Range{0.0, 1000.0, true, true}},
      {"block_m", &S::block_m, Range{10.0, 1e6, true, true}},
  };
  return f;
}

/// "type, lat_deg, ..., cycles": the keys a plan item of the types in `mask` takes.
std::string itemKeyList(unsigned mask) {
  std::string list = "type";
  for (const auto& f : pointFields()) {
    if (f.variants & mask) list += std::string(", ") + f.name;
  }
  for (const auto& f : itemFields()) {
    if (f.variants & mask) list += std::string(", ") + f.name;
  }
  return list;
}

// ----------------------------------------------------------------- reader ---

/// Reads a YAML tree into a Scenario, collecting every problem on the way.
class ScenarioReader {
 public:
  explicit ScenarioReader(Reader& r) : r_(r) {}

  sim::Scenario read(const YAML::Node& root);

 private:
  void readTrajectory(const YAML::Node& n, const std::string& path, sim::TrajectoryOptions& t);
  void readItem(const YAML::Node& n, const std::string& path, sim::PlanItem& item);
  void readImu(const YAML::Node& n, const std::string& path, sim::ImuOptions& imu);
  void readMap(const YAML::Node& n, const std::string& path, sim::MapOptions& m);
  void checkScenario(const sim::Scenario& s);

  Reader& r_;
};

sim::Scenario ScenarioReader::read(const YAML::Node& root) {
  sim::Scenario s;
  if (!root.IsNull() && !root.IsMap()) {
    r_.problem("", "the document is not a mapping of scenario sections (got " + show(root) + ")");
    return s;
  }
  std::vector<Reader::Key> keys;
  r_.addFields(keys, s, scenarioFields());
  const auto section = [&](const char* name, auto& options, const auto& specs) {
    keys.push_back(r_.section(name, options, specs));
  };
  section("main_field", s.main_field, mainFieldFields());
  keys.push_back(
      {"trajectory", [&](const YAML::Node& v, const std::string& p) { readTrajectory(v, p, s.trajectory); }});
  keys.push_back({"imu", [&](const YAML::Node& v, const std::string& p) { readImu(v, p, s.imu); }});
  keys.push_back({"map", [&](const YAML::Node& v, const std::string& p) { readMap(v, p, s.map); }});
  section("scalar_mag", s.scalar_mag, scalarMagFields());
  section("aircraft_extra", s.aircraft_extra, aircraftExtraFields());
  section("clocks", s.clocks, clockFields());
  section("base_station", s.base_station, baseStationFields());
  section("fluxgate", s.fluxgate, fluxgateFields());
  section("baro", s.baro, baroFields());
  section("terrain", s.terrain, terrainFields());
  section("position_fix", s.position_fix, positionFixFields());
  section("camera", s.camera, cameraFields());
  keys.push_back(
      {"imagery", [&](const YAML::Node& v, const std::string& p) {
         sim::ImageryWorldOptions& iw = s.imagery;
         r_.readMapping(
             v, p,
             {r_.section("season", iw.season, seasonFields()), r_.section("sun", iw.sun, sunFields()),
              r_.section("sensor", iw.sensor, sensorFields()), r_.section("change", iw.change, changeFields()),
              r_.section("relief", iw.relief, reliefFields()), r_.section("georef", iw.georef, georefErrorFields())});
       }});
  r_.readMapping(root, "", keys);
  checkScenario(s);
  return s;
}

void ScenarioReader::readTrajectory(const YAML::Node& n, const std::string& path, sim::TrajectoryOptions& t) {
  std::vector<Reader::Key> keys;
  r_.addFields(keys, t, trajectoryFields());
  keys.push_back({"items", [&](const YAML::Node& v, const std::string& p) {
                    if (v.IsNull()) return;
                    if (!v.IsSequence()) {
                      r_.fail(p, show(v) + " is not a list of plan items");
                      return;
                    }
                    t.items.assign(v.size(), sim::PlanItem{});
                    for (std::size_t i = 0; i < v.size(); ++i) {
                      readItem(v[i], p + "[" + std::to_string(i) + "]", t.items[i]);
                    }
                  }});
  r_.readMapping(n, path, keys);
}

void ScenarioReader::readItem(const YAML::Node& n, const std::string& path, sim::PlanItem& item) {
  if (!n.IsMap()) {
    r_.fail(path, show(n) + " is not a mapping (a plan item is a mapping with at least `type`)");
    return;
  }
  // The type first: it decides which other keys are allowed, wherever it is.
  std::optional<PlanItemType> type;
  const YAML::Node type_node = n["type"];
  const std::string type_path = path + ".type";
  if (!type_node) {
    r_.fail(type_path, std::string("required key is missing (expected one of ") + kTypeList + ")");
  } else {
    std::string name;
    if (r_.readString(type_node, type_path, name)) {
      type = typeFromName(name);
      if (!type) r_.fail(type_path, "unknown item type '" + name + "' (expected one of " + kTypeList + ")");
    }
  }
  if (type) item.type = *type;
  const unsigned mask = type ? typeBit(*type) : kAllTypes;
  const std::string name = type ? typeName(*type) : "";

  std::set<std::string> seen;
  for (const auto& kv : n) {
    if (!kv.first.IsScalar()) {
      r_.problem(path, show(kv.first) + " is not a key name");
      continue;
    }
    const std::string key = kv.first.Scalar();
    const std::string where = path + "." + key;
    if (!seen.insert(key).second) {
      r_.fail(where, "duplicate key");
      continue;
    }
    if (key == "type") continue;
    const Field<sim::PlanPoint>* point_spec = nullptr;
    const Field<sim::PlanItem>* item_spec = nullptr;
    unsigned types = 0;
    for (const auto& f : pointFields()) {
      if (key == f.name) point_spec = &f, types = f.variants;
    }
    for (const auto& f : itemFields()) {
      if (key == f.name) item_spec = &f, types = f.variants;
    }
    if (point_spec == nullptr && item_spec == nullptr) {
      r_.problem(where, "unknown key (expected " + itemKeyList(mask) + ")");
    } else if ((types & mask) == 0) {
      r_.problem(where, "does not apply to a " + name + " item (a " + name + " takes " + itemKeyList(mask) + ")");
    } else if (point_spec != nullptr) {
      r_.readField(*point_spec, kv.second, where, item.to);
    } else {
      r_.readField(*item_spec, kv.second, where, item);
    }
  }

  const bool has_lat = seen.count("lat_deg") > 0, has_lon = seen.count("lon_deg") > 0;
  const bool has_north = seen.count("north_m") > 0, has_east = seen.count("east_m") > 0;
  const bool absolute = has_lat || has_lon, offset = has_north || has_east;
  item.to.absolute = absolute && !offset;
  if (!type || (mask & kPositioned) == 0) return;
  if (absolute && offset) {
    r_.problem(path, "the position is lat_deg + lon_deg or north_m + east_m, not both");
  } else if (!absolute && !offset) {
    r_.problem(path, "a " + name + " needs a position: lat_deg + lon_deg or north_m + east_m");
  } else if (absolute && !(has_lat && has_lon)) {
    r_.problem(path, std::string("incomplete position: lat_deg + lon_deg are given together (") +
                         (has_lat ? "lon_deg" : "lat_deg") + " is missing)");
  } else if (offset && !(has_north && has_east)) {
    r_.problem(path, std::string("incomplete position: north_m + east_m are given together (") +
                         (has_north ? "east_m" : "north_m") + " is missing)");
  }
}

void ScenarioReader::readImu(const YAML::Node& n, const std::string& path, sim::ImuOptions& imu) {
  // The grade's preset first, so that the other keys override it in any order.
  if (n.IsMap()) {
    const YAML::Node g = n["grade"];
    std::string grade;
    if (g && r_.readString(g, path + ".grade", grade)) {
      if (const auto preset = ins::gradePreset(grade)) {
        imu.grade = grade;
        imu.errors = *preset;
      } else {
        r_.fail(path + ".grade", "unknown grade '" + grade + "' (expected one of " + ins::kGradeNames + ")");
      }
    }
  }
  std::vector<Reader::Key> keys;
  keys.push_back({"grade", [](const YAML::Node&, const std::string&) {}});  // read above
  r_.addFields(keys, imu.errors, imuErrorFields());
  r_.readMapping(n, path, keys);
}

void ScenarioReader::readMap(const YAML::Node& n, const std::string& path, sim::MapOptions& m) {
  std::vector<Reader::Key> keys;
  r_.addFields(keys, m, mapFields());
  keys.push_back({"synthetic", [&](const YAML::Node& v, const std::string& p) {
                    r_.readSection(v, p, m.synthetic, syntheticFields());
                  }});
  keys.push_back(
      {"survey", [&](const YAML::Node& v, const std::string& p) { r_.readSection(v, p, m.survey, surveyFields()); }});
  r_.readMapping(n, path, keys);
}

void ScenarioReader::checkScenario(const sim::Scenario& s) {
  if (s.main_field.name.empty() && r_.good("main_field.name")) r_.problem("main_field.name", "must not be empty");

  const auto& t = s.trajectory;
  if (t.items.empty() && r_.good("trajectory.items") && r_.good("trajectory")) {
    r_.problem("trajectory.items", "the trajectory needs at least one plan item");
  }
  for (std::size_t i = 0; i < t.items.size(); ++i) {
    const sim::PlanItem& item = t.items[i];
    const std::string p = "trajectory.items[" + std::to_string(i) + "]";
    if (item.type == PlanItemType::kSurvey && r_.good(p + ".width_m") && r_.good(p + ".line_spacing_m") &&
        item.width_m < item.line_spacing_m) {
      r_.problem(p + ".width_m", "a survey needs width_m >= line_spacing_m (got " + shortNumber(item.width_m) + " < " +
                                     shortNumber(item.line_spacing_m) + ")");
    }
  }

  if (s.base_station.enabled && r_.good("base_station.rate_Hz") && r_.good("scalar_mag.rate_Hz") &&
      s.base_station.rate_Hz > s.scalar_mag.rate_Hz) {
    r_.problem("base_station.rate_Hz", "must be at most scalar_mag.rate_Hz (got " +
                                           shortNumber(s.base_station.rate_Hz) + " > " +
                                           shortNumber(s.scalar_mag.rate_Hz) + ")");
  }

  const auto& m = s.map.synthetic;
  for (const auto& [key, extent] :
       {std::pair{"extent_north_m", m.extent_north_m}, std::pair{"extent_east_m", m.extent_east_m}}) {
    const std::string p = std::string("map.synthetic.") + key;
    if (r_.good(p) && r_.good("map.synthetic.spacing_m") && extent < 2.0 * m.spacing_m) {
      r_.problem(p, "must cover at least 2 cells of spacing_m (got " + shortNumber(extent) + " < 2 x " +
                        shortNumber(m.spacing_m) + ")");
    }
  }

  // Sensor and truth rates: whole numbers of IMU samples per output sample.
  if (!r_.good("trajectory.rate_Hz")) return;
  const double imu_Hz = t.rate_Hz;
  const std::pair<const char*, double> rates[] = {
      {"truth_rate_Hz", s.truth_rate_Hz},   {"scalar_mag.rate_Hz", s.scalar_mag.rate_Hz},
      {"baro.rate_Hz", s.baro.rate_Hz},     {"position_fix.rate_Hz", s.position_fix.rate_Hz},
      {"camera.rate_Hz", s.camera.rate_Hz},
  };
  for (const auto& [p, rate] : rates) {
    if (!r_.good(p)) continue;
    if (rate > imu_Hz) {
      r_.problem(p, "must not exceed trajectory.rate_Hz (got " + shortNumber(rate) + " > " + shortNumber(imu_Hz) + ")");
      continue;
    }
    const double ratio = imu_Hz / rate;
    if (std::abs(ratio - std::round(ratio)) > 1e-9) {
      r_.problem(p, "must divide trajectory.rate_Hz into a whole number of IMU samples (got " + shortNumber(imu_Hz) +
                        " / " + shortNumber(rate) + " = " + shortNumber(ratio) + ")");
    }
  }
}

}  // namespace

Result<sim::Scenario> parseScenario(const std::string& yaml_text, const std::string& source) {
  auto root = parseYaml(yaml_text, source);
  if (!root) return root.error();
  Reader reader(source);
  sim::Scenario s;
  try {
    s = ScenarioReader(reader).read(*root);
  } catch (const YAML::Exception& e) {
    reader.problem("", std::string("cannot read the YAML: ") + e.what());
  }
  if (!reader.ok()) return reader.error();
  return s;
}

Result<sim::Scenario> readScenario(const std::string& path) {
  auto text = readText(path, "scenario file");
  if (!text) return text.error();
  return parseScenario(*text, path);
}

std::string scenarioToYaml(const sim::Scenario& s) {
  std::ostringstream out;
  out << "# magvis scenario: every field, defaults filled in\n";
  writeFields(out, "", s, scenarioFields());
  writeSection(out, "", "main_field", s.main_field, mainFieldFields());

  out << "trajectory:\n";
  writeFields(out, "  ", s.trajectory, trajectoryFields());
  if (s.trajectory.items.empty()) {
    out << "  items: []\n";
  } else {
    out << "  items:\n";
    for (const sim::PlanItem& item : s.trajectory.items) {
      const unsigned mask = typeBit(item.type);
      out << "    - type: " << typeName(item.type) << "\n";
      if (mask & kPositioned) {
        const auto& p = item.to;
        if (p.absolute) {
          out << "      lat_deg: " << exactNumber(p.lat_deg) << "\n";
          out << "      lon_deg: " << exactNumber(p.lon_deg) << "\n";
        } else {
          out << "      north_m: " << exactNumber(p.north_m) << "\n";
          out << "      east_m: " << exactNumber(p.east_m) << "\n";
        }
      }
      writeFields(out, "      ", item, itemFields(), mask);
    }
  }

  out << "imu:\n";
  out << "  grade: " << quoted(s.imu.grade) << "\n";
  writeFields(out, "  ", s.imu.errors, imuErrorFields());

  out << "map:\n";
  writeFields(out, "  ", s.map, mapFields());
  out << "  synthetic:\n";
  writeFields(out, "    ", s.map.synthetic, syntheticFields());
  out << "  survey:\n";
  writeFields(out, "    ", s.map.survey, surveyFields());

  writeSection(out, "", "scalar_mag", s.scalar_mag, scalarMagFields());
  writeSection(out, "", "aircraft_extra", s.aircraft_extra, aircraftExtraFields());
  writeSection(out, "", "clocks", s.clocks, clockFields());
  writeSection(out, "", "base_station", s.base_station, baseStationFields());
  writeSection(out, "", "fluxgate", s.fluxgate, fluxgateFields());
  writeSection(out, "", "baro", s.baro, baroFields());
  writeSection(out, "", "terrain", s.terrain, terrainFields());
  writeSection(out, "", "position_fix", s.position_fix, positionFixFields());
  writeSection(out, "", "camera", s.camera, cameraFields());
  out << "imagery:\n";
  writeSection(out, "  ", "season", s.imagery.season, seasonFields());
  writeSection(out, "  ", "sun", s.imagery.sun, sunFields());
  writeSection(out, "  ", "sensor", s.imagery.sensor, sensorFields());
  writeSection(out, "  ", "change", s.imagery.change, changeFields());
  writeSection(out, "  ", "relief", s.imagery.relief, reliefFields());
  writeSection(out, "  ", "georef", s.imagery.georef, georefErrorFields());
  return out.str();
}

}  // namespace magvis::config
