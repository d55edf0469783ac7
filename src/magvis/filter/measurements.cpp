#include "magvis/filter/measurements.hpp"

#include <Eigen/Cholesky>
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
  const mag::StackSample s = maps.at(p.lat_rad, p.lon_rad, h, mag::Interpolation::kBicubic);
  // Off the map, in a hole of it, or (never expected) a value that is not a number: no update.
  if (!s.valid || !std::isfinite(s.map.value_nT) || !std::isfinite(s.map.dN_nT_per_m) ||
      !std::isfinite(s.map.dE_nT_per_m) || !std::isfinite(s.dUp_nT_per_m))
    return m;
  m.innovation[0] = anomaly_nT - (s.map.value_nT + mag_bias_nT);
  m.H(0, st::kPos.idx + 0) = s.map.dN_nT_per_m;
  m.H(0, st::kPos.idx + 1) = s.map.dE_nT_per_m;
  m.H(0, st::kPos.idx + 2) = -s.dUp_nT_per_m;
  m.H(0, st::kMagBias.idx) = 1.0;
  m.H(0, st::kMapError.idx) = 1.0;
  m.R(0, 0) = sigma_nT * sigma_nT;
  m.valid = true;
  if (map_sigma_nT) *map_sigma_nT = s.map.sigma_nT;
  return m;
}

Measurement<1> scalarMagMeasurementStatistical(double anomaly_nT, const geo::Lla& p, double mag_bias_nT,
                                               const mag::MapStack& maps, double sigma_nT, const Mat2& P_ne,
                                               double* map_sigma_nT, double* linearization_var_nT2) {
  Measurement<1> m = scalarMagMeasurement(anomaly_nT, p, mag_bias_nT, maps, sigma_nT, map_sigma_nT);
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
  m.innovation[0] = anomaly_nT - (mean + mag_bias_nT);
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
