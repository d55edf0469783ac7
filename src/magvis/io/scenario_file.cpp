#include "magvis/io/scenario_file.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace magvis::io {

namespace {

using sim::PlanItemType;

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------- numbers ---

/// Shortest text that reads back to x (for messages).
std::string shortNumber(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

/// x with 17 significant digits (for files: reads back exactly).
std::string exactNumber(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 17);
  return std::string(buf, r.ptr);
}

/// The allowed interval of a number, open or closed at each end.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;

  bool contains(double x) const {
    return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
  std::string describe() const {
    if (hi == kInf) return std::string(lo_open ? "must be > " : "must be >= ") + shortNumber(lo);
    if (lo == -kInf) return std::string(hi_open ? "must be < " : "must be <= ") + shortNumber(hi);
    return std::string("must be in ") + (lo_open ? "(" : "[") + shortNumber(lo) + ", " + shortNumber(hi) +
           (hi_open ? ")" : "]");
  }
};

constexpr Range kAny{};
constexpr Range kPositive{0.0, kInf, true, false};
constexpr Range kNonNegative{0.0, kInf, false, false};
constexpr Range kAtLeastOne{1.0, kInf, false, false};
constexpr Range kFraction{0.0, 1.0, false, false};
constexpr Range kLatitude{-85.0, 85.0, false, false};
constexpr Range kLongitude{-180.0, 180.0, false, false};
constexpr Range kBank{0.0, 60.0, true, false};
constexpr Range kFlightPath{0.0, 30.0, true, false};

// ------------------------------------------------------------- the schema ---

/// Bit of a plan item type in FieldSpec::types.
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
    {PlanItemType::kWaypoint, "waypoint"},   {PlanItemType::kStraight, "straight"},
    {PlanItemType::kRacetrack, "racetrack"}, {PlanItemType::kSurvey, "survey"},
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

template <typename S>
using Member = std::variant<double S::*, int S::*, std::uint64_t S::*, bool S::*, std::string S::*,
                            std::vector<double> S::*>;

/// One YAML key ↔ one struct field.
template <typename S>
struct FieldSpec {
  const char* name;
  Member<S> member;
  Range range = kAny;           ///< numbers and list entries
  std::size_t count = 0;        ///< lists: required number of entries; 0: any
  unsigned types = kAllTypes;   ///< plan items: the item types that use the field
};

template <typename S>
using Fields = std::vector<FieldSpec<S>>;

const Fields<sim::Scenario>& scenarioFields() {
  using S = sim::Scenario;
  static const Fields<S> f{
      {"name", &S::name},
      {"seed", &S::seed},
      {"year", &S::year},
      {"duration_s", &S::duration_s, kNonNegative},
      {"truth_rate_Hz", &S::truth_rate_Hz, kPositive},
  };
  return f;
}

const Fields<mag::MainFieldOptions>& mainFieldFields() {
  using S = mag::MainFieldOptions;
  static const Fields<S> f{{"name", &S::name}, {"dir", &S::dir}, {"allow_dipole", &S::allow_dipole}};
  return f;
}

const Fields<sim::TrajectoryOptions>& trajectoryFields() {
  using S = sim::TrajectoryOptions;
  static const Fields<S> f{
      {"rate_Hz", &S::rate_Hz, kPositive},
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

const Fields<ins::ImuErrorModel>& imuFields() {
  using S = ins::ImuErrorModel;
  static const Fields<S> f{
      {"gyro_arw_deg_per_rt_hr", &S::gyro_arw_deg_per_rt_hr, kNonNegative},
      {"accel_vrw_ft_per_s_per_rt_hr", &S::accel_vrw_ft_per_s_per_rt_hr, kNonNegative},
      {"accel_bias_turn_on_ug", &S::accel_bias_turn_on_ug, kNonNegative},
      {"accel_bias_fogm_sigma_ug", &S::accel_bias_fogm_sigma_ug, kNonNegative},
      {"accel_bias_tau_s", &S::accel_bias_tau_s, kPositive},
      {"gyro_bias_turn_on_deg_per_hr", &S::gyro_bias_turn_on_deg_per_hr, kNonNegative},
      {"gyro_bias_fogm_sigma_deg_per_hr", &S::gyro_bias_fogm_sigma_deg_per_hr, kNonNegative},
      {"gyro_bias_tau_s", &S::gyro_bias_tau_s, kPositive},
      {"accel_scale_factor_ppm", &S::accel_scale_factor_ppm, kNonNegative},
      {"gyro_scale_factor_ppm", &S::gyro_scale_factor_ppm, kNonNegative},
      {"accel_misalignment_mrad", &S::accel_misalignment_mrad, kNonNegative},
      {"gyro_misalignment_mrad", &S::gyro_misalignment_mrad, kNonNegative},
  };
  return f;
}

const Fields<sim::MapOptions>& mapFields() {
  using S = sim::MapOptions;
  static const Fields<S> f{{"file", &S::file}, {"levels_m", &S::levels_m}};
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
      {"rate_Hz", &S::rate_Hz, kPositive},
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

const Fields<sim::FluxgateOptions>& fluxgateFields() {
  using S = sim::FluxgateOptions;
  static const Fields<S> f{{"noise_nT", &S::noise_nT, kNonNegative}, {"bias_nT", &S::bias_nT, kAny, 3}};
  return f;
}

const Fields<sim::BaroOptions>& baroFields() {
  using S = sim::BaroOptions;
  static const Fields<S> f{
      {"rate_Hz", &S::rate_Hz, kPositive},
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
      {"rate_Hz", &S::rate_Hz, kPositive},
      {"sigma_m", &S::sigma_m, kNonNegative},
      {"sigma_vertical_m", &S::sigma_vertical_m, kNonNegative},
      {"latency_s", &S::latency_s, kNonNegative},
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
      {"rate_Hz", &S::rate_Hz, kPositive},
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
      {"latency_s", &S::latency_s, kNonNegative},
      {"reference_gsd_m", &S::reference_gsd_m, kPositive},
      {"tile_px", &S::tile_px, Range{16.0, 8192.0, false, false}},
      {"terrain_h_m", &S::terrain_h_m},
      {"reference_seed", &S::reference_seed},
  };
  return f;
}

/// "type, lat_deg, ..., cycles": the keys a plan item of the types in `mask` takes.
std::string itemKeyList(unsigned mask) {
  std::string list = "type";
  for (const auto& f : pointFields()) {
    if (f.types & mask) list += std::string(", ") + f.name;
  }
  for (const auto& f : itemFields()) {
    if (f.types & mask) list += std::string(", ") + f.name;
  }
  return list;
}

// ----------------------------------------------------------------- reader ---

/// A node as it appears in the file, for messages (flow style, shortened).
std::string show(const YAML::Node& n) {
  if (!n || n.IsNull()) return "null";
  std::string text;
  if (n.IsScalar()) {
    text = n.Scalar();
  } else {
    YAML::Emitter e;
    e.SetMapFormat(YAML::Flow);
    e.SetSeqFormat(YAML::Flow);
    e << n;
    text = e.c_str();
  }
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return "'" + text + "'";
}

std::string joinPath(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

/// Text of a scalar without one leading '+' (from_chars does not take it).
std::string_view withoutPlus(const std::string& s) {
  std::string_view v(s);
  if (!v.empty() && v.front() == '+') v.remove_prefix(1);
  return v;
}

/// Reads a YAML tree into a Scenario, collecting every problem on the way.
class ScenarioReader {
 public:
  explicit ScenarioReader(std::string source) : source_(std::move(source)) {}

  sim::Scenario read(const YAML::Node& root);
  const std::vector<std::string>& problems() const { return problems_; }

  void problem(const std::string& path, const std::string& what) {
    problems_.push_back(source_ + ": " + (path.empty() ? "" : path + ": ") + what);
  }

 private:
  using Handler = std::function<void(const YAML::Node& value, const std::string& path)>;
  struct Key {
    std::string name;
    Handler read;
  };

  /// A problem with the value at `path`: later cross-checks skip that key.
  void fail(const std::string& path, const std::string& what) {
    problem(path, what);
    failed_.insert(path);
  }
  bool good(const std::string& path) const { return failed_.count(path) == 0; }

  bool readNumber(const YAML::Node& n, const std::string& path, double& out);
  bool readInt(const YAML::Node& n, const std::string& path, int& out);
  bool readUnsigned(const YAML::Node& n, const std::string& path, std::uint64_t& out);
  bool readBool(const YAML::Node& n, const std::string& path, bool& out);
  bool readString(const YAML::Node& n, const std::string& path, std::string& out);
  bool readNumbers(const YAML::Node& n, const std::string& path, const Range& range, std::size_t count,
                   std::vector<double>& out);
  bool checkRange(const std::string& path, double x, const Range& range) {
    if (range.contains(x)) return true;
    fail(path, range.describe() + " (got " + shortNumber(x) + ")");
    return false;
  }

  template <typename S>
  void readField(const FieldSpec<S>& f, const YAML::Node& v, const std::string& path, S& s);
  template <typename S>
  void addFields(std::vector<Key>& keys, S& s, const Fields<S>& specs) {
    for (const auto& f : specs) {
      keys.push_back({f.name, [this, &s, &f](const YAML::Node& v, const std::string& p) { readField(f, v, p, s); }});
    }
  }
  template <typename S>
  void readSection(const YAML::Node& n, const std::string& path, S& s, const Fields<S>& specs) {
    std::vector<Key> keys;
    addFields(keys, s, specs);
    readMapping(n, path, keys);
  }
  void readMapping(const YAML::Node& n, const std::string& path, const std::vector<Key>& keys);
  void readTrajectory(const YAML::Node& n, const std::string& path, sim::TrajectoryOptions& t);
  void readItem(const YAML::Node& n, const std::string& path, sim::PlanItem& item);
  void readImu(const YAML::Node& n, const std::string& path, sim::ImuOptions& imu);
  void readMap(const YAML::Node& n, const std::string& path, sim::MapOptions& m);
  void checkScenario(const sim::Scenario& s);

  std::string source_;
  std::vector<std::string> problems_;
  std::set<std::string> failed_;  // paths whose value was rejected
};

bool ScenarioReader::readNumber(const YAML::Node& n, const std::string& path, double& out) {
  if (!n.IsScalar()) {
    fail(path, n.IsNull() ? "has no value (expected a number)" : show(n) + " is not a number");
    return false;
  }
  const std::string_view t = withoutPlus(n.Scalar());
  double x = 0.0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), x);
  if (t.empty() || r.ec == std::errc::invalid_argument || r.ptr != t.data() + t.size()) {
    fail(path, show(n) + " is not a number");
    return false;
  }
  if (r.ec != std::errc() || !std::isfinite(x)) {
    fail(path, show(n) + " is not a finite number");
    return false;
  }
  out = x;
  return true;
}

bool ScenarioReader::readInt(const YAML::Node& n, const std::string& path, int& out) {
  if (!n.IsScalar()) {
    fail(path, n.IsNull() ? "has no value (expected an integer)" : show(n) + " is not an integer");
    return false;
  }
  const std::string_view t = withoutPlus(n.Scalar());
  int x = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), x);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size()) {
    fail(path, show(n) + " is not an integer");
    return false;
  }
  out = x;
  return true;
}

