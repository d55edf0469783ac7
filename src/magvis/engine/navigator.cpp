#include "magvis/engine/navigator.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "magvis/core/assert.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/filter/measurements.hpp"
#include "magvis/geo/attitude.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/ins/pinson.hpp"

namespace magvis::engine {

namespace st = filter::st;

filter::StateMat initialCovariance(const NavigatorOptions& o) {
  const ins::ImuErrorSi e = ins::toSi(o.imu);
  filter::StateVec d;
  const double ab = e.accel_bias_turn_on * e.accel_bias_turn_on + e.accel_bias_fogm_sigma * e.accel_bias_fogm_sigma;
  const double gb = e.gyro_bias_turn_on * e.gyro_bias_turn_on + e.gyro_bias_fogm_sigma * e.gyro_bias_fogm_sigma;
  d << Vec3::Constant(o.init_pos_sigma_m * o.init_pos_sigma_m),
      Vec3::Constant(o.init_vel_sigma_m_s * o.init_vel_sigma_m_s), o.init_tilt_sigma_rad * o.init_tilt_sigma_rad,
      o.init_tilt_sigma_rad * o.init_tilt_sigma_rad, o.init_heading_sigma_rad * o.init_heading_sigma_rad,
      Vec3::Constant(ab), Vec3::Constant(gb), o.mag_bias_sigma_nT * o.mag_bias_sigma_nT,
      o.baro_bias_sigma_m * o.baro_bias_sigma_m, o.map_error_sigma_nT * o.map_error_sigma_nT;
  return d.asDiagonal();
}

ins::PinsonNoise filterNoise(const NavigatorOptions& o) {
  ins::PinsonNoise n = ins::pinsonNoise(o.imu);
  const ins::ImuErrorSi e = ins::toSi(o.imu);
  if (n.accel_bias_sigma <= 0.0) n.accel_bias_sigma = e.accel_bias_turn_on;
  if (n.gyro_bias_sigma <= 0.0) n.gyro_bias_sigma = e.gyro_bias_turn_on;
  return n;
}

ins::Discrete<st::kDim> errorStateDiscrete(const ins::PinsonPoint& p, const ins::PinsonNoise& n,
                                           const NavigatorOptions& o, double dt, double map_sigma_nT) {
  const auto d15 = ins::pinsonDiscrete(p, n, dt, ins::Discretization::kTrapezoidal);
  ins::Discrete<st::kDim> d;
  d.Phi.setIdentity();
  d.Qd.setZero();
  d.Phi.topLeftCorner<15, 15>() = d15.Phi;
  d.Qd.topLeftCorner<15, 15>() = d15.Qd;
  const double am = std::exp(-dt / o.mag_bias_tau_s), ab = std::exp(-dt / o.baro_bias_tau_s);
  d.Phi(st::kMagBias.idx, st::kMagBias.idx) = am;
  d.Phi(st::kBaroBias.idx, st::kBaroBias.idx) = ab;
  d.Qd(st::kMagBias.idx, st::kMagBias.idx) = o.mag_bias_sigma_nT * o.mag_bias_sigma_nT * (1.0 - am * am);
  d.Qd(st::kBaroBias.idx, st::kBaroBias.idx) = o.baro_bias_sigma_m * o.baro_bias_sigma_m * (1.0 - ab * ab);
  // The map error over the distance flown: the increments of a Gauss-Markov
  // process in distance (a stationary aircraft sees the same map error).
  const double sm = std::isnan(map_sigma_nT) ? o.map_error_sigma_nT : map_sigma_nT;
  const double ds = std::hypot(p.v_eb_n.x(), p.v_eb_n.y()) * dt;
  const double aw = o.map_error_length_m > 0.0 ? std::exp(-ds / o.map_error_length_m) : 0.0;
  d.Phi(st::kMapError.idx, st::kMapError.idx) = aw;
  d.Qd(st::kMapError.idx, st::kMapError.idx) = sm * sm * (1.0 - aw * aw);
  return d;
}

double attitudeBiasVariance(const NavigatorOptions& o, const Mat3& C_prev, const Mat3& C_now) {
  if (!(o.mag_bias_attitude_sigma_nT > 0.0)) return 0.0;
  const double theta = Eigen::AngleAxisd(C_prev.transpose() * C_now).angle();
  return o.mag_bias_attitude_sigma_nT * o.mag_bias_attitude_sigma_nT * theta / constants::kPi;
}

Navigator::Navigator(const ins::NavState& initial, const NavigatorOptions& o, std::shared_ptr<const mag::MapStack> maps,
                     std::shared_ptr<const mag::MainField> main_field)
    : o_(o),
      maps_(std::move(maps)),
      field_(std::move(main_field)),
      ins_(initial),
      kf_(initialCovariance(o)),
      noise_(filterNoise(o)),
      map_sigma_nT_(o.map_error_sigma_nT),
      map_sigma_factor_(continuedErrorTable(o, maps_.get())) {}

void Navigator::imu(const ImuSample& s) {
  MAGVIS_ASSERT(!openLoop(), "imu() needs Loop::kClosed");
  ins_.step(ins::removeBias(s, b_a_, b_g_));
  last_imu_ = s;
  f_n_sum_ += ins_.f_ib_n() * s.dt.seconds();
  dt_sum_ += s.dt.seconds();
  if (o_.propagation == CovariancePropagation::kEveryImu) propagate();
}

void Navigator::bridge(Time t) {
  MAGVIS_ASSERT(!openLoop(), "bridge() needs Loop::kClosed");
  const double gap = (t - ins_.state().t).seconds();
  if (!(gap > 0.0) || !last_imu_) return;
  ImuSample held;
  held.t = t;
  held.dt = t - ins_.state().t;
  const double scale = gap / last_imu_->dt.seconds();
  held.dtheta_b = last_imu_->dtheta_b * scale;
  held.dv_b = last_imu_->dv_b * scale;
  ins_.resetHistory();
  ins_.step(ins::removeBias(held, b_a_, b_g_));
  ins_.resetHistory();
  f_n_sum_ += ins_.f_ib_n() * gap;
  dt_sum_ += gap;
  propagate();
  // What holding the rates may miss: white acceleration and angular rate over
  // the gap (velocity σ_a·T, position σ_a·T²/2, tilt σ_ω·T, fully correlated).
  filter::StateMat Q = filter::StateMat::Zero();
  const double sa = o_.gap_accel_sigma_m_s2, sw = o_.gap_rate_sigma_rad_s;
  for (int k = 0; k < 3; ++k) {
    Q(st::kPos.idx + k, st::kPos.idx + k) = sa * sa * gap * gap * gap * gap / 4.0;
    Q(st::kVel.idx + k, st::kVel.idx + k) = sa * sa * gap * gap;
    Q(st::kPos.idx + k, st::kVel.idx + k) = Q(st::kVel.idx + k, st::kPos.idx + k) = sa * sa * gap * gap * gap / 2.0;
    Q(st::kAtt.idx + k, st::kAtt.idx + k) = sw * sw * gap * gap;
  }
  kf_.predict(filter::StateMat::Identity(), Q);
}

void Navigator::predictErrors(const ins::PinsonPoint& p, double dt) {
  const auto d = errorStateDiscrete(p, noise_, o_, dt, map_sigma_nT_);
  kf_.predict(d.Phi, d.Qd);
  if (last_C_n_b_) kf_.addVariance(st::kMagBias.idx, attitudeBiasVariance(o_, *last_C_n_b_, p.C_n_b));
  last_C_n_b_ = p.C_n_b;
  // The bias and map-error estimates decay with their Gauss-Markov models.
  b_mag_ *= d.Phi(st::kMagBias.idx, st::kMagBias.idx);
  b_baro_ *= d.Phi(st::kBaroBias.idx, st::kBaroBias.idx);
  b_map_ *= d.Phi(st::kMapError.idx, st::kMapError.idx);
}

void Navigator::propagate() {
  if (dt_sum_ <= 0.0) return;
  const ins::NavState& x = ins_.state();
  ins::PinsonPoint p;
  p.lat_rad = x.lla.lat_rad;
  p.h_m = x.lla.h_m;
  p.v_eb_n = x.v_eb_n;
  p.f_ib_n = f_n_sum_ / dt_sum_;
  p.C_n_b = x.C_n_b();
  predictErrors(p, dt_sum_);
  f_n_sum_.setZero();
  dt_sum_ = 0.0;
}

namespace {
// The navigation state corrected by the error state dx (truth = estimate + error).
ins::NavState applyErrors(ins::NavState s, const filter::StateVec& dx) {
  const double L = s.lla.lat_rad, h = s.lla.h_m;
  s.lla.lat_rad += dx[0] / geo::metresPerRadianLat(L, h);
  s.lla.lon_rad += dx[1] / geo::metresPerRadianLon(L, h);
  s.lla.h_m -= dx[2];
  s.v_eb_n += dx.segment<3>(st::kVel.idx);
  s.q_n_b = Quat(geo::removeTilt(s.C_n_b(), dx.segment<3>(st::kAtt.idx))).normalized();
  return s;
}
}  // namespace

ins::NavState toNavState(const InsSolutionSample& e) {
  ins::NavState s;
  s.t = e.t;
  s.lla = {e.lat_rad, e.lon_rad, e.h_m};
  s.v_eb_n = e.v_eb_n;
  s.q_n_b = e.q_n_b;
  return s;
}

void Navigator::externalIns(const InsSolutionSample& e) {
  MAGVIS_ASSERT(openLoop(), "externalIns() needs Loop::kOpen");
  if (ext_) {
    const double dt = (e.t - ext_->t).seconds();
    ins::PinsonPoint p;
    p.lat_rad = ext_->lat_rad;
    p.h_m = ext_->h_m;
    p.v_eb_n = ext_->v_eb_n;
    p.f_ib_n = ext_->f_ib_n;
    p.C_n_b = ext_->q_n_b.toRotationMatrix();
    predictErrors(p, dt);
  }
  ext_ = e;
  corrected_ = applyErrors(toNavState(e), kf_.x());
}

void Navigator::applyCorrection() {
  if (openLoop()) {
    if (ext_) corrected_ = applyErrors(toNavState(*ext_), kf_.x());
  } else {
    inject();
  }
}

void Navigator::inject() {
  const filter::StateVec& dx = kf_.x();
  ins_.setState(applyErrors(ins_.state(), dx));
  b_a_ += dx.segment<3>(st::kAccBias.idx);
  b_g_ += dx.segment<3>(st::kGyroBias.idx);
  b_mag_ += dx[st::kMagBias.idx];
  b_baro_ += dx[st::kBaroBias.idx];
  b_map_ += dx[st::kMapError.idx];
  kf_.resetErrors();
}

ins::NavState Navigator::predictedAt(Time t, double* dt_s) const {
  const ins::NavState& now = state();
  const double dt = (t - now.t).seconds();
  if (dt_s) *dt_s = 0.0;
  if (!(dt > 0.0)) return now;
  if (dt_s) *dt_s = dt;
  if (openLoop()) {
    // The external INS carries no rates: its position advanced on its velocity.
    ins::NavState p = now;
    p.t = t;
    p.lla.lat_rad += now.v_eb_n.x() * dt / geo::metresPerRadianLat(now.lla.lat_rad, now.lla.h_m);
    p.lla.lon_rad += now.v_eb_n.y() * dt / geo::metresPerRadianLon(now.lla.lat_rad, now.lla.h_m);
    p.lla.h_m -= now.v_eb_n.z() * dt;
    return p;
  }
  if (!last_imu_) return now;
  // The strapdown step over [t_k, t] on the last interval's rates, scaled to
  // dt (the first part of the next interval, as a split IMU interval would
  // integrate it up to the change of rates over dt).
  ImuSample held;
  held.t = t;
  held.dt = t - now.t;
  const double scale = dt / last_imu_->dt.seconds();
  held.dtheta_b = last_imu_->dtheta_b * scale;
  held.dv_b = last_imu_->dv_b * scale;
  ins::Strapdown ahead = ins_;
  ahead.resetHistory();
  ahead.step(ins::removeBias(held, b_a_, b_g_));
  return ahead.state();
}

namespace {
// H of a measurement at t = t_k + dt, with respect to the error state at t_k:
// H·Φ(t, t_k) to first order, δp(t) = δp(t_k) + δv(t_k)·dt (position errors in
// N, E, D metres, velocity errors N, E, D: ins/error_state.hpp).
template <int M>
void carryBack(Mat<M, st::kDim>& H, double dt) {
  if (dt == 0.0) return;
  H.template middleCols<3>(st::kVel.idx) += H.template middleCols<3>(st::kPos.idx) * dt;
}
}  // namespace

double mapErrorSigma(const NavigatorOptions& o, const mag::ContinuedErrorTable& g, double map_sigma_nT, double dz,
                     double continuation_nT) {
  const double own = o.use_map_sigma && std::isfinite(map_sigma_nT) ? map_sigma_nT * g.at(dz) : o.map_error_sigma_nT;
  return std::hypot(own, continuation_nT);
}

mag::ContinuedErrorTable continuedErrorTable(const NavigatorOptions& o, const mag::MapStack* maps) {
  if (!maps || maps->levels().empty()) return {};
  return mag::ContinuedErrorTable(o.map_error_length_m, maps->levels().back().grid().alt_m - maps->baseAltitude());
}

filter::UpdateReport Navigator::updateScalarMag(Time t, double compensated_nT) {
  propagate();
  double dt = 0.0;
  const geo::Lla p = predictedAt(t, &dt).lla;
  const double anomaly = o_.mag_is_anomaly ? compensated_nT : compensated_nT - field_->at(o_.year, p).total_nT;
  last_anomaly_ = anomaly;
  filter::MapErrorAt here;
  auto m = o_.mag_linearization == MagLinearization::kStatistical
               ? filter::scalarMagMeasurementStatistical(anomaly, p, magBias() + mapError(), *maps_, o_.mag_noise_nT,
                                                         kf_.P().block<2, 2>(st::kPos.idx, st::kPos.idx), &here)
               : filter::scalarMagMeasurement(anomaly, p, magBias() + mapError(), *maps_, o_.mag_noise_nT, &here);
  last_off_map_ = !m.valid;
  if (!m.valid) return filter::UpdateReport{};
  if (!o_.mag_vertical_gradient) m.H(0, st::kPos.idx + 2) = 0.0;
  // The map's 1σ here is the map error's from now on (its variance moves
  // towards it as the aircraft flies on).
  map_sigma_nT_ = mapErrorSigma(o_, map_sigma_factor_, here.map_sigma_nT, p.h_m - maps_->baseAltitude(),
                                here.continuation_nT);
  carryBack(m.H, dt);
  // Iterated: refused by the gate on the first linearization, the EKF
  // update below refuses it again with its report; accepted, it takes the
  // last linearization without a second gate.
  const bool iterated = o_.mag_update_iterations > 1 && iterateScalarMag(anomaly, p, dt, m);
  const auto r = kf_.update<1>(m.innovation, m.H, m.R, iterated ? 0.0 : o_.gate_probability);
  if (!r.accepted) return magStep(m, r);
  n_gated_mag_ = 0;
  applyCorrection();
  return r;
}

filter::UpdateReport Navigator::magStep(const filter::Measurement<1>& m, const filter::UpdateReport& refused) {
  const int k = std::min(o_.mag_step_count, kMaxGatedMag);
  if (refused.reason != filter::RejectReason::kGate || k <= 0) return refused;
  if (n_gated_mag_ == kMaxGatedMag) {
    std::copy(gated_mag_.begin() + 1, gated_mag_.end(), gated_mag_.begin());
    --n_gated_mag_;
  }
  gated_mag_[static_cast<std::size_t>(n_gated_mag_++)] = m.innovation[0];
  const int need = std::max(k, 3);
  if (n_gated_mag_ < need) return refused;
  const double* last = &gated_mag_[static_cast<std::size_t>(n_gated_mag_ - need)];
  double mean = 0.0;
  for (int i = 0; i < need; ++i) mean += last[i] / need;
  const double bound = 3.0 * std::sqrt(m.R(0, 0)) + 0.05 * std::abs(mean);
  for (int i = 0; i < need; ++i)
    if (!(std::abs(last[i] - mean) <= bound)) return refused;  // not one level: an outlier run, a turn
  // The bias stepped: its variance grows by the step, and the reading is fused (gated still, on the grown P).
  kf_.addVariance(st::kMagBias.idx, mean * mean);
  const auto r = kf_.update<1>(m.innovation, m.H, m.R, o_.gate_probability);
  if (!r.accepted) return r;
  n_gated_mag_ = 0;
  ++mag_steps_;
  applyCorrection();
  return r;
}

bool Navigator::iterateScalarMag(double anomaly_nT, const geo::Lla& p, double dt, filter::Measurement<1>& m) {
  // The iterated EKF for one scalar (Bell & Cathey 1993): with the prior x̄
  // and the linearization point x̄ + η_i, η_{i+1} = K_i (ν_i + H_i η_i), K_i
  // from H_i, ν_i = z − h(x̄ + η_i). The last step is the EKF update with
  // H_N and the innovation ν_N + H_N η_N, which kf_.update then applies.
  const filter::StateMat& P = kf_.P();
  const double R = m.R(0, 0);
  const double S0 = m.H.dot(P * m.H.transpose()) + R;
  if (!(S0 > 0.0)) return false;
  if (o_.gate_probability > 0.0 && o_.gate_probability < 1.0 &&
      !(m.innovation[0] * m.innovation[0] / S0 <= filter::chiSquareQuantile(1, o_.gate_probability)))
    return false;
  Vec<st::kDim> eta = Vec<st::kDim>::Zero();
  for (int it = 1; it < o_.mag_update_iterations; ++it) {
    const Vec<st::kDim> PHt = P * m.H.transpose();
    const double S = m.H.dot(PHt) + R;
    const Vec<st::kDim> next = PHt * ((m.innovation[0] + m.H.dot(eta)) / S);
    const double step = (next - eta).segment<3>(st::kPos.idx).norm();
    // The position at the measurement's time moves by δp + δv·dt.
    const Vec3 dp = next.segment<3>(st::kPos.idx) + next.segment<3>(st::kVel.idx) * dt;
    filter::Measurement<1> mi = filter::scalarMagMeasurement(
        anomaly_nT, geo::nedToLla(dp, p), magBias() + mapError() + next[st::kMagBias.idx] + next[st::kMapError.idx],
        *maps_, std::sqrt(R));
    if (!mi.valid) break;  // off the map there: keep the last linearization
    if (!o_.mag_vertical_gradient) mi.H(0, st::kPos.idx + 2) = 0.0;
    carryBack(mi.H, dt);
    eta = next;
    m.H = mi.H;
    m.innovation[0] = mi.innovation[0];
    if (step < 0.01) break;
  }
  m.innovation[0] += m.H.dot(eta);
  return true;
}

filter::UpdateReport Navigator::updatePositionFix(const PositionFix& f) {
  propagate();
  last_reacquired_ = false;
  double dt = 0.0;
  const geo::Lla p = predictedAt(f.t, &dt).lla;
  const geo::Lla fl{f.lat_rad, f.lon_rad, f.h_m};
  filter::UpdateReport r;
  if (f.has_height) {
    auto m = filter::positionFixMeasurement(fl, f.cov_ned_m2, p);
    carryBack(m.H, dt);
    r = kf_.update<3>(m.innovation, m.H, m.R, o_.gate_probability);
    if (!r.accepted) return reacquire<3>(f, m.innovation, m.H, m.R, r);
  } else {
    auto m = filter::positionFixMeasurement2(fl, f.cov_ned_m2.topLeftCorner<2, 2>(), p);
    carryBack(m.H, dt);
    r = kf_.update<2>(m.innovation, m.H, m.R, o_.gate_probability);
    if (!r.accepted) return reacquire<2>(f, m.innovation, m.H, m.R, r);
  }
  n_gated_ = 0;
  applyCorrection();
  return r;
}

template <int M>
filter::UpdateReport Navigator::reacquire(const PositionFix& f, const Vec<M>& nu, const Mat<M, st::kDim>& H,
                                          const Mat<M, M>& R, const filter::UpdateReport& refused) {
  const int k_need = o_.fix_reacquire_count;
  if (refused.reason != filter::RejectReason::kGate || k_need <= 0) return refused;
  if (n_gated_ > 0 && gated_[static_cast<std::size_t>(n_gated_ - 1)].source != f.source) n_gated_ = 0;
  if (n_gated_ == kMaxGatedFixes) {
    std::copy(gated_.begin() + 1, gated_.end(), gated_.begin());
    --n_gated_;
  }
  GatedFix& g = gated_[static_cast<std::size_t>(n_gated_++)];
  g.t_s = f.t.seconds();
  g.nu.setZero();
  g.nu.template head<M>() = nu;
  g.r_max = Eigen::SelfAdjointEigenSolver<Mat<M, M>>(R, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
  g.source = f.source;
  const int k = std::clamp(k_need, 3, kMaxGatedFixes);
  if (n_gated_ < k) return refused;
  // The last k innovations against a quadratic in time (τ = t − t_now):
  // offset a, rate b and curvature per axis, by least squares.
  const GatedFix* last = &gated_[static_cast<std::size_t>(n_gated_ - k)];
  Eigen::Matrix<double, Eigen::Dynamic, 3> A(k, 3);
  Eigen::Matrix<double, Eigen::Dynamic, M> Y(k, M);
  for (int i = 0; i < k; ++i) {
    const double tau = last[i].t_s - g.t_s;
    A.row(i) << 1.0, tau, tau * tau;
    Y.row(i) = last[i].nu.template head<M>().transpose();
  }
  const Eigen::Matrix<double, 3, M> c = A.colPivHouseholderQr().solve(Y);
  for (int i = 0; i < k; ++i) {
    const double e = (Y.row(i) - A.row(i) * c).norm();
    const double bound = 3.0 * std::sqrt(last[i].r_max) + 1.0 + 0.05 * last[i].nu.norm();
    if (!(e <= bound)) return refused;  // the fixes do not agree with each other
  }
  // The filter lost its fixes: P grows by the track's offset and rate, then
  // the fix is fused (the gate still applies, to the grown P).
  filter::StateMat P = kf_.P();
  const Vec<M> a = c.row(0).transpose(), b = c.row(1).transpose();
  P.template block<M, M>(st::kPos.idx, st::kPos.idx) += a * a.transpose() + R;
  P.template block<M, M>(st::kVel.idx, st::kVel.idx) += b * b.transpose();
  kf_.setP(P);
  const auto r = kf_.update<M>(nu, H, R, o_.gate_probability);
  if (!r.accepted) return r;
  n_gated_ = 0;
  last_reacquired_ = true;
  applyCorrection();
  return r;
}

filter::UpdateReport Navigator::updateBaro(const BaroSample& b) {
  propagate();
  double dt = 0.0;
  const geo::Lla p = predictedAt(b.t, &dt).lla;
  auto m = filter::baroMeasurement(b.alt_m, p, baroBias(), o_.baro_noise_m);
  carryBack(m.H, dt);
  const auto r = kf_.update<1>(m.innovation, m.H, m.R, o_.gate_probability);
  if (r.accepted) applyCorrection();
  return r;
}

filter::StateVec Navigator::sigma() const { return kf_.P().diagonal().cwiseSqrt(); }

}  // namespace magvis::engine
