#include "magvis/session/flight_setup.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/ins/imu_errors.hpp"
#include "magvis/config/filter_config.hpp"
#include "magvis/config/scenario_file.hpp"
#include "magvis/io/map_file.hpp"
#include "magvis/session/map_stack_cost.hpp"

namespace magvis::session {

namespace {

constexpr double kMaxRate_Hz = 1e4;  // the highest sensor rate taken (the scenario's bound)

std::string g(double v, const char* fmt = "%.10g") {
  char b[40];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

// The initial state taken from the truth's first row must be one: a latitude
// off the poles, a longitude, a height and a velocity that are finite and
// within reach of an aircraft, a unit quaternion. Errors name the row's
// field and value; nothing is normalized or clamped.
Result<void> checkInitialState(const TruthSample& t, const std::string& where) {
  namespace c = magvis::constants;
  const std::string at = where + " row 0 (the initial state): ";
  if (!(std::abs(t.lat_rad) < c::kPi / 2.0))
    return Error{at + "lat_rad = " + g(t.lat_rad, "%.17g") + " (" + g(t.lat_rad * c::kRadToDeg) +
                 " deg) is not a latitude (within ±90 deg, the poles excluded)"};
  if (!(std::abs(t.lon_rad) <= 2.0 * c::kPi))
    return Error{at + "lon_rad = " + g(t.lon_rad, "%.17g") + " (" + g(t.lon_rad * c::kRadToDeg) +
                 " deg) is not a longitude (within ±360 deg)"};
  if (!(t.h_m >= -1e4 && t.h_m <= 1e5))
    return Error{at + "h_m = " + g(t.h_m) + " m is not a height (-10 km .. 100 km)"};
  if (!(t.v_eb_n.allFinite() && t.v_eb_n.norm() <= 1e4))
    return Error{at + "the velocity (vn ve vd) = (" + g(t.v_eb_n.x()) + " " + g(t.v_eb_n.y()) + " " + g(t.v_eb_n.z()) +
                 ") m/s is not one (finite, at most 10 km/s)"};
  const double norm = t.q_n_b.coeffs().norm();
  if (!(std::abs(norm - 1.0) <= 1e-6))
    return Error{at + "the attitude quaternion (qw qx qy qz) = (" + g(t.q_n_b.w()) + " " + g(t.q_n_b.x()) + " " +
                 g(t.q_n_b.y()) + " " + g(t.q_n_b.z()) + ") has norm " + g(norm) +
                 ": an attitude is a unit quaternion (norm 1 within 1e-6)"};
  return {};
}

// The magnetometer's period and the Tolles-Lawson coefficient file (if any),
// checked against the magnetometer's rate and by building an engine once, so
// that makeEngine() cannot fail on them later.
Result<void> compensation(FlightSetup& s, const std::string& tl, double mag_rate_Hz, const char* rate_is) {
  const auto period = Time::tryFromSeconds(1.0 / mag_rate_Hz);
  if (!period || !(mag_rate_Hz > 0.0))
    return Error{std::string(rate_is) + " " + std::to_string(mag_rate_Hz) + " Hz: not a magnetometer rate"};
  s.mag_period = *period;
  if (!tl.empty()) {
    auto coef = config::readTlCoefficients(tl);
    if (!coef) return coef.error();
    if (std::abs(coef->rate_Hz / mag_rate_Hz - 1.0) > 5e-3)
      return Error{tl + ": coefficients for " + std::to_string(coef->rate_Hz) + " Hz, " + rate_is + " " +
                   std::to_string(mag_rate_Hz) + " Hz"};
    s.tl = std::move(*coef);
    // The level is the compensated scalar's constant over the map; without
    // it the magnetometer bias starts at 0 and a level of hundreds of nT keeps
    // every sample outside the innovation gate.
    s.tl_source = tl + (s.tl->level ? " (level " + g(s.tl->level->offset_nT, "%.2f") + " nT over " +
                                          std::to_string(s.tl->level->samples) + " samples)"
                                    : std::string(" (no level: the magnetometer bias starts at 0 nT)"));
  }
  if (auto e = s.makeEngine(); !e) return Error{tl + ": " + e.error().message};
  return {};
}

}  // namespace

Result<FlightSetup> setUpFlight(const FlightSetupArgs& a) {
  FlightSetup s;
  auto fl = io::readFlightHeader(a.flight);
  if (!fl) return fl.error();
  s.flight = std::move(*fl);
  const io::FlightHeader& f = s.flight;
  auto sc = config::parseScenario(f.scenario_yaml, a.flight + " /scenario");
  if (!sc) return sc.error();
  s.scenario = std::move(*sc);
  if (!f.first_truth) return Error{a.flight + ": no /truth: the initial state is taken from it"};
  if (f.imu_rows < 2) return Error{a.flight + ": fewer than 2 IMU samples"};
  if (f.last_imu->t < f.first_imu->t)
    return Error{a.flight + ": dataset '/imu': t_s runs backwards, from " + g(f.first_imu->t.seconds()) +
                 " s in row 0 to " + g(f.last_imu->t.seconds()) + " s in row " + std::to_string(f.imu_rows - 1) +
                 " (the last): the IMU rows are in reverse time order"};
  if (auto r = checkInitialState(*f.first_truth, a.flight + ": dataset '/truth'"); !r) return r.error();

  if (!a.map.empty()) {
    auto m = io::readMap(a.map);
    if (!m) return m.error();
    s.map.emplace(std::move(*m));
    s.map_source = a.map;
  } else if (f.map) {
    s.map.emplace(*f.map);
    s.map_source = a.flight + " /map";
  } else {
    return Error{a.flight + ": no /map in the file: give --map"};
  }
  const double hi = std::max(s.map->grid().alt_m, f.max_truth_h_m);
  auto stack = mapStackFor(*s.map, hi, "the highest height of /truth and the map, " + g(hi, "%g") + " m");
  if (!stack) return Error{s.map_source + ": " + stack.error().message};
  s.maps = std::make_shared<const mag::MapStack>(std::move(*stack));
  auto field = mag::loadMainField(s.scenario.main_field, &s.field_warning);
  if (!field) return Error{"main field: " + field.error().message};
  s.field = std::make_shared<const mag::MainField>(std::move(*field));

  engine::EngineOptions& o = s.options;
  o.navigator.imu = s.scenario.imu.errors;
  if (!a.config.empty())
    if (auto r = config::readFilterConfig(a.config, o.navigator); !r) return r.error();
  o.navigator.year = s.scenario.year;
  const double imu_rate_Hz = a.imu_rate_Hz > 0.0 ? a.imu_rate_Hz : s.scenario.trajectory.rate_Hz;
  if (!(imu_rate_Hz > 0.0 && imu_rate_Hz <= kMaxRate_Hz))
    return Error{a.flight + ": the IMU rate " + std::to_string(imu_rate_Hz) +
                 " Hz (the scenario's trajectory.rate_Hz or --imu-rate) is not in (0, 10000] Hz: the nominal IMU rate "
                 "is needed (gaps and the history are judged against it)"};
  o.imu_period_s = 1.0 / imu_rate_Hz;
  const TruthSample& t0 = *f.first_truth;
  s.start.t = t0.t;
  s.start.lla = {t0.lat_rad, t0.lon_rad, t0.h_m};
  s.start.v_eb_n = t0.v_eb_n;
  s.start.q_n_b = t0.q_n_b;

  if (auto r = compensation(s, a.tl, s.scenario.scalar_mag.rate_Hz, "the flight's magnetometer runs at"); !r)
    return r.error();
  return s;
}

Result<FlightSetup> setUpLive(const LiveSetupArgs& a) {
  namespace c = magvis::constants;
  FlightSetup s;
  if (a.map.empty()) return Error{"without --flight, --map is needed"};
  if (a.start.size() != 3) return Error{"without --flight, --start LAT,LON,H is needed (degrees, degrees, metres)"};
  if (!(std::abs(a.start[0]) < 90.0) || !(std::abs(a.start[1]) <= 360.0) || !(a.start[2] >= -1e4 && a.start[2] <= 1e5))
    return Error{"--start " + g(a.start[0], "%g") + "," + g(a.start[1], "%g") + "," + g(a.start[2], "%g") +
                 ": latitude within ±90° with the poles excluded (the navigation frame is singular there), longitude "
                 "within ±360°, a height of -10 km .. 100 km"};
  if (!a.velocity.empty() && a.velocity.size() != 3) return Error{"--velocity: expected VN,VE,VD [m/s]"};
  if (!a.attitude.empty() && a.attitude.size() != 3) return Error{"--attitude: expected ROLL,PITCH,YAW [deg]"};
  if (!(a.imu_rate_Hz >= 1e-3 && a.imu_rate_Hz <= kMaxRate_Hz))
    return Error{"--imu-rate " + g(a.imu_rate_Hz, "%g") + ": expected in [0.001, 10000] Hz"};
  if (!(a.mag_rate_Hz >= 1e-3 && a.mag_rate_Hz <= kMaxRate_Hz))
    return Error{"--mag-rate " + std::to_string(a.mag_rate_Hz) + ": expected in [0.001, 10000] Hz"};
  auto m = io::readMap(a.map);  // a magvis-flight file's own map (/map) among them
  if (!m) return m.error();
  s.map.emplace(std::move(*m));
  s.map_source = a.map;
  const double hi = a.max_alt_m > 0.0 ? a.max_alt_m : a.start[2] + 3000.0;
  auto stack = mapStackFor(*s.map, std::max(hi, s.map->grid().alt_m));
  if (!stack) return Error{s.map_source + ": " + stack.error().message};
  s.maps = std::make_shared<const mag::MapStack>(std::move(*stack));
  auto field = mag::loadMainField(a.field, &s.field_warning);
  if (!field) return Error{"main field: " + field.error().message};
  s.field = std::make_shared<const mag::MainField>(std::move(*field));

  engine::EngineOptions& o = s.options;
  auto grade = ins::gradePreset(a.imu_grade);
  if (!grade) return Error{"--imu-grade '" + a.imu_grade + "': expected one of " + ins::kGradeNames};
  o.navigator.imu = *grade;
  if (!a.config.empty())
    if (auto r = config::readFilterConfig(a.config, o.navigator); !r) return r.error();
  o.navigator.year = a.year;
  o.imu_period_s = 1.0 / a.imu_rate_Hz;
  s.start.lla = {a.start[0] * c::kDegToRad, a.start[1] * c::kDegToRad, a.start[2]};
  if (!a.velocity.empty()) s.start.v_eb_n = Vec3(a.velocity[0], a.velocity[1], a.velocity[2]);
  if (!a.attitude.empty())
    s.start.q_n_b = Quat(geo::eulerToDcm(a.attitude[0] * c::kDegToRad, a.attitude[1] * c::kDegToRad,
                                         a.attitude[2] * c::kDegToRad))
                        .normalized();
  if (auto r = compensation(s, a.tl, a.mag_rate_Hz, "--mag-rate is"); !r) return r.error();
  return s;
}

Result<mag::MapStack> mapStackFor(const mag::Map& map, double max_alt_m, const std::string& what) {
  const std::string height = what.empty() ? "the highest height " + g(max_alt_m, "%g") + " m" : what;
  if (!std::isfinite(max_alt_m)) return Error{height + ": not a height"};
  // The cost first (a height of 1e7 m is years of FFT work), then at most that
  // many levels: the loop also ends where h + 100 m rounds to h (|h| > 1e18 m).
  auto cost = checkMapStackCost(map, max_alt_m, height);
  if (!cost) return cost.error();
  std::vector<double> levels;
  const double base = map.grid().alt_m;
  const auto most = static_cast<std::size_t>(cost->levels) + 1;
  for (double h = base; h < max_alt_m + 200.0 && levels.size() < most; h += 100.0) {
    levels.push_back(h);
    if (h + 100.0 == h) break;
  }
  if (levels.size() < 2) levels.push_back(base + 100.0);
  if (levels.back() == levels.front())
    return Error{"the map's altitude " + g(base, "%g") +
                 " m: its 100 m levels cannot be told apart in double precision"};
  // A map with holes (masked or NaN cells) is continued with the holes filled
  // and masked again at every level: no magnetometer update there.
  mag::ContinuationOptions o;
  o.fill_masked = true;
  return mag::MapStack::build(map, levels, o);
}

Result<std::unique_ptr<engine::Engine>> FlightSetup::makeEngine() const {
  auto e = std::make_unique<engine::Engine>(start, options, maps, field);
  if (tl) {
    if (auto r = e->setCompensation(tl->model, tl->fit.coef, mag_period, tl->use_scalar_as_bt); !r) return r.error();
    if (tl->level) e->setMagLevel(tl->level->offset_nT);
  }
  return e;
}

}  // namespace magvis::session