bool ScenarioReader::readUnsigned(const YAML::Node& n, const std::string& path, std::uint64_t& out) {
  if (!n.IsScalar()) {
    fail(path, n.IsNull() ? "has no value (expected an unsigned 64-bit integer)"
                          : show(n) + " is not an unsigned 64-bit integer");
    return false;
  }
  const std::string_view t = withoutPlus(n.Scalar());
  std::uint64_t x = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), x);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size()) {
    fail(path, show(n) + " is not an unsigned 64-bit integer");
    return false;
  }
  out = x;
  return true;
}

bool ScenarioReader::readBool(const YAML::Node& n, const std::string& path, bool& out) {
  bool x = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, x)) {
    fail(path, n.IsNull() ? "has no value (expected true or false)" : show(n) + " is not true or false");
    return false;
  }
  out = x;
  return true;
}

bool ScenarioReader::readString(const YAML::Node& n, const std::string& path, std::string& out) {
  if (n.IsNull()) {
    out.clear();
    return true;
  }
  if (!n.IsScalar()) {
    fail(path, show(n) + " is not a string");
    return false;
  }
  out = n.Scalar();
  return true;
}

bool ScenarioReader::readNumbers(const YAML::Node& n, const std::string& path, const Range& range,
                                 std::size_t count, std::vector<double>& out) {
  std::vector<double> v;
  if (n.IsSequence()) {
    bool ok = true;
    for (std::size_t i = 0; i < n.size(); ++i) {
      double x = 0.0;
      const std::string where = path + "[" + std::to_string(i) + "]";
      if (readNumber(n[i], where, x) && checkRange(where, x, range)) {
        v.push_back(x);
      } else {
        ok = false;
      }
    }
    if (!ok) {
      failed_.insert(path);
      return false;
    }
  } else if (!n.IsNull()) {
    fail(path, show(n) + " is not a list of numbers");
    return false;
  }
  if (count != 0 && v.size() != count) {
    fail(path, "must have " + std::to_string(count) + " entries (got " + std::to_string(v.size()) + ")");
    return false;
  }
  out = std::move(v);
  return true;
}

