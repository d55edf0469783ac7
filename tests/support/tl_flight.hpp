#pragma once
// A seeded Tolles-Lawson flight in the MagNav.jl flat layout, for the
// calibrate / compensate tests (the command line's and the library's): a
// calibration box from t = 0, then after 10 s without data (the compensator
// must restart there) a validation box, with one non-finite fluxgate sample
// 500 samples into it; the true aircraft field in `truth_aircraft`.
#include <cmath>
#include <limits>

#include "magvis/io/flat_flight.hpp"
#include "magvis/mag/main_field.hpp"
#include "magvis/sim/calibration_flight.hpp"

namespace magvis::test {

struct TlFlight {
  io::FlatColumns columns;
  Eigen::Index calibration_rows = 0;  ///< the calibration box's rows (the first ones)
};

inline TlFlight tlFlight() {
  const mag::MainField field = mag::MainField::dipoleFallback();
  const VecX coef = sim::exampleTlCoefficients();
  sim::CalibrationBoxOptions o;
  o.seed = 21;
  const auto cal = sim::simulateCalibrationFlight(o, field, mag::TlModel{}, coef);
  sim::CalibrationBoxOptions v = o;
  v.heading0_deg = 45.0;
  v.manoeuvre_period_s = 5.0;
  v.seed = 22;
  const auto val = sim::simulateCalibrationFlight(v, field, mag::TlModel{}, coef);
  const Eigen::Index nc = cal.t_s.size(), n = nc + val.t_s.size();
  auto cat = [&](const VecX& a, const VecX& b) {
    VecX r(n);
    r << a, b;
    return r;
  };
  TlFlight out;
  out.calibration_rows = nc;
  io::FlatColumns& f = out.columns;
  f.tt = cat(cal.t_s, (val.t_s.array() + cal.t_s[nc - 1] + 10.0).matrix());
  VecX fy = cat(cal.flux_y_nT, val.flux_y_nT);
  fy[nc + 500] = std::numeric_limits<double>::quiet_NaN();
  f.columns = {{"flux_a_x", cat(cal.flux_x_nT, val.flux_x_nT)},
               {"flux_a_y", fy},
               {"flux_a_z", cat(cal.flux_z_nT, val.flux_z_nT)},
               {"mag_1_uc", cat(cal.scalar_nT, val.scalar_nT)},
               {"lat", cat(cal.lat_rad, val.lat_rad) * (180.0 / M_PI)},
               {"lon", cat(cal.lon_rad, val.lon_rad) * (180.0 / M_PI)},
               {"alt", cat(cal.alt_m, val.alt_m)},
               {"truth_aircraft", cat(cal.aircraft_nT, val.aircraft_nT)}};
  return out;
}

}  // namespace magvis::test
