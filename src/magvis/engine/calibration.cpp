#include "magvis/engine/calibration.hpp"

#include <algorithm>

namespace magvis::engine {

void InFlightCalibration::add(Time t, const Vec3& flux_nT, double scalar_nT, const geo::Lla& p_est) {
  if (done_ || t < t0_ || t > t1_) return;
  flux_.push_back(flux_nT);
  scalar_.push_back(scalar_nT);
  p_.push_back(p_est);
}

Result<CalibrationResult> InFlightCalibration::finish(const mag::MainField& field, double year,
                                                      const mag::MapStack& maps) {
  done_ = true;
  const auto n = static_cast<Eigen::Index>(flux_.size());
  VecX x(n), y(n), z(n), s(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    x[i] = flux_[k].x();
    y[i] = flux_[k].y();
    z[i] = flux_[k].z();
    s[i] = scalar_[k];
  }
  auto fit = mag::fitTollesLawson(x, y, z, s, o_);
  if (!fit) return fit.error();
  CalibrationResult r;
  r.fit = *fit;
  const VecX aircraft = mag::tlAircraftField(x, y, z, s, o_.model, o_.use_scalar_as_bt, fit->coef);
  std::vector<double> residual;
  residual.reserve(flux_.size());
  const auto& lv = maps.levels();
  for (Eigen::Index i = 0; i < n; ++i) {
    const geo::Lla& p = p_[static_cast<std::size_t>(i)];
    const double h = std::clamp(p.h_m, lv.front().grid().alt_m, lv.back().grid().alt_m);
    const mag::StackSample m = maps.at(p.lat_rad, p.lon_rad, h);
    if (!m.valid) continue;
    residual.push_back(s[i] - aircraft[i] - field.at(year, p).total_nT - m.map.value_nT);
  }
  if (!residual.empty()) {
    auto mid = residual.begin() + static_cast<std::ptrdiff_t>(residual.size() / 2);
    std::nth_element(residual.begin(), mid, residual.end());
    r.level_offset_nT = *mid;
    r.level_samples = residual.size();
  }
  return r;
}

}  // namespace magvis::engine