template <typename S>
void ScenarioReader::readField(const FieldSpec<S>& f, const YAML::Node& v, const std::string& path, S& s) {
  std::visit(
      [&](auto member) {
        using M = decltype(member);
        if constexpr (std::is_same_v<M, double S::*>) {
          double x = 0.0;
          if (readNumber(v, path, x) && checkRange(path, x, f.range)) s.*member = x;
        } else if constexpr (std::is_same_v<M, int S::*>) {
          int x = 0;
          if (readInt(v, path, x) && checkRange(path, static_cast<double>(x), f.range)) s.*member = x;
        } else if constexpr (std::is_same_v<M, std::uint64_t S::*>) {
          std::uint64_t x = 0;
          if (readUnsigned(v, path, x)) s.*member = x;
        } else if constexpr (std::is_same_v<M, bool S::*>) {
          bool x = false;
          if (readBool(v, path, x)) s.*member = x;
        } else if constexpr (std::is_same_v<M, std::string S::*>) {
          std::string x;
          if (readString(v, path, x)) s.*member = std::move(x);
        } else {
          static_assert(std::is_same_v<M, std::vector<double> S::*>);
          std::vector<double> x;
          if (readNumbers(v, path, f.range, f.count, x)) s.*member = std::move(x);
        }
      },
      f.member);
}

