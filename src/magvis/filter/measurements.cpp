#include "magvis/filter/measurements.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace magvis::filter {

Measurement<1> scalarMagMeasurement(double anomaly_nT, const geo::Lla& p, double mag_bias_nT, const mag::MapStack& maps,
                                    double sigma_nT, double* map_sigma_nT) {
  Measurement<1> m;
  if (map_sigma_nT) *map_sigma_nT = std::numeric_limits<double>::quiet_NaN();
  // A flight at (or just below) the lowest level, or above the highest, reads
  // the nearest level: the height error is metres, the levels 100 m apart, and
  // the vertical gradient still enters H.
  const auto& lv = maps.levels();
  const double h = std::clamp(p.h_m, lv.front().grid().alt_m, lv.back().grid().alt_m);
  const mag::StackSample s = maps.at(p.lat_rad, p.lon_rad, h);
  // Off the map, in a hole of it, or (never expected) a value that is not a number: no update.
  if (!s.valid || !std::isfinite(s.map.value_nT) || !std::isfinite(s.map.dN_nT_per_m) ||
      !std::isfinite(s.map.dE_nT_per_m) || !std::isfinite(s.dUp_nT_per_m))
    return m;
  m.innovation[0] = anomaly_nT - (s.map.value_nT + mag_bias_nT);
  m.H(0, st::kPos.idx + 0) = s.map.dN_nT_per_m;
  m.H(0, st::kPos.idx + 1) = s.map.dE_nT_per_m;
  m.H(0, st::kPos.idx + 2) = -s.dUp_nT_per_m;
  m.H(0, st::kMagBias.idx) = 1.0;
  m.R(0, 0) = sigma_nT * sigma_nT;
  m.valid = true;
  if (map_sigma_nT) *map_sigma_nT = s.map.sigma_nT;
  return m;
}

Measurement<3> positionFixMeasurement(const geo::Lla& fix, const Mat3& cov, const geo::Lla& p) {
  Measurement<3> m;
  m.innovation = geo::llaToNed(fix, p);
  m.H.block<3, 3>(0, st::kPos.idx).setIdentity();
  m.R = cov;
  m.valid = true;
  return m;
}

Measurement<2> positionFixMeasurement2(const geo::Lla& fix, const Mat2& cov, const geo::Lla& p) {
  Measurement<2> m;
  m.innovation = geo::llaToNed(fix, p).head<2>();
  m.H.block<2, 2>(0, st::kPos.idx).setIdentity();
  m.R = cov;
  m.valid = true;
  return m;
}

Measurement<1> baroMeasurement(double alt_m, const geo::Lla& p, double baro_bias_m, double sigma_m) {
  Measurement<1> m;
  m.innovation[0] = alt_m - (p.h_m + baro_bias_m);
  m.H(0, st::kPos.idx + 2) = -1.0;
  m.H(0, st::kBaroBias.idx) = 1.0;
  m.R(0, 0) = sigma_m * sigma_m;
  m.valid = true;
  return m;
}

}  // namespace magvis::filter
