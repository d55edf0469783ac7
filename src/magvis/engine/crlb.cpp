#include "magvis/engine/crlb.hpp"

#include <cmath>

#include "magvis/filter/measurements.hpp"
#include "magvis/ins/pinson.hpp"

namespace magvis::engine {

namespace st = filter::st;

Crlb::Crlb(const NavigatorOptions& o, std::shared_ptr<const mag::MapStack> maps)
    : o_(o),
      maps_(std::move(maps)),
      kf_(initialCovariance(o)),
      noise_(filterNoise(o)),
      map_sigma_nT_(o.map_error_sigma_nT),
      map_sigma_factor_(continuedErrorTable(o, maps_.get())) {}

void Crlb::truth(const TruthSample& t, double dt_s) {
  truth_ = t;
  f_n_sum_ += t.q_n_b.toRotationMatrix() * t.f_ib_b * dt_s;
  dt_sum_ += dt_s;
  if (o_.propagation == CovariancePropagation::kEveryImu) propagate();
}

void Crlb::propagate() {
  if (dt_sum_ <= 0.0) return;
  ins::PinsonPoint p;
  p.lat_rad = truth_.lat_rad;
  p.h_m = truth_.h_m;
  p.v_eb_n = truth_.v_eb_n;
  p.f_ib_n = f_n_sum_ / dt_sum_;
  p.C_n_b = truth_.q_n_b.toRotationMatrix();
  const auto d = errorStateDiscrete(p, noise_, o_, dt_sum_, map_sigma_nT_);
  kf_.predict(d.Phi, d.Qd);
  if (last_C_n_b_) kf_.addVariance(st::kMagBias.idx, attitudeBiasVariance(o_, *last_C_n_b_, p.C_n_b));
  last_C_n_b_ = p.C_n_b;
  f_n_sum_.setZero();
  dt_sum_ = 0.0;
}

void Crlb::magnetometer() {
  propagate();
  const geo::Lla p{truth_.lat_rad, truth_.lon_rad, truth_.h_m};
  filter::MapErrorAt here;
  auto m = filter::scalarMagMeasurement(0.0, p, 0.0, *maps_, o_.mag_noise_nT, &here);
  if (!m.valid) return;
  if (!o_.mag_vertical_gradient) m.H(0, st::kPos.idx + 2) = 0.0;
  // The map's error as the navigator models it (its state, and with
  // use_map_sigma the map's 1σ): the bound includes what the map does not know.
  map_sigma_nT_ = mapErrorSigma(o_, map_sigma_factor_, here.map_sigma_nT, p.h_m - maps_->baseAltitude(),
                                here.continuation_nT);
  (void)kf_.update<1>(Vec<1>::Zero(), m.H, m.R, 0.0);
}

void Crlb::positionFix(const Mat3& cov) {
  propagate();
  Mat<3, st::kDim> H = Mat<3, st::kDim>::Zero();
  H.block<3, 3>(0, st::kPos.idx).setIdentity();
  (void)kf_.update<3>(Vec3::Zero(), H, cov, 0.0);
}

void Crlb::positionFix(const PositionFix& f) {
  if (f.has_height) {
    positionFix(f.cov_ned_m2);
    return;
  }
  propagate();
  const geo::Lla p{truth_.lat_rad, truth_.lon_rad, truth_.h_m};
  const Mat2 cov_ne = f.cov_ned_m2.topLeftCorner<2, 2>();
  const auto m = filter::positionFixMeasurement2(p, cov_ne, p);
  (void)kf_.update<2>(Vec2::Zero(), m.H, m.R, 0.0);
}

void Crlb::baro() {
  propagate();
  const auto m = filter::baroMeasurement(0.0, geo::Lla{truth_.lat_rad, truth_.lon_rad, truth_.h_m}, 0.0,
                                         o_.baro_noise_m);
  (void)kf_.update<1>(Vec<1>::Zero(), m.H, m.R, 0.0);
}

double Crlb::horizontal() const { return std::sqrt(kf_.P()(0, 0) + kf_.P()(1, 1)); }

}  // namespace magvis::engine