void ScenarioReader::readMapping(const YAML::Node& n, const std::string& path, const std::vector<Key>& keys) {
  if (n.IsNull()) return;  // an empty section: all defaults
  if (!n.IsMap()) {
    fail(path, show(n) + " is not a mapping of keys");
    return;
  }
  std::string expected;
  for (const auto& k : keys) expected += (expected.empty() ? "" : ", ") + k.name;
  std::set<std::string> seen;
  for (const auto& kv : n) {
    if (!kv.first.IsScalar()) {
      problem(path, show(kv.first) + " is not a key name");
      continue;
    }
    const std::string key = kv.first.Scalar();
    const std::string where = joinPath(path, key);
    if (!seen.insert(key).second) {
      fail(where, "duplicate key");
      continue;
    }
    const Key* k = nullptr;
    for (const auto& c : keys) {
      if (c.name == key) k = &c;
    }
    if (k == nullptr) {
      problem(where, "unknown key (expected " + expected + ")");
      continue;
    }
    k->read(kv.second, where);
  }
}

sim::Scenario ScenarioReader::read(const YAML::Node& root) {
  sim::Scenario s;
  if (!root.IsNull() && !root.IsMap()) {
    problem("", "the document is not a mapping of scenario sections (got " + show(root) + ")");
    return s;
  }
  std::vector<Key> keys;
  addFields(keys, s, scenarioFields());
  const auto section = [&](const char* name, auto& options, const auto& specs) {
    keys.push_back({name, [this, &options, &specs](const YAML::Node& v, const std::string& p) {
                      readSection(v, p, options, specs);
                    }});
  };
  section("main_field", s.main_field, mainFieldFields());
  keys.push_back({"trajectory", [&](const YAML::Node& v, const std::string& p) { readTrajectory(v, p, s.trajectory); }});
  keys.push_back({"imu", [&](const YAML::Node& v, const std::string& p) { readImu(v, p, s.imu); }});
  keys.push_back({"map", [&](const YAML::Node& v, const std::string& p) { readMap(v, p, s.map); }});
  section("scalar_mag", s.scalar_mag, scalarMagFields());
  section("fluxgate", s.fluxgate, fluxgateFields());
  section("baro", s.baro, baroFields());
  section("terrain", s.terrain, terrainFields());
  section("position_fix", s.position_fix, positionFixFields());
  section("camera", s.camera, cameraFields());
  readMapping(root, "", keys);
  checkScenario(s);
  return s;
}

