#include "magvis/engine/calibration.hpp"

#include <algorithm>
#include <cmath>

namespace magvis::engine {

LevelOffset levelOffset(const VecX& compensated_nT, const std::vector<geo::Lla>& positions, const mag::MainField& field,
                        double year, const mag::MapStack& maps) {
  std::vector<double> residual;
  residual.reserve(positions.size());
  const auto& lv = maps.levels();
  for (Eigen::Index i = 0; i < compensated_nT.size() && static_cast<std::size_t>(i) < positions.size(); ++i) {
    const geo::Lla& p = positions[static_cast<std::size_t>(i)];
    const double h = std::clamp(p.h_m, lv.front().grid().alt_m, lv.back().grid().alt_m);
    const mag::StackSample m = maps.at(p.lat_rad, p.lon_rad, h, mag::Interpolation::kBicubic);
    if (!m.valid || !std::isfinite(compensated_nT[i])) continue;
    residual.push_back(compensated_nT[i] - field.at(year, p).total_nT - m.map.value_nT);
  }
  LevelOffset out;
  if (!residual.empty()) {
    auto mid = residual.begin() + static_cast<std::ptrdiff_t>(residual.size() / 2);
    std::nth_element(residual.begin(), mid, residual.end());
    out.offset_nT = *mid;
    out.samples = residual.size();
  }
  return out;
}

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
  const LevelOffset level = levelOffset(s - aircraft, p_, field, year, maps);
  r.level_offset_nT = level.offset_nT;
  r.level_samples = level.samples;
  return r;
}

}  // namespace magvis::engine
