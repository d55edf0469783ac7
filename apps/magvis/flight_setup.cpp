#include "flight_setup.hpp"

#include <algorithm>
#include <cmath>

#include "magvis/io/filter_config.hpp"
#include "magvis/io/map_file.hpp"
#include "run_eval.hpp"

namespace magvis::app {

Result<FlightSetup> setUpFlight(const FlightSetupArgs& a) {
  FlightSetup s;
  auto fl = io::readFlight(a.flight);
  if (!fl) return fl.error();
  s.flight = std::move(*fl);
  const io::RecordedFlight& f = s.flight;
  if (f.truth.empty()) return Error{a.flight + ": no /truth: the initial state is taken from it"};
  if (f.imu.size() < 2) return Error{a.flight + ": fewer than 2 IMU samples"};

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
  double hi = s.map->grid().alt_m;
  for (const auto& t : f.truth) hi = std::max(hi, t.h_m);
  auto stack = mapStackFor(*s.map, hi);
  if (!stack) return Error{s.map_source + ": " + stack.error().message};
  s.maps = std::make_shared<const mag::MapStack>(std::move(*stack));
  auto field = mag::loadMainField(f.scenario.main_field, &s.field_warning);
  if (!field) return Error{"main field: " + field.error().message};
  s.field = std::make_shared<const mag::MainField>(std::move(*field));

  engine::EngineOptions& o = s.options;
  o.navigator.imu = f.scenario.imu.errors;
  if (!a.config.empty())
    if (auto r = io::readFilterConfig(a.config, o.navigator); !r) return r.error();
  o.navigator.year = f.scenario.year;
  o.imu_period_s = f.imu[1].t.seconds() - f.imu[0].t.seconds();
  s.start.t = f.truth.front().t;
  s.start.lla = {f.truth.front().lat_rad, f.truth.front().lon_rad, f.truth.front().h_m};
  s.start.v_eb_n = f.truth.front().v_eb_n;
  s.start.q_n_b = f.truth.front().q_n_b;

  s.mag_period = Time::fromSeconds(1.0 / f.scenario.scalar_mag.rate_Hz);
  if (!a.tl.empty()) {
    auto coef = io::readTlCoefficients(a.tl);
    if (!coef) return coef.error();
    if (std::abs(coef->rate_Hz / f.scenario.scalar_mag.rate_Hz - 1.0) > 5e-3)
      return Error{a.tl + ": coefficients for " + std::to_string(coef->rate_Hz) +
                   " Hz, the flight's magnetometer runs at " + std::to_string(f.scenario.scalar_mag.rate_Hz) + " Hz"};
    s.tl = std::move(*coef);
    s.tl_source = a.tl;
  }
  // Checked once here, so makeEngine() cannot fail on it later.
  if (auto e = s.makeEngine(); !e) return Error{a.tl + ": " + e.error().message};
  return s;
}

Result<std::unique_ptr<engine::Engine>> FlightSetup::makeEngine() const {
  auto e = std::make_unique<engine::Engine>(start, options, maps, field);
  if (tl)
    if (auto r = e->setCompensation(tl->model, tl->fit.coef, mag_period, tl->use_scalar_as_bt); !r) return r.error();
  return e;
}

}  // namespace magvis::app