void ScenarioReader::readTrajectory(const YAML::Node& n, const std::string& path, sim::TrajectoryOptions& t) {
  std::vector<Key> keys;
  addFields(keys, t, trajectoryFields());
  keys.push_back({"items", [&](const YAML::Node& v, const std::string& p) {
                    if (v.IsNull()) return;
                    if (!v.IsSequence()) {
                      fail(p, show(v) + " is not a list of plan items");
                      return;
                    }
                    t.items.assign(v.size(), sim::PlanItem{});
                    for (std::size_t i = 0; i < v.size(); ++i) {
                      readItem(v[i], p + "[" + std::to_string(i) + "]", t.items[i]);
                    }
                  }});
  readMapping(n, path, keys);
}

void ScenarioReader::readItem(const YAML::Node& n, const std::string& path, sim::PlanItem& item) {
  if (!n.IsMap()) {
    fail(path, show(n) + " is not a mapping (a plan item is a mapping with at least `type`)");
    return;
  }
  // The type first: it decides which other keys are allowed, wherever it is.
  std::optional<PlanItemType> type;
  const YAML::Node type_node = n["type"];
  const std::string type_path = path + ".type";
  if (!type_node) {
    fail(type_path, std::string("required key is missing (expected one of ") + kTypeList + ")");
  } else {
    std::string name;
    if (readString(type_node, type_path, name)) {
      type = typeFromName(name);
      if (!type) fail(type_path, "unknown item type '" + name + "' (expected one of " + kTypeList + ")");
    }
  }
  if (type) item.type = *type;
  const unsigned mask = type ? typeBit(*type) : kAllTypes;
  const std::string name = type ? typeName(*type) : "";

  std::set<std::string> seen;
  for (const auto& kv : n) {
    if (!kv.first.IsScalar()) {
      problem(path, show(kv.first) + " is not a key name");
      continue;
    }
    const std::string key = kv.first.Scalar();
    const std::string where = path + "." + key;
    if (!seen.insert(key).second) {
      fail(where, "duplicate key");
      continue;
    }
    if (key == "type") continue;
    const FieldSpec<sim::PlanPoint>* point_spec = nullptr;
    const FieldSpec<sim::PlanItem>* item_spec = nullptr;
    unsigned types = 0;
    for (const auto& f : pointFields()) {
      if (key == f.name) point_spec = &f, types = f.types;
    }
    for (const auto& f : itemFields()) {
      if (key == f.name) item_spec = &f, types = f.types;
    }
    if (point_spec == nullptr && item_spec == nullptr) {
      problem(where, "unknown key (expected " + itemKeyList(mask) + ")");
    } else if ((types & mask) == 0) {
      problem(where, "does not apply to a " + name + " item (a " + name + " takes " + itemKeyList(mask) + ")");
    } else if (point_spec != nullptr) {
      readField(*point_spec, kv.second, where, item.to);
    } else {
      readField(*item_spec, kv.second, where, item);
    }
  }

  const bool has_lat = seen.count("lat_deg") > 0, has_lon = seen.count("lon_deg") > 0;
  const bool has_north = seen.count("north_m") > 0, has_east = seen.count("east_m") > 0;
  const bool absolute = has_lat || has_lon, offset = has_north || has_east;
  item.to.absolute = absolute && !offset;
  if (!type || (mask & kPositioned) == 0) return;
  if (absolute && offset) {
    problem(path, "the position is lat_deg + lon_deg or north_m + east_m, not both");
  } else if (!absolute && !offset) {
    problem(path, "a " + name + " needs a position: lat_deg + lon_deg or north_m + east_m");
  } else if (absolute && !(has_lat && has_lon)) {
    problem(path, std::string("incomplete position: lat_deg + lon_deg are given together (") +
                      (has_lat ? "lon_deg" : "lat_deg") + " is missing)");
  } else if (offset && !(has_north && has_east)) {
    problem(path, std::string("incomplete position: north_m + east_m are given together (") +
                      (has_north ? "east_m" : "north_m") + " is missing)");
  }
}

