#include "magvis/filter/measurements.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

namespace magvis::filter {

Measurement<1> scalarMagMeasurement(double anomaly_nT, const geo::Lla& p, double mag_bias_nT, const mag::MapStack& maps,
                                    double sigma_nT, MapErrorAt* map_error) {
  Measurement<1> m;
  if (map_error) *map_error = MapErrorAt{};
  // Above the highest level the highest is read (the stack reaches 100 m
  // above the highest height flown). Below the lowest the field is continued
  // down to first order, F(z₀) + ∂F/∂z (h − z₀), the height H takes, and
  // the second-order term it leaves, ½ ∂²F/∂z² (h − z₀)², is in R.
  const auto& lv = maps.levels();
  const double z0 = lv.front().grid().alt_m;
  const double h = std::clamp(p.h_m, z0, lv.back().grid().alt_m);
  const mag::StackSample s = maps.at(p.lat_rad, p.lon_rad, h, mag::Interpolation::kBicubic);
  // Off the map, in a hole of it, or (never expected) a value that is not a number: no update.
  if (!s.valid || !std::isfinite(s.map.value_nT) || !std::isfinite(s.map.dN_nT_per_m) ||
      !std::isfinite(s.map.dE_nT_per_m) || !std::isfinite(s.dUp_nT_per_m))
    return m;
  const double below = std::min(p.h_m - z0, 0.0);
  double extrapolation_nT = 0.0;
  if (below < 0.0) {
    const double dz = std::min(10.0, lv[1].grid().alt_m - z0);
    const mag::StackSample s1 = maps.at(p.lat_rad, p.lon_rad, z0 + dz, mag::Interpolation::kBicubic);
    if (s1.valid && std::isfinite(s1.dUp_nT_per_m))
      extrapolation_nT = 0.5 * (s1.dUp_nT_per_m - s.dUp_nT_per_m) / dz * below * below;
  }
  const double value_nT = s.map.value_nT + s.dUp_nT_per_m * below;
  m.innovation[0] = anomaly_nT - (value_nT + mag_bias_nT);
  m.H(0, st::kPos.idx + 0) = s.map.dN_nT_per_m;
  m.H(0, st::kPos.idx + 1) = s.map.dE_nT_per_m;
  m.H(0, st::kPos.idx + 2) = -s.dUp_nT_per_m;
  m.H(0, st::kMagBias.idx) = 1.0;
  m.H(0, st::kMapError.idx) = 1.0;
  const mag::StackError e = maps.errorAt(p.lat_rad, p.lon_rad, h);
  m.R(0, 0) = sigma_nT * sigma_nT + e.unresolved_nT * e.unresolved_nT + extrapolation_nT * extrapolation_nT;
  m.valid = true;
  if (map_error) *map_error = MapErrorAt{s.map.sigma_nT, e.continuation_nT};
  return m;
}

Measurement<1> scalarMagMeasurementStatistical(double anomaly_nT, const geo::Lla& p, double mag_bias_nT,
                                               const mag::MapStack& maps, double sigma_nT, const Mat2& P_ne,
                                               MapErrorAt* map_error, double* linearization_var_nT2) {
  Measurement<1> m = scalarMagMeasurement(anomaly_nT, p, mag_bias_nT, maps, sigma_nT, map_error);
  if (linearization_var_nT2) *linearization_var_nT2 = 0.0;
  if (!m.valid) return m;
  const Eigen::LLT<Mat2> llt(P_ne);
  if (llt.info() != Eigen::Success) return m;  // no spread to linearize over: the local measurement
  const Mat2 L = llt.matrixL();
  // Gauss-Hermite nodes and weights of N(0, 1), 5 points (probabilists').
  constexpr double z[5] = {-2.856970013872806, -1.355626179974266, 0.0, 1.355626179974266, 2.856970013872806};
  constexpr double w[5] = {0.011257411327721, 0.222075922005613, 0.533333333333333, 0.222075922005613,
                           0.011257411327721};
  const auto& lv = maps.levels();
  const double h = std::clamp(p.h_m, lv.front().grid().alt_m, lv.back().grid().alt_m);
  // Below the lowest level, the same first-order continuation at every point.
  const double down_nT = -m.H(0, st::kPos.idx + 2) * std::min(p.h_m - lv.front().grid().alt_m, 0.0);
  double v[5][5];
  double mean = 0.0;
  Vec2 b = Vec2::Zero();  // the plane's slope in the whitened coordinates
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      const Vec2 d = L * Vec2(z[i], z[j]);
      const geo::Lla q = geo::nedToLla(Vec3(d.x(), d.y(), 0.0), p);
      const mag::StackSample s = maps.at(q.lat_rad, q.lon_rad, h, mag::Interpolation::kBicubic);
      if (!s.valid || !std::isfinite(s.map.value_nT)) {
        m.valid = false;
        return m;
      }
      v[i][j] = s.map.value_nT;
      const double wij = w[i] * w[j];
      mean += wij * v[i][j];
      b += wij * v[i][j] * Vec2(z[i], z[j]);
    }
  // The weights are an orthogonal design (Σw z = 0, Σw z zᵀ = I): the
  // weighted least-squares plane is mean + bᵀ ζ.
  double misfit = 0.0;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      const double e = v[i][j] - mean - b.dot(Vec2(z[i], z[j]));
      misfit += w[i] * w[j] * e * e;
    }
  // δ = L ζ: the slope in metres is L⁻ᵀ b.
  const Vec2 g = L.transpose().triangularView<Eigen::Upper>().solve(b);
  m.innovation[0] = anomaly_nT - (mean + down_nT + mag_bias_nT);
  m.H(0, st::kPos.idx + 0) = g.x();
  m.H(0, st::kPos.idx + 1) = g.y();
  m.R(0, 0) += misfit;
  if (linearization_var_nT2) *linearization_var_nT2 = misfit;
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