void ScenarioReader::readImu(const YAML::Node& n, const std::string& path, sim::ImuOptions& imu) {
  // The grade's preset first, so that the other keys override it in any order.
  if (n.IsMap()) {
    const YAML::Node g = n["grade"];
    std::string grade;
    if (g && readString(g, path + ".grade", grade)) {
      if (const auto preset = ins::gradePreset(grade)) {
        imu.grade = grade;
        imu.errors = *preset;
      } else {
        fail(path + ".grade", "unknown grade '" + grade + "' (expected one of " + ins::kGradeNames + ")");
      }
    }
  }
  std::vector<Key> keys;
  keys.push_back({"grade", [](const YAML::Node&, const std::string&) {}});  // read above
  addFields(keys, imu.errors, imuFields());
  readMapping(n, path, keys);
}

void ScenarioReader::readMap(const YAML::Node& n, const std::string& path, sim::MapOptions& m) {
  std::vector<Key> keys;
  addFields(keys, m, mapFields());
  keys.push_back({"synthetic", [&](const YAML::Node& v, const std::string& p) {
                    readSection(v, p, m.synthetic, syntheticFields());
                  }});
  readMapping(n, path, keys);
}

void ScenarioReader::checkScenario(const sim::Scenario& s) {
  if (s.main_field.name.empty() && good("main_field.name")) problem("main_field.name", "must not be empty");

  const auto& t = s.trajectory;
  if (t.items.empty() && good("trajectory.items") && good("trajectory")) {
    problem("trajectory.items", "the trajectory needs at least one plan item");
  }
  for (std::size_t i = 0; i < t.items.size(); ++i) {
    const sim::PlanItem& item = t.items[i];
    const std::string p = "trajectory.items[" + std::to_string(i) + "]";
    if (item.type == PlanItemType::kSurvey && good(p + ".width_m") && good(p + ".line_spacing_m") &&
        item.width_m < item.line_spacing_m) {
      problem(p + ".width_m", "a survey needs width_m >= line_spacing_m (got " + shortNumber(item.width_m) +
                                  " < " + shortNumber(item.line_spacing_m) + ")");
    }
  }

  const auto& m = s.map.synthetic;
  for (const auto& [key, extent] : {std::pair{"extent_north_m", m.extent_north_m}, std::pair{"extent_east_m", m.extent_east_m}}) {
    const std::string p = std::string("map.synthetic.") + key;
    if (good(p) && good("map.synthetic.spacing_m") && extent < 2.0 * m.spacing_m) {
      problem(p, "must cover at least 2 cells of spacing_m (got " + shortNumber(extent) + " < 2 x " +
                     shortNumber(m.spacing_m) + ")");
    }
  }

  // Sensor and truth rates: whole numbers of IMU samples per output sample.
  if (!good("trajectory.rate_Hz")) return;
  const double imu_Hz = t.rate_Hz;
  const std::pair<const char*, double> rates[] = {
      {"truth_rate_Hz", s.truth_rate_Hz},
      {"scalar_mag.rate_Hz", s.scalar_mag.rate_Hz},
      {"baro.rate_Hz", s.baro.rate_Hz},
      {"position_fix.rate_Hz", s.position_fix.rate_Hz},
      {"camera.rate_Hz", s.camera.rate_Hz},
  };
  for (const auto& [p, rate] : rates) {
    if (!good(p)) continue;
    if (rate > imu_Hz) {
      problem(p, "must not exceed trajectory.rate_Hz (got " + shortNumber(rate) + " > " + shortNumber(imu_Hz) + ")");
      continue;
    }
    const double ratio = imu_Hz / rate;
    if (std::abs(ratio - std::round(ratio)) > 1e-9) {
      problem(p, "must divide trajectory.rate_Hz into a whole number of IMU samples (got " + shortNumber(imu_Hz) +
                     " / " + shortNumber(rate) + " = " + shortNumber(ratio) + ")");
    }
  }
}

// ----------------------------------------------------------------- writer ---

/// A string as a YAML double-quoted scalar.
std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': q += "\\\""; break;
      case '\\': q += "\\\\"; break;
      case '\n': q += "\\n"; break;
      case '\t': q += "\\t"; break;
      case '\r': q += "\\r"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(c));
          q += buf;
        } else {
          q += ch;
        }
    }
  }
  return q + "\"";
}

template <typename S>
std::string valueText(const FieldSpec<S>& f, const S& s) {
  return std::visit(
      [&](auto member) -> std::string {
        using M = decltype(member);
        if constexpr (std::is_same_v<M, double S::*>) {
          return exactNumber(s.*member);
        } else if constexpr (std::is_same_v<M, int S::*> || std::is_same_v<M, std::uint64_t S::*>) {
          return std::to_string(s.*member);
        } else if constexpr (std::is_same_v<M, bool S::*>) {
          return s.*member ? "true" : "false";
        } else if constexpr (std::is_same_v<M, std::string S::*>) {
          return quoted(s.*member);
        } else {
          std::string list = "[";
          for (const double x : s.*member) list += (list.size() > 1 ? ", " : "") + exactNumber(x);
          return list + "]";
        }
      },
      f.member);
}

/// Writes `specs` of `s` (those of the item types in `mask`), one key a line.
template <typename S>
void writeFields(std::ostringstream& out, const std::string& indent, const S& s, const Fields<S>& specs,
                 unsigned mask = kAllTypes) {
  for (const auto& f : specs) {
    if (f.types & mask) out << indent << f.name << ": " << valueText(f, s) << "\n";
  }
}

template <typename S>
void writeSection(std::ostringstream& out, const char* name, const S& s, const Fields<S>& specs) {
  out << name << ":\n";
  writeFields(out, "  ", s, specs);
}

}  // namespace

Result<sim::Scenario> parseScenario(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    std::string where;
    if (!e.mark.is_null()) {
      where = " at line " + std::to_string(e.mark.line + 1) + ", column " + std::to_string(e.mark.column + 1);
    }
    return Error{source + ": invalid YAML" + where + ": " + e.msg};
  }
  ScenarioReader reader(source);
  sim::Scenario s;
  try {
    s = reader.read(root);
  } catch (const YAML::Exception& e) {
    reader.problem("", std::string("cannot read the YAML: ") + e.what());
  }
  if (reader.problems().empty()) return s;
  std::string message;
  for (const auto& p : reader.problems()) message += (message.empty() ? "" : "\n") + p;
  return Error{message};
}

Result<sim::Scenario> readScenario(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return Error{path + ": is a folder, not a scenario file"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open the scenario file (" + std::strerror(errno) + ")"};
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Error{path + ": cannot read the scenario file"};
  return parseScenario(text.str(), path);
}

std::string scenarioToYaml(const sim::Scenario& s) {
  std::ostringstream out;
  out << "# magvis scenario: every field, defaults filled in\n";
  writeFields(out, "", s, scenarioFields());
  writeSection(out, "main_field", s.main_field, mainFieldFields());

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
  writeFields(out, "  ", s.imu.errors, imuFields());

  out << "map:\n";
  writeFields(out, "  ", s.map, mapFields());
  out << "  synthetic:\n";
  writeFields(out, "    ", s.map.synthetic, syntheticFields());

  writeSection(out, "scalar_mag", s.scalar_mag, scalarMagFields());
  writeSection(out, "fluxgate", s.fluxgate, fluxgateFields());
  writeSection(out, "baro", s.baro, baroFields());
  writeSection(out, "terrain", s.terrain, terrainFields());
  writeSection(out, "position_fix", s.position_fix, positionFixFields());
  writeSection(out, "camera", s.camera, cameraFields());
  return out.str();
}

}  // namespace magvis::io
